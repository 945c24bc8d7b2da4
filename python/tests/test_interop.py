"""iceoryx2's own Python package talks to the daemon with footstrike.interop's structures."""

from __future__ import annotations

import ctypes
import json
import subprocess
import sys
from pathlib import Path

import pytest

import footstrike
from footstrike import interop
from test_evaluate import PAPER_SCALARS, bits, touchdowns


def test_the_layouts_are_those_of_the_rust_types():
    # Sizes and offsets of msgs/src/touchdown.rs and msgs/src/result.rs (docs/daemon.md).
    assert ctypes.sizeof(interop.SourceId) == 8
    assert ctypes.sizeof(interop.TouchdownState) == 120
    assert ctypes.alignment(interop.TouchdownState) == 8
    assert ctypes.sizeof(interop.ImpactResult) == 160
    T = interop.TouchdownState
    assert [T.body_id.offset, T.source.offset, T.sequence.offset, T.capture_time_ns.offset] == [4, 8, 16, 24]
    assert [T.strike_index.offset, T.q.offset, T.qdot.offset] == [32, 40, 80]
    R = interop.ImpactResult
    assert [R.compute_time_ns.offset, R.body_id.offset, R.error_value.offset] == [32, 40, 48]
    assert [R.qdot_plus.offset, R.kinetic_energy.offset, R.cmske_ratio.offset] == [56, 96, 120]
    assert [R.critical_friction.offset, R.impulse.offset] == [136, 144]
    assert interop.service_names("lab3/") == ("lab3/touchdown", "lab3/impact")


def test_iceoryx2_python_round_trip(daemon):
    """iox2_client.py (iceoryx2's package and these structures only, in a process of its own)
    gets from the daemon what footstrike.evaluate computes, bit for bit."""
    pytest.importorskip("iceoryx2")
    q, qdot, s = touchdowns(10, seed=21)
    s[4] = 1.25
    rows = [[q[i].tolist(), qdot[i].tolist(), float(s[i])] for i in range(10)]
    out = subprocess.run(
        [sys.executable, str(Path(__file__).with_name("iox2_client.py")), daemon.prefix],
        input=json.dumps(rows),
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.returncode == 0, out.stderr
    results = json.loads(out.stdout)
    local = footstrike.evaluate(q, qdot, s)
    for i, r in enumerate(results):
        assert r["sequence"] == i and r["capture_time_ns"] == i
        assert r["source"]["subject"] == 5 and r["source"]["foot"] == interop.FOOT_LEFT
        if i == 4:
            assert r["status"] == 3 and r["error_value"] == 1.25  # StrikeIndexOutOfRange
            continue
        assert r["status"] == interop.STATUS_OK and r["version"] == footstrike.SCHEMA_VERSION
        for key in PAPER_SCALARS:
            assert bits(r[key]) == bits(local[key][i]), key
        assert (bits(r["qdot_plus"]) == bits(local["qdot_plus"][i])).all()
        assert (bits(r["impulse"]) == bits(local["impulse"][i])).all()
