"""footstrike.Client against a real daemon (`footstrike serve` as a child process)."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

import footstrike
from conftest import unique_prefix
from test_evaluate import SCALARS, VARIANTS, bits, touchdowns, with_bad_rows


def assert_same_result(a: dict, b: dict) -> None:
    """Two result dicts of N rows agree in every status, message and bit."""
    assert list(a["status"]) == list(b["status"])
    assert list(a["error"]) == list(b["error"])
    for key in footstrike.RESULT_KEYS:
        assert (bits(a[key]) == bits(b[key])).all(), key


def test_round_trip_equals_the_library(daemon):
    q, qdot, s = with_bad_rows(*touchdowns(600, seed=11))
    q[20, 2] = np.nan  # rejected by the daemon as by the library
    with footstrike.Client(daemon.prefix, ready_timeout=30) as client:
        # More rows than may be in flight at once: the client pipelines them.
        remote = client.evaluate(q, qdot, s, timeout=30)
        assert client.in_flight == 0
        one = client.evaluate(q[0], qdot[0], s[0], timeout=30)
    assert_same_result(remote, footstrike.evaluate(q, qdot, s))
    assert remote["error"][20] == "q[2] (alpha) = NaN is not a finite number"
    local = footstrike.evaluate(q[0], qdot[0], s[0])
    assert one["status"] == "ok" and isinstance(one["cmske"], float)
    for key in SCALARS:
        assert bits(one[key]) == bits(local[key])


def test_submit_and_stream_the_results(daemon):
    q, qdot, s = touchdowns(40, seed=12)
    local = footstrike.evaluate(q, qdot, s)
    with footstrike.Client(daemon.prefix, ready_timeout=30, pipeline=77, subject=3) as client:
        assert client.source == (77, 3)
        assert client.try_recv() is None
        sequences = [client.submit(q[i], qdot[i], s[i], capture_time_ns=1000 + i) for i in range(40)]
        assert sequences == list(range(40))
        replies = list(client.results(timeout=30))
        assert client.stats()["submitted"] == 40
    assert [r["sequence"] for r in replies] == sequences
    for i, r in enumerate(replies):
        assert r["reply"] == "result" and r["status"] == "ok" and r["error"] is None
        assert r["source"] == {"pipeline": 77, "subject": 3, "foot": "unknown"}
        assert r["capture_time_ns"] == 1000 + i and r["status_code"] == 0
        for key in SCALARS:
            assert bits(r[key]) == bits(local[key][i])
        assert (bits(r["qdot_plus"]) == bits(local["qdot_plus"][i])).all()


def test_a_rejected_touchdown_is_a_reply_not_an_exception(daemon):
    with footstrike.Client(daemon.prefix, ready_timeout=30) as client:
        client.submit([0.0] * 5, [0.0, -1.0, 0.0, 0.0, 0.0], 2.0)
        r = client.recv(timeout=30)
        assert r["status"] == "error" and r["status_code"] == 3
        assert r["error"] == "strike_index = 2.0 is outside [0, 1] (0 = heel, 1 = toe)"
        assert math.isnan(r["cmske"])
        # Nothing in flight: recv waits out its timeout.
        with pytest.raises(footstrike.ResultTimeoutError) as e:
            client.recv(timeout=0.2)
        assert isinstance(e.value, TimeoutError)
        with pytest.raises(ValueError, match="q must have 5 values"):
            client.submit([0.0] * 4, [0.0] * 5, 0.0)


def test_the_daemons_body_sets(start_daemon):
    d = start_daemon("bodies", config='[body.1]\nname = "heavier"\nm_b = 66.0\nl_s = 0.47\n')
    q, qdot, s = touchdowns(50, seed=13)
    with footstrike.Client(d.prefix, ready_timeout=30) as client:
        remote = client.evaluate(q, qdot, s, body_id=1, timeout=30)
        unknown = client.evaluate(q[0], qdot[0], s[0], body_id=9, timeout=30)
    assert_same_result(remote, footstrike.evaluate(q, qdot, s, body=footstrike.Body(m_b=66.0, l_s=0.47)))
    assert unknown["error"] == "body_id = 9 names no body-parameter set of the daemon"


def test_no_daemon_is_a_clear_error():
    with pytest.raises(footstrike.DaemonNotReachableError) as e:
        footstrike.Client(unique_prefix("nobody"), ready_timeout=0.5)
    assert "no footstrike daemon answered" in str(e.value)
    assert isinstance(e.value, ConnectionError) and isinstance(e.value, footstrike.ClientError)
    assert e.value.timeout == 0.5 and e.value.prefix.startswith("pytest-nobody-")
    with pytest.raises(footstrike.InvalidPrefixError):
        footstrike.Client("x" * 300, ready_timeout=0.5)
    with pytest.raises(ValueError, match="ready_timeout"):
        footstrike.Client(unique_prefix("x"), ready_timeout=-1)


# Another footstrike version's touchdown service (on the version-2 name the client opens):
# another layout under another type name. It
# runs in a process of its own, as another version would: iceoryx2's Python package and the
# iceoryx2 inside footstrike are two copies of the library, and in one process they do not
# see each other's services as another process does.
OTHER_VERSION = """
import ctypes, sys, iceoryx2 as iox2

class OtherTouchdown(ctypes.Structure):
    _fields_ = [("version", ctypes.c_uint32), ("strike_index", ctypes.c_double)]

    @staticmethod
    def type_name():
        return "footstrike::TouchdownStateV2@9"

node = iox2.NodeBuilder.new().create(iox2.ServiceType.Ipc)
name = iox2.ServiceName.new(sys.argv[1] + "/v2/touchdown")
service = node.service_builder(name).publish_subscribe(OtherTouchdown).open_or_create()
print("ready", flush=True)
sys.stdin.read()
"""


def test_an_incompatible_service_is_a_clear_error():
    pytest.importorskip("iceoryx2")
    prefix = unique_prefix("incompatible")
    other = subprocess.Popen(
        [sys.executable, "-c", OTHER_VERSION, prefix],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert other.stdout.readline().strip() == "ready"
        with pytest.raises(footstrike.IncompatibleServiceError) as e:
            footstrike.Client(prefix, ready_timeout=0.5)
        assert e.value.service == f"{prefix}/v2/touchdown"
        assert e.value.kind == "Incompatible"
        assert "same footstrike version" in str(e.value)
        assert isinstance(e.value, footstrike.ServiceOpenError)
    finally:
        other.stdin.close()
        other.wait(timeout=30)


def test_timeouts_too_long_for_a_clock_wait_a_century_and_bad_ones_are_value_errors(daemon):
    q, qdot, s = touchdowns(3, seed=13)
    local = footstrike.evaluate(q, qdot, s)
    # 1e30 s is beyond what a Duration holds, 1e19 s beyond what a deadline can be added to.
    with footstrike.Client(daemon.prefix, ready_timeout=1e30, stall_timeout=1e19) as client:
        remote = client.evaluate(q, qdot, s, timeout=1e30)
        client.submit(q[0], qdot[0], s[0])
        r = client.recv(timeout=1e19)
        for bad in (0.0, -1.0, math.inf, math.nan):
            with pytest.raises(ValueError, match="timeout must be a positive number of seconds"):
                client.recv(timeout=bad)
    assert_same_result(remote, local)
    assert r["status"] == "ok" and bits(r["cmske"]) == bits(local["cmske"][0])


def test_a_closed_client_says_so(daemon):
    client = footstrike.Client(daemon.prefix, ready_timeout=30)
    client.close()
    assert client.closed
    with pytest.raises(footstrike.ClientError, match="closed"):
        client.evaluate([0.0] * 5, [0.0, -1.0, 0.0, 0.0, 0.0], 0.0)


def test_model_options_pass_through_the_daemon(daemon):
    # The client speaks version 2 of the wire: each touchdown carries its options, and the
    # daemon's result is the library's, bit for bit, for every variant and every bad value.
    q, qdot, s = touchdowns(300, seed=21)
    restitution = np.linspace(0.0, 1.2, 300)  # the last rows out of range: their own errors
    with footstrike.Client(daemon.prefix, ready_timeout=30) as client:
        for options in VARIANTS:
            remote = client.evaluate(q, qdot, s, timeout=30, **options)
            assert_same_result(remote, footstrike.evaluate(q, qdot, s, **options))
        remote = client.evaluate(q, qdot, s, timeout=30, ankle="locked", restitution=restitution)
        local = footstrike.evaluate(q, qdot, s, ankle="locked", restitution=restitution)
        assert_same_result(remote, local)
        assert (remote["status"][restitution > 1.0] == "error").all()
        client.submit(q[0], qdot[0], s[0], friction=0.05, knee="locked")
        (reply,) = list(client.results(timeout=30))
        one = footstrike.evaluate(q[0], qdot[0], s[0], friction=0.05, knee="locked")
        for key in footstrike.RESULT_KEYS:
            assert (bits(reply[key]) == bits(one[key])).all(), key
        with pytest.raises(TypeError, match="'stiffness'"):
            client.evaluate(q, qdot, s, stiffness=1.0)
        with pytest.raises(ValueError, match="restitution and friction take one value"):
            client.submit(q[0], qdot[0], s[0], restitution=[0.1, 0.2])


def test_a_registered_body_is_used_and_limited(start_daemon):
    # A body registered at run time is the one the daemon evaluates with, bit for bit as
    # footstrike.evaluate with that body; the daemon's limit per client refuses the one too many
    # with its documented status, and keeps serving.
    d = start_daemon("bodies", config="[clients]\nmax_bodies = 2\n")
    q, qdot, s = touchdowns(50, seed=13)
    runner = footstrike.Body.scaled_to(58.0, 1.64)
    with footstrike.Client(d.prefix, ready_timeout=30) as client:
        first = client.register_body(runner)
        second = client.register_body(footstrike.Body.scaled_to(90.0, 1.92))
        assert first != second and 0 not in (first, second)
        with pytest.raises(footstrike.BodyRefusedError) as refused:
            client.register_body(runner)
        assert refused.value.status == "TooManyBodies" and refused.value.value == 2
        remote = client.evaluate(q, qdot, s, body_id=first, timeout=30)
        assert_same_result(remote, footstrike.evaluate(q, qdot, s, body=runner))
        default = client.evaluate(q, qdot, s, timeout=30)
        assert_same_result(default, footstrike.evaluate(q, qdot, s))
        assert not np.array_equal(remote["effective_mass"], default["effective_mass"])
        client.remove_body(second)
        with pytest.raises(footstrike.BodyRefusedError) as refused:
            client.remove_body(second)
        assert refused.value.status == "InvalidBodyId"
        # The removed one's slot is free again; a touchdown naming a removed id is refused.
        client.register_body(runner)
        gone = client.evaluate(q[0], qdot[0], s[0], body_id=second, timeout=30)
        assert gone["status"] == "error" and "body" in gone["error"].lower()
