"""footstrike: how hard each foot strike hits.

The touchdown impact model of Bencsik & Zelei (*Running Form Analysis Based on Impact Dynamics
- A Minimally Complex Mechanical Model*) for one running leg: a planar 5-DoF model (foot,
shank, thigh and a point mass for the rest of the body) with generalised coordinates
``q = [x_A, y_A, alpha, beta, gamma]`` (eq. 1; toe position in m, foot, shank and thigh angles
in rad). At touchdown the ground contact at strike index ``s`` (0 heel, 1 toe) is a perfectly
inelastic, no-slip impact; the model gives the post-impact velocities (eq. 7), the kinetic
energy the impact absorbs (the CMSKE ``T_c``, eq. 13) and its share ``T_c / T``, the effective
mass, the critical friction coefficient (eq. 12) and the contact impulse.

- :func:`evaluate`: the model on one touchdown or on N of them (numpy arrays), on all cores.
- :class:`Body`: the body parameters (Table 1, scaled to a subject, or from TOML).
- :class:`Client`: a running ``footstrike serve`` daemon, over iceoryx2 shared memory.
- :func:`read_trial`: a recorded gait's touchdowns, as ``footstrike-replay`` reports them.
- :mod:`footstrike.interop`: the daemon's message layouts as ctypes structures, for
  iceoryx2's own Python package.

The numbers are those of the Rust library and of ``footstrike eval``, bit for bit: every path
here goes through the same Rust function.
"""

from __future__ import annotations

import os
from typing import Any, Iterator

import numpy as np

from . import _footstrike as _native
from ._errors import (
    BodyParameterError,
    ClientError,
    DaemonNotReachableError,
    DaemonStalledError,
    DisconnectedError,
    FootstrikeError,
    IncompatibleServiceError,
    InFlightLimitError,
    BodyRefusedError,
    InvalidPrefixError,
    ResultLostError,
    ResultTimeoutError,
    ServiceOpenError,
    TrialError,
)
from ._footstrike import DEFAULT_PREFIX, PING_BODY_ID, SCHEMA_VERSION, Body

__version__: str = _native.__version__

#: The results of the paper's model, the keys of a version-1 wire result (what a client of the
#: first wire version, such as the ctypes structures of ``footstrike.interop``, receives).
PAPER_RESULT_KEYS: tuple[str, ...] = (
    "qdot_plus",
    "kinetic_energy",
    "kinetic_energy_after",
    "cmske",
    "cmske_ratio",
    "effective_mass",
    "critical_friction",
    "impulse",
)

#: The keys of a result, in the order of ``footstrike eval``'s output line (``status`` and
#: ``error`` say whether the row was evaluated and, if not, why): the paper's, then those of
#: the model's variants.
RESULT_KEYS: tuple[str, ...] = PAPER_RESULT_KEYS + (
    "friction_needed",
    "joint_impulse",
    "slid",
    "slip_velocity",
)

#: The model options :func:`evaluate` and :meth:`Client.evaluate` accept as keyword
#: arguments, with the paper's model as their defaults (``footstrike eval``'s input keys and
#: ``--ankle``/``--knee``/``--leg``/``--restitution``/``--friction``; ``docs/variants.md``):
#:
#: - ``ankle``, ``knee``: ``"free"`` (the paper) or ``"locked"`` for the impact;
#: - ``leg``: ``"full"`` (the paper's five-DoF leg) or ``"foot-shank"``;
#: - ``restitution``: coefficient of restitution ``e`` in [0, 1] (0, perfectly plastic, the
#:   paper), a number or one per row;
#: - ``friction``: floor friction coefficient ``mu >= 0``, a number or one per row; ``None``
#:   (the paper): the contact never slips.
MODEL_OPTIONS: dict[str, Any] = {
    "ankle": "free",
    "knee": "free",
    "leg": "full",
    "restitution": 0.0,
    "friction": None,
}

#: Result keys of one value per row (the others: ``qdot_plus`` 5, ``impulse`` and
#: ``joint_impulse`` 2 per row).
_SCALAR_KEYS = tuple(
    k for k in RESULT_KEYS if k not in ("qdot_plus", "impulse", "joint_impulse")
)


def _options(function: str, options: dict[str, Any]) -> tuple[Any, ...]:
    """The model options as the native functions take them: ``ankle``, ``knee``, ``leg``
    (str), ``restitution`` ((1,) or (N,) float64) and ``friction`` (the same, or ``None``).
    An unknown keyword is a ``TypeError`` naming it; a value of the wrong kind a
    ``ValueError``."""
    for name in options:
        if name not in MODEL_OPTIONS:
            known = ", ".join(MODEL_OPTIONS)
            raise TypeError(
                f"{function}() got an unexpected keyword argument {name!r}: not a model "
                f"option of footstrike {__version__} (model options: {known})"
            )
    o = {**MODEL_OPTIONS, **options}
    for name in ("ankle", "knee", "leg"):
        if not isinstance(o[name], str):
            raise ValueError(f"{name} must be a str, found {o[name]!r}")

    def column(name: str) -> np.ndarray:
        a = np.asarray(o[name], dtype=np.float64)
        if a.ndim > 1:
            raise ValueError(f"{name} must be a number or of shape (N,), found shape {a.shape}")
        return np.ascontiguousarray(a.reshape(-1))

    friction = None if o["friction"] is None else column("friction")
    return o["ankle"], o["knee"], o["leg"], column("restitution"), friction


def _rows(q: Any, qdot: Any, strike_index: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
    """The inputs as float64 C-contiguous (N, 5), (N, 5) and (N,) arrays (N may be 1 for an
    input that every row shares), and whether they describe a single touchdown."""
    arrays = []
    for name, value in (("q", q), ("qdot", qdot)):
        a = np.asarray(value, dtype=np.float64)
        if a.ndim not in (1, 2) or a.shape[-1] != 5:
            raise ValueError(
                f"{name} must have shape (5,) or (N, 5) [x_A, y_A, alpha, beta, gamma], "
                f"found shape {a.shape}"
            )
        arrays.append(a)
    s = np.asarray(strike_index, dtype=np.float64)
    if s.ndim > 1:
        raise ValueError(f"strike_index must be a number or of shape (N,), found shape {s.shape}")
    single = arrays[0].ndim == 1 and arrays[1].ndim == 1 and s.ndim == 0
    return (
        np.ascontiguousarray(arrays[0].reshape(-1, 5)),
        np.ascontiguousarray(arrays[1].reshape(-1, 5)),
        np.ascontiguousarray(s.reshape(-1)),
        single,
    )


def _result(raw: dict[str, Any], single: bool) -> dict[str, Any]:
    """The dict of results from the native columns: arrays of N rows, or scalars (and arrays
    of 5 and 2 values) for a single touchdown."""
    n = raw["rows"]
    error = np.empty(n, dtype=object)  # every element None
    for i, message in raw["errors"].items():
        error[i] = message
    status = raw["status"].view(np.dtype("U5"))  # "ok" or "error", written by the native part
    out: dict[str, Any] = {key: raw[key] for key in RESULT_KEYS}
    out["status"] = status
    out["error"] = error
    if single:
        for key in RESULT_KEYS:
            value = out[key][0]
            if isinstance(value, np.ndarray):
                out[key] = value
            elif key == "slid":
                out[key] = bool(value)
            else:
                out[key] = float(value)
        out["status"] = str(status[0])
        out["error"] = error[0]
    return out


def evaluate(
    q: Any,
    qdot: Any,
    strike_index: Any,
    body: Body | None = None,
    **options: Any,
) -> dict[str, Any]:
    """Evaluates touchdowns with the impact model.

    ``q`` and ``qdot`` have shape (5,) for one touchdown or (N, 5) for N; ``strike_index`` is a
    number or of shape (N,). An input with a single row is shared by all N. SI units and
    radians, as ``footstrike eval``: ``q = [x_A, y_A, alpha, beta, gamma]`` (m, m, rad, rad,
    rad), ``qdot`` its pre-impact rate (m/s, rad/s), ``strike_index`` in [0, 1] (0 heel, 1
    toe). ``body`` defaults to Table 1.

    Returns a dict with the keys of ``footstrike eval``'s output line:

    - ``qdot_plus`` (N, 5): post-impact velocities ``P_a qdot-`` (eq. 7);
    - ``kinetic_energy``, ``kinetic_energy_after`` (N): ``T`` and ``T+``, J;
    - ``cmske`` (N): ``T_c = T - T+`` (eq. 13), J, the energy the impact absorbs;
    - ``cmske_ratio`` (N): ``T_c / T``;
    - ``effective_mass`` (N): ``m_e``, the ``y_A`` entry of ``P_c^T M P_c``, kg;
    - ``critical_friction`` (N): ``mu_c`` (eq. 12);
    - ``impulse`` (N, 2): contact impulse ``[tangential, normal]``, N s;
    - ``friction_needed`` (N): ``|impulse_t / impulse_n|`` of the sticking impulse, the least
      floor friction with which the foot sticks; NaN where ``eval`` prints ``null`` (the
      sticking impulse does not press the foot on the ground);
    - ``joint_impulse`` (N, 2): impulsive moments of the locked joints ``[ankle, knee]``,
      N m s (0 where free);
    - ``slid`` (N, bool): whether the contact slid (only with a floor ``friction``);
    - ``slip_velocity`` (N): tangential velocity of the contact point after the impact, m/s;

    and per row ``status`` (``"ok"`` or ``"error"``) and ``error`` (``None``, or why the row
    was rejected: the message of ``eval``, e.g. ``"strike_index = 1.5 is outside [0, 1] (0 =
    heel, 1 = toe)"``). A rejected row has NaN in the numeric fields; the other rows keep
    their results. For a single touchdown the values are scalars (``qdot_plus``, ``impulse``
    and ``joint_impulse`` arrays of 5, 2 and 2), ``status`` a str and ``error`` a str or
    ``None``.

    ``**options`` are the model options of :data:`MODEL_OPTIONS` (``ankle``, ``knee``,
    ``leg``, ``restitution``, ``friction``), the same as in ``eval``'s input lines; without
    them, the paper's model. ``restitution`` and ``friction`` may be given per row. A value the
    model refuses (``restitution=1.5``) is that row's error, as in ``eval``; a setting that
    does not exist (``ankle="stiff"``) is a ``ValueError``, an unknown keyword a
    ``TypeError``.

    The rows are evaluated without the GIL, on all cores for large N. The numeric arrays of
    the result are views of one buffer (one allocation, with transparent huge pages where the
    system offers them); keeping any one of them keeps the whole buffer alive (``.copy()`` one
    to keep only it).
    """
    ankle, knee, leg, restitution, friction = _options("evaluate", options)
    q2, qdot2, s1, single = _rows(q, qdot, strike_index)
    single = single and _scalar_options(options)
    raw = _native.evaluate(q2, qdot2, s1, body, ankle, knee, leg, restitution, friction)
    return _result(raw, single)


def _scalar_options(options: dict[str, Any]) -> bool:
    """Whether no option is given per row."""
    return all(np.ndim(options.get(k)) == 0 for k in ("restitution", "friction"))


class Client(_native._Client):
    """A connection to the footstrike daemon (``footstrike serve``) serving ``prefix``.

    ``Client(prefix="footstrike", *, ready_timeout=5.0, max_in_flight=256,
    stall_timeout=5.0, pipeline=None, subject=0)`` opens the daemon's iceoryx2 services and
    waits up to ``ready_timeout`` seconds for it to answer a readiness probe; it raises
    :class:`DaemonNotReachableError` when no daemon answers and
    :class:`IncompatibleServiceError` when the prefix is served by an incompatible footstrike
    version. ``pipeline`` and ``subject`` make the source id stamped on the touchdowns
    (default: a random pipeline number).

    The client belongs to the thread that created it (iceoryx2's ports are bound to their
    thread): use one client per thread. It is a context manager that closes itself.
    """

    def evaluate(
        self,
        q: Any,
        qdot: Any,
        strike_index: Any,
        *,
        body_id: int = 0,
        timeout: float = 5.0,
        **options: Any,
    ) -> dict[str, Any]:
        """Evaluates touchdowns through the daemon: the same inputs, model options and result
        dict as :func:`footstrike.evaluate` (with the daemon's body ``body_id``, 0 its
        default).

        N touchdowns are pipelined (at most ``max_in_flight`` in flight). ``timeout`` bounds
        each wait for the next result: :class:`ResultTimeoutError` when none arrives for that
        long. A row whose result was lost has the error ``"result lost: ..."``. Replies to
        touchdowns of :meth:`submit` that arrive meanwhile stay queued for :meth:`recv`.
        """
        ankle, knee, leg, restitution, friction = _options("Client.evaluate", options)
        q2, qdot2, s1, single = _rows(q, qdot, strike_index)
        single = single and _scalar_options(options)
        raw = self._evaluate(
            q2, qdot2, s1, int(body_id), float(timeout), ankle, knee, leg, restitution, friction
        )
        return _result(raw, single)

    def submit(
        self,
        q: Any,
        qdot: Any,
        strike_index: float,
        *,
        body_id: int = 0,
        capture_time_ns: int = 0,
        **options: Any,
    ) -> int:
        """Publishes one touchdown (``q``, ``qdot`` of 5 values, the model options of
        :func:`footstrike.evaluate`) without waiting for its result; returns its sequence
        number, which its reply carries. Blocks while the daemon's input buffer is full (at
        most the stall timeout); raises :class:`InFlightLimitError` when ``max_in_flight``
        results are outstanding."""
        ankle, knee, leg, restitution, friction = _options("Client.submit", options)
        return self._submit(
            np.ascontiguousarray(q, dtype=np.float64).reshape(-1),
            np.ascontiguousarray(qdot, dtype=np.float64).reshape(-1),
            float(strike_index),
            int(body_id),
            int(capture_time_ns),
            ankle,
            knee,
            leg,
            restitution,
            friction,
        )

    def results(self, timeout: float = 5.0) -> Iterator[dict[str, Any]]:
        """The replies to submitted touchdowns as they arrive, until none is in flight.

        Each reply is a dict: ``reply`` (``"result"``; ``"lost"`` for a touchdown whose
        result was lost; ``"late"``, ``"duplicate"`` or ``"unknown"`` for results no
        touchdown in flight waits for), ``sequence`` and ``source``, ``status``, ``error``,
        ``status_code`` (the wire code), ``body_id``, ``capture_time_ns``,
        ``compute_time_ns`` and the result fields of :func:`evaluate` for one touchdown.
        Raises :class:`ResultTimeoutError` when no reply arrives for ``timeout`` seconds while
        touchdowns are in flight.
        """
        while True:
            reply = self.try_recv()
            if reply is None:
                if self.in_flight == 0:
                    return
                reply = self.recv(timeout)
            yield reply

    def __enter__(self) -> Client:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class Touchdowns(list):
    """The touchdowns of a trial (:func:`read_trial`): a list of dicts, one per touchdown,
    with the trial's ``name``."""

    name: str

    def __init__(self, rows: list[dict[str, Any]] = (), name: str = "") -> None:
        super().__init__(rows)
        self.name = name

    def to_pandas(self) -> Any:
        """One row per touchdown as a ``pandas.DataFrame`` (needs pandas): ``id``, ``time``,
        ``foot``, ``status``, ``error``, ``strike_index``, ``strike_pattern``,
        ``strike_source``, the state (``q_x_A`` ... ``q_gamma``, ``qdot_x_A`` ...
        ``qdot_gamma``, ``body_id``, ``sequence``) and the results (``qdot_plus_x_A`` ...,
        ``kinetic_energy``, ..., ``impulse_t``, ``impulse_n``, ``friction_needed``,
        ``joint_impulse_ankle``, ``joint_impulse_knee``, ``slid``, ``slip_velocity``). Missing
        values are NaN (or ``None`` in text columns)."""
        try:
            import pandas as pd
        except ImportError as e:
            raise ImportError(
                "Touchdowns.to_pandas() needs pandas: pip install pandas"
            ) from e
        coords = ("x_A", "y_A", "alpha", "beta", "gamma")
        nan = float("nan")
        records = []
        for td in self:
            state = td.get("state") or {}
            r: dict[str, Any] = {
                "id": td.get("id"),
                "time": nan if td.get("time") is None else td["time"],
                "foot": td.get("foot"),
                "status": td.get("status"),
                "error": td.get("error"),
                "strike_index": state.get("strike_index", nan),
                "strike_pattern": td.get("strike_pattern"),
                "strike_source": state.get("strike_source"),
            }
            for key in ("q", "qdot"):
                values = state.get(key) or [nan] * 5
                for c, v in zip(coords, values):
                    r[f"{key}_{c}"] = v
            r["body_id"] = state.get("body_id")
            r["sequence"] = state.get("sequence")
            for c, v in zip(coords, td.get("qdot_plus") or [nan] * 5):
                r[f"qdot_plus_{c}"] = v
            for key in _SCALAR_KEYS:
                value = td.get(key, nan)
                r[key] = nan if value is None else value
            impulse = td.get("impulse") or [nan, nan]
            r["impulse_t"], r["impulse_n"] = impulse
            joint = td.get("joint_impulse") or [nan, nan]
            r["joint_impulse_ankle"], r["joint_impulse_knee"] = joint
            records.append(r)
        return pd.DataFrame.from_records(records)

    def __repr__(self) -> str:
        return f"Touchdowns({self.name!r}, {len(self)} touchdowns)"


def read_trial(manifest_path: str | os.PathLike[str], body: Body | None = None) -> Touchdowns:
    """The touchdowns of a recorded trial (a ``footstrike-replay`` manifest, ``*.toml``),
    evaluated locally: no daemon.

    Touchdowns are detected and turned into states exactly as ``footstrike-replay`` does, and
    each is evaluated with ``body`` (default: the subject's body, Table 1 scaled to the
    manifest's mass and height, which ``footstrike-replay`` registers with the daemon; pass
    ``Body.table_1()`` for the paper's). Each dict is the replay's JSON line for that
    touchdown (``footstrike-replay TRIAL --json`` gives the same lines): ``id``, ``time`` (s), ``foot``, ``status``,
    ``error`` (when rejected), the result fields of ``footstrike eval``, ``strike_pattern``
    (``RFS``/``MFS``/``FFS``) and ``state`` (``strike_index``, ``strike_source``, ``q``,
    ``qdot``, ``body_id``, ``source``, ``sequence``). A touchdown without a state (markers
    missing, too close to the start) has only ``id``, ``time``, ``foot``, ``status`` and
    ``error``. Raises :class:`TrialError` when the manifest or its files cannot be read.
    """
    name, rows = _native.read_trial(os.fspath(manifest_path), body)
    return Touchdowns(rows, name=name)


__all__ = [
    "Body",
    "Client",
    "Touchdowns",
    "evaluate",
    "read_trial",
    "RESULT_KEYS",
    "PAPER_RESULT_KEYS",
    "MODEL_OPTIONS",
    "SCHEMA_VERSION",
    "PING_BODY_ID",
    "DEFAULT_PREFIX",
    "FootstrikeError",
    "BodyParameterError",
    "TrialError",
    "ClientError",
    "DaemonNotReachableError",
    "ServiceOpenError",
    "IncompatibleServiceError",
    "InvalidPrefixError",
    "ResultTimeoutError",
    "DaemonStalledError",
    "DisconnectedError",
    "ResultLostError",
    "InFlightLimitError",
    "BodyRefusedError",
]
