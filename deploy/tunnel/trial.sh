#!/usr/bin/env bash
# Cross-host trial of footstrike over iceoryx2 0.10's zenoh tunnel, on ONE machine: two
# iceoryx2 roots stand in for two hosts (A runs the daemon, B the client), zenoh on loopback.
#
#   deploy/tunnel/trial.sh [N] [WINDOW ...]
#
# For each WINDOW (`footstrike send --max-in-flight`, default "1 8 16 32 64 256") it sends the
# same N touchdowns (default 1000) from host B, compares the output with `footstrike eval` of
# the same file (byte for byte) and counts the frames the tunnels logged as dropped
# ("An arrival was dropped, the inbox is full"). Exit status 0 when every window up to
# SAFE_WINDOW (default 32) delivered every result unchanged; larger windows are reported only.
#
# With REPLAY (the footstrike-replay binary) it also replays a Fukuchi trial from host B,
# which registers the subject's body across the tunnel, and compares it with the same replay
# on host A.
#
# Needs python3 and bc, FOOTSTRIKE (default target/release/footstrike) and TUNNEL, the tunnel
# binary, e.g.
#   cargo install iceoryx2-integrations-zenoh-link-tunnel-cli --version 0.10.0 --locked \
#       --root /opt/iox2-tunnel          # about 9 min on 2 cores, 30 MB binary
#   TUNNEL=/opt/iox2-tunnel/bin/iox2-link-tunnel-zenoh deploy/tunnel/trial.sh
# Not run by CI (the tunnel takes longer to build than the rest of CI).
set -euo pipefail

REPO=$(cd "$(dirname "$0")/../.." && pwd)
FOOTSTRIKE=$(realpath "${FOOTSTRIKE:-$REPO/target/release/footstrike}")
TUNNEL=$(realpath "${TUNNEL:?set TUNNEL to the iox2-link-tunnel-zenoh binary}")
N=${1:-1000}
shift || true
WINDOWS=${*:-1 8 16 32 64 256}
SAFE_WINDOW=${SAFE_WINDOW:-32}
PORT=${PORT:-17447}
W=$(mktemp -d /tmp/footstrike-tunnel.XXXXXX)
PIDS=()
cleanup() {
    for p in "${PIDS[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
    wait 2>/dev/null || true
    echo "trial directory (logs): $W"
}
trap cleanup EXIT

# Two "hosts": own iceoryx2 root path and shm prefix each, zenoh A listens, B connects.
for h in A B; do
    mkdir -p "$W/host$h/config"
    sed -e "s|^root-path = .*|root-path = \"$W/host$h-root/\"|" \
        -e "s|^prefix = .*|prefix = \"iox2$h\"|" \
        "$REPO/deploy/iceoryx2.toml" >"$W/host$h/config/iceoryx2.toml"
done
cat >"$W/hostA/zenoh.json5" <<Z
{ mode: "peer", listen: { endpoints: ["tcp/127.0.0.1:$PORT"] },
  scouting: { multicast: { enabled: false }, gossip: { enabled: false } } }
Z
cat >"$W/hostB/zenoh.json5" <<Z
{ mode: "peer", connect: { endpoints: ["tcp/127.0.0.1:$PORT"] }, listen: { endpoints: [] },
  scouting: { multicast: { enabled: false }, gossip: { enabled: false } } }
Z

# N varied touchdowns (strike index, shank and thigh angles, velocities), one bad line in 100.
python3 - "$N" >"$W/in.jsonl" <<'PY'
import json, math, sys
n = int(sys.argv[1])
for i in range(1, n + 1):
    s = (i * 0.37) % 1.0
    if i % 100 == 0:
        s = 1.5  # out of range: an error line, which must cross the tunnel too
    beta, gamma = math.radians(-15 + (i * 7) % 31), math.radians(5 + (i * 3) % 25)
    print(json.dumps({"id": i, "strike_index": s, "q": [0, 0, 0, beta, gamma],
                      "qdot": [3 + (i % 5) * 0.5, -1 - (i % 3) * 0.3, 0.1, -2.0, 1.0]}))
PY
"$FOOTSTRIKE" eval "$W/in.jsonl" >"$W/expected.jsonl" || true

(cd "$W/hostA" && exec env RUST_LOG=info,iceoryx2=warn "$FOOTSTRIKE" serve --prefix xh) \
    >"$W/hostA/serve.log" 2>&1 &
PIDS+=($!)
for h in A B; do
    # The fixed services and the remote clients' own result services; not the result
    # services of clients on host A (xh/v2/impact/<id>), which admit two nodes only.
    (cd "$W/host$h" && exec "$TUNNEL" -z zenoh.json5 --reactive --poll 10 \
        --allow xh/touchdown --allow xh/impact --allow xh/v2/touchdown --allow xh/v2/impact \
        --allow xh/v2/control --allow 'xh/v2/remote/*' \
        --listener xh/touchdown --listener xh/impact --listener xh/v2/touchdown \
        --listener xh/v2/impact --listener xh/v2/control) >"$W/host$h/tunnel.log" 2>&1 &
    PIDS+=($!)
done

# The services appear on host B only once both tunnels have discovered each other.
ready=0
for _ in $(seq 1 60); do
    if (cd "$W/hostB" && head -n 1 "$W/in.jsonl" | "$FOOTSTRIKE" send --prefix xh --remote --timeout 1) \
        >/dev/null 2>&1; then ready=1; break; fi
    sleep 0.5
done
[ "$ready" = 1 ] || { echo "FAIL: no answer across the tunnel within 30 s"; exit 1; }

drops() { cat "$W"/host?/tunnel.log | grep -c "inbox is full" || true; }
status=0
printf '%-8s %-10s %-10s %-10s %-8s %s\n' window answered identical dropped seconds verdict
for win in $WINDOWS; do
    before=$(drops)
    t0=$(date +%s.%N)
    (cd "$W/hostB" && "$FOOTSTRIKE" send --prefix xh --remote --max-in-flight "$win" --timeout 3 \
        <"$W/in.jsonl") >"$W/out-$win.jsonl" 2>"$W/send-$win.err" || true
    t1=$(date +%s.%N)
    answered=$(grep -c '"status"' "$W/out-$win.jsonl" || true)
    identical=$(cmp -s "$W/out-$win.jsonl" "$W/expected.jsonl" && echo yes || echo no)
    dropped=$(( $(drops) - before ))
    verdict=ok
    if [ "$identical" != yes ]; then
        if [ "$win" -le "$SAFE_WINDOW" ]; then verdict=FAIL; status=1; else verdict=lossy; fi
    fi
    printf '%-8s %-10s %-10s %-10s %-8.2f %s\n' "$win" "$answered/$N" "$identical" "$dropped" \
        "$(echo "$t1 - $t0" | bc)" "$verdict"
    sleep 1 # let late frames of a lossy run drain before the next window
done
# A remote replay registers its subject's body across the tunnel (control requests out, the
# answer back on the client's own result service): its JSON lines must equal those of the
# same replay on host A itself, and differ from a replay with the daemon's default body.
if [ -n "${REPLAY:-}" ]; then
    REPLAY=$(realpath "$REPLAY")
    TRIAL="$REPO/data/gait/fukuchi2017-running/RBDS001runT25.toml"
    (cd "$W/hostA" && "$REPLAY" "$TRIAL" --prefix xh --speed 0 --json) >"$W/replay-A.jsonl"
    (cd "$W/hostB" && "$REPLAY" "$TRIAL" --prefix xh --remote --speed 0 --json) >"$W/replay-B.jsonl" \
        || true
    (cd "$W/hostB" && "$REPLAY" "$TRIAL" --prefix xh --remote --speed 0 --json --daemon-body) \
        >"$W/replay-B-default.jsonl" || true
    if cmp -s "$W/replay-A.jsonl" "$W/replay-B.jsonl" \
        && ! cmp -s "$W/replay-B.jsonl" "$W/replay-B-default.jsonl"; then
        echo "remote replay with its registered body: $(wc -l <"$W/replay-B.jsonl") touchdowns, identical to host A's, ok"
    else
        echo "remote replay with its registered body: FAIL (see $W/replay-*.jsonl)"
        status=1
    fi
fi
exit $status
