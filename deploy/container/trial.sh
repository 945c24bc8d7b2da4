#!/bin/bash
# End-to-end trial of the footstrike image's shared-memory claims (deploy/README.md section 3).
# NOT run by CI (CI has no container engine guaranteed); run it by hand, as root, on a host
# with podman, after building the image (deploy/Containerfile). It checks, with real traffic:
#   a. daemon container --ipc=host + a client ON THE HOST as the footstrike user: `send` output
#      is byte-identical to `eval` of the same file;
#   b. daemon --ipc=shareable + client container --ipc=container:...: byte-identical too;
#   c. daemon with its private /dev/shm: the host client fails (exit 2, HangsInCreation);
#   d. `podman stop` after a and b: exit code 0, "footstrike daemon stopped" with every
#      touchdown received.
# Exits non-zero on the first mismatch. Uses the host dir /run/footstrike (created if absent)
# and the prefix "footstrike": do not run it beside a production daemon. Its work dir
# (/var/tmp/footstrike-trial.*) is removed on success, kept on failure.
#
#   deploy/container/trial.sh [IMAGE]          # default localhost/footstrike
# Environment: FS_USER (host user of the clients, default footstrike; must exist), N (touchdowns,
# default 1000).
set -euo pipefail
IMAGE=${1:-localhost/footstrike}
FS_USER=${FS_USER:-footstrike}
N=${N:-1000}
ids="$(id -u "$FS_USER"):$(id -g "$FS_USER")" || { echo "create the user first: useradd --system --uid 999 --user-group --no-create-home --shell /usr/sbin/nologin footstrike" >&2; exit 2; }
W=$(mktemp -d /var/tmp/footstrike-trial.XXXXXX); chmod 0755 "$W"; cd "$W"
D=fs-trial-daemon VOL=fs-trial-run
cleanup() { podman rm -f -t 2 "$D" >/dev/null 2>&1 || true; podman volume rm -f "$VOL" >/dev/null 2>&1 || true; }
trap cleanup EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
step() { echo "== $*"; }

# The image's own binary and iceoryx2 config for the host client (./config/iceoryx2.toml).
c=$(podman create "$IMAGE"); mkdir config
podman cp "$c:/usr/local/bin/footstrike" ./footstrike
podman cp "$c:/etc/iceoryx2/iceoryx2.toml" config/iceoryx2.toml; podman rm "$c" >/dev/null
chmod 0644 config/iceoryx2.toml
awk -v n="$N" 'BEGIN { srand(7); for (i = 0; i < n; i++) {
    s = (i % 100 == 57) ? 1.5 : rand();       # 1 in 100 out of range: an error line each
    printf "{\"id\": %d, \"strike_index\": %.17g, \"q\": [0, 0, %.17g, %.17g, %.17g], \"qdot\": [%.17g, %.17g, %.17g, %.17g, %.17g]}\n",
        i, s, rand()*0.7-0.3, rand()*0.6-0.3, rand()*0.7-0.2, 1+4*rand(), -0.2-1.8*rand(), 10*rand()-5, 10*rand()-5, 10*rand()-5 } }' > in.jsonl
erc=0; ./footstrike eval in.jsonl > expected.out || erc=$?      # 1: some lines are errors
[ "$erc" -le 1 ] || fail "eval exit $erc"
[ "$(wc -l < expected.out)" -eq "$N" ] || fail "eval gave $(wc -l < expected.out) lines"
install -d -m 0750 -o "${ids%:*}" -g "${ids#*:}" /run/footstrike

start_daemon() { # start_daemon ARGS...: run the image's CMD, wait for "daemon ready"
    podman run -d --name "$D" "$@" "$IMAGE" >/dev/null
    for _ in $(seq 100); do podman logs "$D" 2>&1 | grep -q 'footstrike daemon ready' && return; sleep 0.1; done
    podman logs "$D" >&2; fail "daemon not ready"
}
stop_daemon() { # stop_daemon EXPECTED_RECEIVED: SIGTERM, exit 0, totals logged
    podman stop -t 10 "$D" >/dev/null
    rc=$(podman inspect "$D" --format '{{.State.ExitCode}}')
    last=$(podman logs "$D" 2>&1 | grep 'footstrike daemon stopped' || true)
    echo "   exit $rc: $last"
    [ "$rc" = 0 ] || fail "daemon exit code $rc"
    echo "$last" | grep -q "\"received\":$1," || fail "daemon did not log received=$1"
    podman rm "$D" >/dev/null
}
check_same() { # check_same FILE SEND_EXIT: same bytes and same exit status as eval
    cmp -s "$1" expected.out || fail "$1 differs from eval's output"
    [ "$2" = "$erc" ] || fail "send exit $2, eval exit $erc"
    echo "   $1: $(wc -l < "$1") lines, byte-identical to eval, same exit status ($erc)"
}

step "a. --ipc=host daemon, client on the host as $FS_USER ($ids)"
start_daemon --ipc=host --user "$ids" -v /run/footstrike:/run/footstrike
t0=$(date +%s%N); rc=0; runuser -u "$FS_USER" -- ./footstrike send --prefix footstrike < in.jsonl > a.out || rc=$?
echo "   send: exit $rc, $(( ($(date +%s%N) - t0) / 1000000 )) ms for $N touchdowns (incl. start, connect, probe)"
check_same a.out "$rc"
step "d. podman stop (SIGTERM)"; stop_daemon "$N"

step "b. --ipc=shareable daemon, client container --ipc=container:$D, volume $VOL"
podman volume create "$VOL" >/dev/null
start_daemon --ipc=shareable --user "$ids" -v "$VOL:/run/footstrike"
t0=$(date +%s%N); rc=0
podman run --rm -i --ipc="container:$D" -v "$VOL:/run/footstrike" --user "$ids" "$IMAGE" \
    footstrike send --prefix footstrike < in.jsonl > b.out || rc=$?
echo "   send: exit $rc, $(( ($(date +%s%N) - t0) / 1000000 )) ms (incl. the client container's start)"
check_same b.out "$rc"
step "d. podman stop (SIGTERM)"; stop_daemon "$N"

step "c. daemon with its private /dev/shm: the host client must fail"
start_daemon --user "$ids" -v /run/footstrike:/run/footstrike
rc=0; runuser -u "$FS_USER" -- ./footstrike send --prefix footstrike --timeout 2 < in.jsonl > c.out 2> c.err || rc=$?
echo "   send: exit $rc: $(cat c.err)"
[ "$rc" = 2 ] && [ ! -s c.out ] || fail "expected exit 2 and no output"
grep -q HangsInCreation c.err || fail "unexpected error message"
step "d. podman stop (SIGTERM)"; stop_daemon 0

rm -rf "$W"
echo "PASS"
