"""Run inside a network namespace of its own (``unshare --net``) by ``test_lsl.py``: brings
up the loopback interface and starts the daemon, then

- ``outlet`` mode: our QTM server and ``footstrike-live --lsl-out``, whose outlet it reads
  with liblsl's own inlet (the ``mne_lsl`` package's liblsl);
- ``inlet`` mode: ``footstrike-live --qtm ... --kinematic`` against our QTM server (the
  reference), then ``footstrike-live --lsl`` reading the trial's markers from liblsl's own
  outlet, in the Qualisys LSL app's shape (type Mocap, float32, ``NAME_X/_Y/_Z`` labels);

and prints what it got as one JSON document on stdout.

Arguments: a JSON object with the mode, the binaries, the trial, the prefix and the stream
name (and, for ``inlet``, the markers file).
"""

from __future__ import annotations

import json
import subprocess
import sys
import threading
import time

from trc import read_trc


def start_daemon(cfg: dict, procs: list) -> None:
    daemon = subprocess.Popen(
        [cfg["footstrike"], "serve", "--prefix", cfg["prefix"]],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    procs.append(daemon)
    ready = threading.Event()

    def watch() -> None:
        for line in daemon.stderr:
            if "ready" in line:
                ready.set()

    threading.Thread(target=watch, daemon=True).start()
    if not ready.wait(60):
        raise SystemExit("the daemon did not become ready")


def inlet_mode(cfg: dict, links: str) -> None:
    import numpy as np
    from mne_lsl.lsl import StreamInfo, StreamOutlet, local_clock

    procs: list[subprocess.Popen] = []
    try:
        start_daemon(cfg, procs)
        server = subprocess.Popen(
            [cfg["server"], cfg["trial"], "--listen", "127.0.0.1:0", "--as-fast-as-possible"],
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            text=True,
        )
        procs.append(server)
        addr = server.stdout.readline().strip()
        common = ["--prefix", cfg["prefix"], "--json", "--ready-timeout", "30", "--result-timeout", "30"]
        qtm = subprocess.run(
            [cfg["live"], cfg["trial"], "--qtm", addr, "--kinematic", *common],
            capture_output=True, text=True, timeout=120,
        )
        names, times, frames, unit = read_trc(cfg["markers"])
        rate = round(1.0 / (times[1] - times[0]))
        sinfo = StreamInfo(cfg["name"], "Mocap", 3 * len(names), float(rate), "float32", "qualisys-test")
        sinfo.set_channel_names([f"{n}_{a}" for n in names for a in "XYZ"])
        sinfo.set_channel_units(unit)
        outlet = StreamOutlet(sinfo)
        live = subprocess.Popen(
            [cfg["live"], cfg["trial"], "--lsl", cfg["name"], "--reconnect", "3", *common],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        )
        procs.append(live)
        if not outlet.wait_for_consumers(60):
            raise SystemExit("footstrike-live did not connect to the LSL outlet")
        t0 = local_clock() + 1.0
        for t, x in zip(times, frames):
            outlet.push_sample(np.asarray(x, dtype=np.float32), timestamp=t0 + t)
        out, err = live.communicate(timeout=120)
        print(json.dumps({
            "links": links,
            "t0": t0,
            "rate": rate,
            "qtm": [json.loads(l) for l in qtm.stdout.splitlines() if l.strip()],
            "qtm_rc": qtm.returncode,
            "qtm_stderr": qtm.stderr,
            "lsl": [json.loads(l) for l in out.splitlines() if l.strip()],
            "lsl_rc": live.returncode,
            "lsl_stderr": err,
        }))
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
                p.wait()


def main() -> None:
    cfg = json.loads(sys.argv[1])
    subprocess.run(["ip", "link", "set", "lo", "up"], check=True)
    links = subprocess.run(["ip", "-o", "link"], check=True, capture_output=True, text=True).stdout
    if cfg.get("mode") == "inlet":
        inlet_mode(cfg, links)
        return
    from mne_lsl.lsl import StreamInlet, resolve_streams

    procs: list[subprocess.Popen] = []
    try:
        start_daemon(cfg, procs)
        server = subprocess.Popen(
            # At the recorded timing (5.1 s): the outlet is still there to describe itself.
            [cfg["server"], cfg["trial"], "--listen", "127.0.0.1:0"],
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            text=True,
        )
        procs.append(server)
        addr = server.stdout.readline().strip()
        live = subprocess.Popen(
            [
                cfg["live"], cfg["trial"], "--qtm", addr, "--prefix", cfg["prefix"], "--json",
                "--lsl-out", cfg["name"], "--lsl-wait", "60",
                "--ready-timeout", "30", "--result-timeout", "30",
            ],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        procs.append(live)
        found = resolve_streams(timeout=30, name=cfg["name"])
        if not found:
            raise SystemExit(f"no LSL stream {cfg['name']!r} resolved")
        sinfo = found[0]
        inlet = StreamInlet(sinfo)
        inlet.open_stream(timeout=30)
        full = inlet.get_sinfo(timeout=30)
        samples, stamps = [], []
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            sample, ts = inlet.pull_sample(timeout=0.5)
            if ts is not None:
                samples.append([float(x) for x in sample])
                stamps.append(ts)
            elif live.poll() is not None:
                # The run is over; whatever was pushed has had time to arrive.
                sample, ts = inlet.pull_sample(timeout=2.0)
                if ts is None:
                    break
                samples.append([float(x) for x in sample])
                stamps.append(ts)
        out, err = live.communicate(timeout=60)
        print(json.dumps({
            "links": links,
            "name": full.name,
            "stype": full.stype,
            "n_channels": full.n_channels,
            "sfreq": full.sfreq,
            "source_id": full.source_id,
            "channels": full.get_channel_names(),
            "units": full.get_channel_units(),
            "samples": samples,
            "stamps": stamps,
            "lines": [json.loads(l) for l in out.splitlines() if l.strip()],
            "live_rc": live.returncode,
            "live_stderr": err,
        }))
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
                p.wait()


if __name__ == "__main__":
    main()
