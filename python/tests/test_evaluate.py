"""footstrike.evaluate against the Rust library (`footstrike eval`), bit for bit."""

from __future__ import annotations

import math

import numpy as np
import pytest

import footstrike
from conftest import run_eval

#: Result keys of one number per row.
SCALARS = [
    k for k in footstrike.RESULT_KEYS if k not in ("qdot_plus", "impulse", "joint_impulse", "slid")
]

#: The paper's results of one number per row (a version-1 wire result carries these).
PAPER_SCALARS = [k for k in SCALARS if k in footstrike.PAPER_RESULT_KEYS]

#: Model variants, as keyword arguments of `footstrike.evaluate` and keys of an `eval` line.
VARIANTS = [
    {"ankle": "locked"},
    {"ankle": "locked", "knee": "locked"},
    {"knee": "locked", "restitution": 0.5},
    {"restitution": 0.3},
    {"friction": 0.2},
    {"friction": 0.8, "ankle": "locked"},
    {"leg": "foot-shank"},
    {"leg": "foot-shank", "restitution": 1.0, "friction": 0.1},
]


def touchdowns(n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Random touchdowns over the model's range: toe at the origin or near it, foot angles
    -30..30 deg, shank and thigh -40..40 deg, velocities of a few m/s and rad/s."""
    rng = np.random.default_rng(seed)
    q = np.column_stack(
        [
            rng.uniform(-0.3, 0.3, n),
            rng.uniform(-0.05, 0.05, n),
            rng.uniform(-0.5, 0.5, n),
            rng.uniform(-0.7, 0.7, n),
            rng.uniform(-0.7, 0.7, n),
        ]
    )
    qdot = rng.normal(0.0, [2.0, 1.5, 5.0, 5.0, 5.0], (n, 5))
    s = rng.uniform(0.0, 1.0, n)
    return q, qdot, s


def with_bad_rows(q, qdot, s):
    """Copies with rows that the model rejects: strike index outside [0, 1] (rows 3 and 4),
    zero velocity (row 7), velocities that overflow (row 11)."""
    q, qdot, s = q.copy(), qdot.copy(), s.copy()
    s[3] = 1.5
    s[4] = -0.25
    qdot[7] = 0.0
    qdot[11] = [1e200, 0.0, 0.0, 0.0, 0.0]
    return q, qdot, s


def bits(x) -> np.ndarray:
    return np.ascontiguousarray(x, dtype=np.float64).view(np.uint64)


def assert_rows_equal_eval(result: dict, expected: list[dict]) -> None:
    """Each row of `result` is `footstrike eval`'s line: the same status, the same error text,
    the same bits of every number (also the sign of zeros)."""
    assert len(result["status"]) == len(expected)
    for i, line in enumerate(expected):
        assert result["status"][i] == line["status"], (i, line)
        if line["status"] == "ok":
            assert result["error"][i] is None
            for key in SCALARS:
                assert bits(result[key][i]) == bits(line[key]), (i, key)
            for key in ("qdot_plus", "impulse", "joint_impulse"):
                assert (bits(result[key][i]) == bits(line[key])).all(), (i, key)
            assert result["slid"][i] == line["slid"], i
        else:
            assert result["error"][i] == line["error"], i
            assert all(math.isnan(result[k][i]) for k in SCALARS), i
            assert np.isnan(result["qdot_plus"][i]).all() and np.isnan(result["impulse"][i]).all()


def eval_lines(q, qdot, s, **options) -> list[dict]:
    """`eval`'s input lines; an option given as an array is that row's value."""

    def value(v, i):
        return float(v[i]) if np.ndim(v) == 1 else v

    return [
        {
            "id": i,
            "strike_index": float(s[i]),
            "q": q[i].tolist(),
            "qdot": qdot[i].tolist(),
            **{k: value(v, i) for k, v in options.items()},
        }
        for i in range(len(s))
    ]


@pytest.mark.parametrize("n", [50, 20_000])
def test_rows_equal_eval_bit_for_bit(footstrike_bin, n):
    # 20 000 rows take the parallel path (more than two chunks of 4096), 50 the serial one.
    q, qdot, s = with_bad_rows(*touchdowns(n, seed=n))
    result = footstrike.evaluate(q, qdot, s)
    assert result["qdot_plus"].shape == (n, 5) and result["impulse"].shape == (n, 2)
    assert result["cmske"].shape == (n,) and result["status"].shape == (n,)
    assert_rows_equal_eval(result, run_eval(footstrike_bin, eval_lines(q, qdot, s)))
    assert list(np.flatnonzero(result["status"] == "error")) == [3, 4, 7, 11]


#: A NaN whose payload no computation gives: a number still carrying it was never written.
UNWRITTEN = 0x7FF8_DEAD_BEEF_0001

#: A code point that is not one: a status element still carrying it was never written.
UNWRITTEN_CODE = 0xFFFF_FFFF


@pytest.mark.parametrize("options", [{}, *VARIANTS], ids=lambda o: ",".join(f"{k}={v}" for k, v in o.items()) or "paper")
@pytest.mark.parametrize("n", [1, 7, 50, 20_001])
def test_every_value_of_every_row_is_written(options, n):
    # The native result buffers start uninitialised and every row writes all of its values:
    # filled with an UNWRITTEN mark instead, none may be left, for rows evaluated four at a
    # time, one at a time (the tail, the variants), rejected rows, on the serial and the
    # parallel path; and the result is the one from uninitialised buffers.
    q, qdot, s = touchdowns(n, seed=n + 7)
    if n >= 12:
        q, qdot, s = with_bad_rows(q, qdot, s)
    ankle, knee, leg, restitution, friction = footstrike._options("evaluate", options)
    args = (q, qdot, s, None, ankle, knee, leg, restitution, friction)
    marked = footstrike._native.evaluate(*args, (np.uint64(UNWRITTEN).view(np.float64), UNWRITTEN_CODE))
    plain = footstrike._native.evaluate(*args)
    assert marked["status"].shape == (5 * n,)
    assert not (marked["status"] == UNWRITTEN_CODE).any()
    for key in ("qdot_plus", "impulse", "joint_impulse", *SCALARS):
        assert not (bits(marked[key]) == UNWRITTEN).any(), key
        assert (bits(marked[key]) == bits(plain[key])).all(), key
    assert (marked["status"] == plain["status"]).all()
    status = footstrike.evaluate(q, qdot, s, **options)["status"]
    assert set(status) <= {"ok", "error"} and (status == "ok").sum() >= n - 4


def test_bad_rows_give_their_error_and_the_others_their_results():
    q, qdot, s = touchdowns(6, seed=1)
    s[1] = 1.5
    q[2, 3] = np.nan
    qdot[4, 1] = np.inf
    s[5] = np.nan
    r = footstrike.evaluate(q, qdot, s)
    assert list(r["status"]) == ["ok", "error", "error", "ok", "error", "error"]
    assert r["error"][1] == "strike_index = 1.5 is outside [0, 1] (0 = heel, 1 = toe)"
    assert r["error"][2] == "q[3] (beta) = NaN is not a finite number"
    assert r["error"][4] == "qdot[1] (dy_A/dt) = inf is not a finite number"
    assert r["error"][5] == "strike_index = NaN is not a finite number"
    for i in (0, 3):
        one = footstrike.evaluate(q[i], qdot[i], s[i])
        assert one["status"] == "ok"
        for key in SCALARS:
            assert bits(r[key][i]) == bits(one[key])


def test_a_single_touchdown_gives_scalars(footstrike_bin):
    # The README's touchdown: heel strike, shank and thigh 15 deg forward, falling at 1 m/s.
    q = [0.0, 0.0, 0.0, 0.2618, 0.2618]
    qdot = [0.0, -1.0, 0.0, 0.0, 0.0]
    r = footstrike.evaluate(q, qdot, 0.0)
    assert set(r) == set(footstrike.RESULT_KEYS) | {"status", "error"}
    assert r["status"] == "ok" and r["error"] is None
    assert isinstance(r["cmske_ratio"], float) and isinstance(r["slid"], bool)
    assert r["qdot_plus"].shape == (5,) and r["impulse"].shape == (2,)
    assert r["joint_impulse"].shape == (2,)
    assert abs(r["cmske_ratio"] - 0.925) < 0.001
    (line,) = run_eval(footstrike_bin, [{"id": 0, "strike_index": 0.0, "q": q, "qdot": qdot}])
    for key in SCALARS:
        assert bits(r[key]) == bits(line[key])
    assert (bits(r["qdot_plus"]) == bits(line["qdot_plus"])).all()

    bad = footstrike.evaluate(q, [0.0] * 5, 0.0)
    assert bad["status"] == "error"
    assert "kinetic energy T is 0" in bad["error"]
    assert math.isnan(bad["cmske"])


def test_a_body_from_toml_equals_eval_params(footstrike_bin, tmp_path):
    toml = tmp_path / "runner.toml"
    toml.write_text("m_b = 64.0\nj_f = 6.26e-3\nl_s = 0.45\n")
    body = footstrike.Body.from_toml(toml)
    q, qdot, s = touchdowns(200, seed=7)
    result = footstrike.evaluate(q, qdot, s, body=body)
    assert_rows_equal_eval(result, run_eval(footstrike_bin, eval_lines(q, qdot, s), params=toml))
    default = footstrike.evaluate(q, qdot, s)
    assert not np.array_equal(default["cmske"], result["cmske"])


def test_single_rows_are_shared_by_all():
    q, qdot, s = touchdowns(5, seed=3)
    shared = footstrike.evaluate(q[0], qdot, 0.4)
    for i in range(5):
        one = footstrike.evaluate(q[0], qdot[i], 0.4)
        assert bits(shared["cmske"][i]) == bits(one["cmske"])
    assert footstrike.evaluate(q, qdot[:1], s)["cmske"].shape == (5,)
    # Lists work as well as arrays, and any float dtype.
    as_lists = footstrike.evaluate(q.tolist(), qdot.astype(np.float32).tolist(), s.tolist())
    assert as_lists["cmske"].shape == (5,)


def test_no_rows():
    r = footstrike.evaluate(np.zeros((0, 5)), np.zeros((0, 5)), np.zeros(0))
    assert r["cmske"].shape == (0,) and r["qdot_plus"].shape == (0, 5)
    assert r["status"].shape == (0,)


def test_shapes_are_checked():
    with pytest.raises(ValueError, match=r"q must have shape \(5,\) or \(N, 5\)"):
        footstrike.evaluate(np.zeros(4), np.zeros(5), 0.0)
    with pytest.raises(ValueError, match="qdot must have shape"):
        footstrike.evaluate(np.zeros(5), np.zeros((3, 5, 1)), 0.0)
    with pytest.raises(ValueError, match="strike_index must be a number or of shape"):
        footstrike.evaluate(np.zeros(5), np.zeros(5), np.zeros((2, 2)))
    with pytest.raises(ValueError, match="rows"):
        footstrike.evaluate(np.zeros((3, 5)), np.zeros((4, 5)), 0.0)


def test_unknown_options_name_the_option():
    with pytest.raises(TypeError, match="'locked_joints'"):
        footstrike.evaluate(np.zeros(5), [0, -1, 0, 0, 0], 0.0, locked_joints=["ankle"])
    assert set(footstrike.MODEL_OPTIONS) == {"ankle", "knee", "leg", "restitution", "friction"}


def test_option_settings_are_checked():
    td = (np.zeros(5), [0, -1, 0, 0, 0], 0.0)
    with pytest.raises(ValueError, match='ankle must be "free" or "locked", found "stiff"'):
        footstrike.evaluate(*td, ankle="stiff")
    with pytest.raises(ValueError, match='leg must be "full" or "foot-shank"'):
        footstrike.evaluate(*td, leg="thigh")
    with pytest.raises(ValueError, match="knee must be a str"):
        footstrike.evaluate(*td, knee=True)
    with pytest.raises(ValueError, match="restitution has 3 rows"):
        footstrike.evaluate(np.zeros((4, 5)), [0, -1, 0, 0, 0], 0.0, restitution=[0, 0.1, 0.2])
    # numpy's broadcasting: one row beside none gives none.
    assert footstrike.evaluate(*td, friction=[])["cmske"].shape == (0,)
    # Values out of the model's range are the row's error, worded as `eval` words them.
    r = footstrike.evaluate(*td, restitution=1.5)
    assert r["status"] == "error" and "restitution" in r["error"]
    r = footstrike.evaluate(*td, friction=-0.1)
    assert r["status"] == "error" and "friction" in r["error"]


@pytest.mark.parametrize("options", VARIANTS, ids=lambda o: ",".join(f"{k}={v}" for k, v in o.items()))
def test_variants_equal_eval_bit_for_bit(footstrike_bin, options):
    q, qdot, s = with_bad_rows(*touchdowns(300, seed=31))
    result = footstrike.evaluate(q, qdot, s, **options)
    assert_rows_equal_eval(result, run_eval(footstrike_bin, eval_lines(q, qdot, s, **options)))
    paper = footstrike.evaluate(q, qdot, s)
    ok = result["status"] == "ok"
    assert not np.array_equal(paper["cmske"][ok], result["cmske"][ok]), "the option had no effect"


def test_options_per_row_equal_eval_bit_for_bit(footstrike_bin):
    # 20 000 rows: the parallel path. Restitution and friction per row, with out-of-range
    # values in some rows (their own errors, the other rows unaffected).
    n = 20_000
    q, qdot, s = touchdowns(n, seed=32)
    rng = np.random.default_rng(33)
    restitution = rng.uniform(0.0, 1.0, n)
    friction = rng.uniform(0.0, 1.0, n)
    restitution[5], friction[9] = 1.25, -0.5
    result = footstrike.evaluate(q, qdot, s, ankle="locked", restitution=restitution, friction=friction)
    lines = eval_lines(q, qdot, s, ankle="locked", restitution=restitution, friction=friction)
    assert_rows_equal_eval(result, run_eval(footstrike_bin, lines))
    assert list(np.flatnonzero(result["status"] == "error")) == [5, 9]
    assert result["slid"].any() and not result["slid"].all()


@pytest.mark.parametrize("options", VARIANTS, ids=lambda o: ",".join(f"{k}={v}" for k, v in o.items()))
def test_variants_keep_the_energy_balance(options):
    # Invariants of every variant: T - T+ = T_c; the impact never adds energy (Poisson
    # restitution and Coulomb friction dissipate or keep it); the impulse lies in the friction
    # cone when there is a floor friction; a locked joint keeps its relative rate. A locked
    # joint that was turning does work (docs/variants.md), so the locked joints are at rest
    # relative to their neighbours here, as "locked at touchdown" reads.
    q, qdot, s = touchdowns(2000, seed=34)
    if options.get("ankle") == "locked":
        qdot[:, 2] = -qdot[:, 3]  # alphadot + betadot = 0
    if options.get("knee") == "locked":
        qdot[:, 4] = qdot[:, 3]  # betadot - gammadot = 0
    r = footstrike.evaluate(q, qdot, s, **options)
    ok = r["status"] == "ok"
    assert ok.mean() > 0.9
    T, Tp, Tc = r["kinetic_energy"][ok], r["kinetic_energy_after"][ok], r["cmske"][ok]
    assert np.allclose(T - Tp, Tc, rtol=1e-9, atol=1e-9 * T.max())
    assert (Tp <= T * (1 + 1e-9)).all()
    impulse = r["impulse"][ok]
    if "friction" in options:
        mu = options["friction"]
        assert (np.abs(impulse[:, 0]) <= mu * impulse[:, 1] * (1 + 1e-9) + 1e-12).all()
    qp, qd = r["qdot_plus"][ok], qdot[ok]
    if options.get("ankle") == "locked":
        assert np.allclose(qp[:, 2] + qp[:, 3], qd[:, 2] + qd[:, 3], rtol=1e-9, atol=1e-9)
    else:
        assert (r["joint_impulse"][ok][:, 0] == 0).all()
    if options.get("knee") == "locked" and options.get("leg") != "foot-shank":
        assert np.allclose(qp[:, 3] - qp[:, 4], qd[:, 3] - qd[:, 4], rtol=1e-9, atol=1e-9)


def test_non_contiguous_and_integer_inputs():
    q, qdot, s = touchdowns(10, seed=5)
    wide = np.zeros((10, 10))
    wide[:, ::2] = q
    r1 = footstrike.evaluate(wide[:, ::2], qdot, s)
    r2 = footstrike.evaluate(q, qdot, s)
    assert (bits(r1["cmske"]) == bits(r2["cmske"])).all()
    r = footstrike.evaluate([0, 0, 0, 0, 0], [0, -1, 0, 0, 0], 0)
    assert r["status"] == "ok"
