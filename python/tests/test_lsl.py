"""``footstrike-live`` against real liblsl (the PyPI package ``mne-lsl``'s): its outlet
(``--lsl-out``) read by liblsl's inlet, one sample per touchdown equal to the touchdown's JSON
line with the channels' labels and units in the description; and its inlet (``--lsl``)
reading a trial's markers from liblsl's outlet, with the touchdowns of the same markers
streamed by our QTM server. Each test runs in a network namespace of its own with only the
loopback interface up (``unshare --net``), LSL configured with machine scope and 127.0.0.1 as
its only known peer.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

if os.environ.get("CI"):
    import mne_lsl  # .ci/run installs it: a skip there would hide the check
else:
    mne_lsl = pytest.importorskip("mne_lsl")

from conftest import unique_prefix

REPO = Path(__file__).resolve().parents[2]
TRIAL = REPO / "data/gait/opensim-rajagopal-running/run4.toml"
PEER = Path(__file__).resolve().parent / "lsl_peer.py"

LSL_CONFIG = """[ports]
IPv6 = disable

[multicast]
ResolveScope = machine

[lab]
KnownPeers = {127.0.0.1}
"""

FOOT = {"left": 1.0, "right": 2.0}
PATTERN = {"RFS": 1.0, "MFS": 2.0, "FFS": 3.0}


def liblsl() -> Path:
    libs = sorted((Path(mne_lsl.__file__).parent / "lsl" / "lib").glob("liblsl*.so*"))
    assert libs, "mne_lsl ships liblsl"
    return libs[0]


def can_unshare() -> bool:
    if shutil.which("unshare") is None or shutil.which("ip") is None:
        return False
    return subprocess.run(["unshare", "--net", "true"], capture_output=True).returncode == 0


def run_peer(args: dict, env: dict) -> dict:
    """Runs ``lsl_peer.py`` with ``args`` in a network namespace of its own and returns what
    it reports, after checking that the namespace had the loopback interface only."""
    run = subprocess.run(
        ["unshare", "--net", sys.executable, str(PEER), json.dumps(args)],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )
    assert run.returncode == 0, run.stderr[-3000:]
    got = json.loads(run.stdout)
    links = [l for l in got["links"].splitlines() if l.strip()]
    assert len(links) == 1 and ": lo:" in links[0], links
    return got


def test_the_lsl_outlet_is_read_by_liblsl(tmp_path, footstrike_bin, qtm_server_bin, live_bin):
    if not can_unshare():
        if os.environ.get("CI"):
            pytest.fail("unshare --net is needed for the LSL test (root, util-linux, iproute2)")
        pytest.skip("unshare --net is not available")
    cfg_file = tmp_path / "lsl_api.cfg"
    cfg_file.write_text(LSL_CONFIG)
    env = dict(os.environ, LSLAPICFG=str(cfg_file), FOOTSTRIKE_LIBLSL=str(liblsl()))
    name = unique_prefix("lsl")
    args = {
        "footstrike": str(footstrike_bin),
        "server": str(qtm_server_bin),
        "live": str(live_bin),
        "trial": str(TRIAL),
        "prefix": unique_prefix("lsl-daemon"),
        "name": name,
    }
    got = run_peer(args, env)
    assert got["live_rc"] == 0, got["live_stderr"]
    assert (got["name"], got["stype"], got["n_channels"], got["sfreq"]) == (name, "Markers", 9, 0.0)
    assert got["channels"] == [
        "time", "foot", "strike_index", "pattern", "T_c", "T_c/T", "m_e", "mu_c", "status",
    ]
    assert got["units"][0] == "s" and got["units"][4] == "J" and got["units"][6] == "kg"
    lines, samples = got["lines"], got["samples"]
    assert len(lines) == 14, got["live_stderr"]
    assert len(samples) == len(lines)
    assert got["stamps"] == sorted(got["stamps"])
    for s, line in zip(samples, lines):
        assert line["status"] == "ok", line
        assert s[0] == line["time"]
        assert s[1] == FOOT[line["foot"]]
        assert s[2] == line["state"]["strike_index"]
        assert s[3] == PATTERN[line["strike_pattern"]]
        assert (s[4], s[5], s[6], s[7]) == (
            line["cmske"], line["cmske_ratio"], line["effective_mass"], line["critical_friction"],
        )
        assert s[8] == 0.0
        assert all(math.isfinite(v) for v in s)


def test_the_lsl_inlet_reads_markers_from_liblsl(tmp_path, footstrike_bin, qtm_server_bin, live_bin):
    """``footstrike-live --lsl`` reads the trial's markers from liblsl's own outlet in the
    Qualisys LSL app's shape (type Mocap, float32, ``NAME_X/_Y/_Z`` labels, the unit in the
    description), each sample stamped with the trial's time on the sender's LSL clock; its
    touchdowns equal those of ``--qtm ... --kinematic`` on the same markers from our QTM
    server, on the capture's clock (the LSL timestamps plus liblsl's clock offset)."""
    if not can_unshare():
        if os.environ.get("CI"):
            pytest.fail("unshare --net is needed for the LSL test (root, util-linux, iproute2)")
        pytest.skip("unshare --net is not available")
    cfg_file = tmp_path / "lsl_api.cfg"
    cfg_file.write_text(LSL_CONFIG)
    env = dict(os.environ, LSLAPICFG=str(cfg_file), FOOTSTRIKE_LIBLSL=str(liblsl()))
    args = {
        "mode": "inlet",
        "footstrike": str(footstrike_bin),
        "server": str(qtm_server_bin),
        "live": str(live_bin),
        "trial": str(TRIAL),
        "markers": str(TRIAL.parent / "motion_capture_run.trc"),
        "prefix": unique_prefix("lsl-in-daemon"),
        "name": unique_prefix("lsl-in"),
    }
    got = run_peer(args, env)
    assert got["qtm_rc"] == 0, got["qtm_stderr"]
    assert got["lsl_rc"] == 0, got["lsl_stderr"]
    qtm, lsl = got["qtm"], got["lsl"]
    assert len(qtm) == 14, got["qtm_stderr"]
    assert len(lsl) == len(qtm), got["lsl_stderr"]
    for a, b in zip(qtm, lsl):
        assert a["status"] == b["status"] == "ok", (a, b)
        assert a["foot"] == b["foot"]
        # The same instant: LSL's clock offset between two processes of one machine is
        # microseconds.
        assert abs((b["time"] - got["t0"]) - a["time"]) < 1e-4, (a["time"], b["time"] - got["t0"])
        for k in ["cmske_ratio", "effective_mass", "critical_friction"]:
            assert math.isclose(a[k], b[k], rel_tol=1e-6), (k, a[k], b[k])
