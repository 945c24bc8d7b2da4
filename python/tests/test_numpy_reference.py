"""The benchmark's numpy implementation (python/bench/numpy_model.py) computes what the
library computes, so the benchmark compares like with like."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import footstrike
from test_evaluate import touchdowns

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))
import numpy_model  # noqa: E402


def test_numpy_reference_agrees_with_the_library_to_rounding():
    q, qdot, s = touchdowns(2000, seed=31)
    body = footstrike.Body.scaled_to(66.0, 1.78)
    ours = footstrike.evaluate(q, qdot, s, body=body)
    ref = numpy_model.evaluate(body.to_dict(), q, qdot, s)
    for key in footstrike.PAPER_RESULT_KEYS:
        scale = np.maximum(np.abs(ref[key]), 1.0)
        assert np.max(np.abs(ours[key] - ref[key]) / scale) < 1e-9, key
