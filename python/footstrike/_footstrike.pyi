"""Type stubs of the native module footstrike._footstrike (Rust, pyo3).

The public names are re-exported by :mod:`footstrike`; use them from there.
"""

from os import PathLike
from typing import Any, ClassVar

import numpy as np
import numpy.typing as npt

SCHEMA_VERSION: int
PING_BODY_ID: int
DEFAULT_PREFIX: str
__version__: str

class Body:
    """A validated set of body parameters (SI units: kg, kg m^2, m).

    ``Body()`` is Table 1 of Bencsik & Zelei; keyword arguments override single parameters,
    e.g. ``Body(m_b=64.0, j_f=6.26e-3)``. Raises ``BodyParameterError`` (a ``ValueError``)
    naming the parameter when a value is not finite and positive or a centre of mass lies
    outside its segment, ``TypeError`` for an unknown name.
    """

    parameter_names: ClassVar[tuple[str, ...]]

    def __init__(
        self,
        *,
        m_b: float = ...,
        m_t: float = ...,
        m_s: float = ...,
        m_f: float = ...,
        j_t: float = ...,
        j_s: float = ...,
        j_f: float = ...,
        l_t: float = ...,
        l_s: float = ...,
        l_f: float = ...,
        d_t: float = ...,
        d_s: float = ...,
        d_f: float = ...,
    ) -> None: ...
    @staticmethod
    def table_1() -> Body:
        """Table 1: an average 24-year-old male of 72.96 kg and 1.731 m."""
    @staticmethod
    def scaled_to(mass_kg: float, height_m: float) -> Body:
        """Table 1 scaled by geometric similarity: masses times ``mass_kg / 72.96``, lengths
        times ``height_m / 1.731``, inertias times both."""
    @staticmethod
    def from_toml(path: str | PathLike[str]) -> Body:
        """A TOML file of overrides on Table 1 (keys ``m_b`` ... ``d_f``), as
        ``footstrike eval --params`` reads it."""
    @staticmethod
    def from_toml_str(text: str) -> Body:
        """The same from TOML text."""
    def to_dict(self) -> dict[str, float]:
        """``{name: value}`` in the order of Table 1."""
    @property
    def total_mass(self) -> float:
        """``m_0 = m_b + m_t + m_s + m_f``, kg."""
    @property
    def m_b(self) -> float:
        """Point mass at the hip (trunk, arms, head, other leg), kg."""
    @property
    def m_t(self) -> float:
        """Thigh mass, kg."""
    @property
    def m_s(self) -> float:
        """Shank mass, kg."""
    @property
    def m_f(self) -> float:
        """Foot mass, kg."""
    @property
    def j_t(self) -> float:
        """Thigh moment of inertia about its centre of mass, kg m^2."""
    @property
    def j_s(self) -> float:
        """Shank moment of inertia about its centre of mass, kg m^2."""
    @property
    def j_f(self) -> float:
        """Foot moment of inertia about its centre of mass, kg m^2."""
    @property
    def l_t(self) -> float:
        """Thigh length, knee to hip, m."""
    @property
    def l_s(self) -> float:
        """Shank length, ankle to knee, m."""
    @property
    def l_f(self) -> float:
        """Foot length, toe to ankle, m."""
    @property
    def d_t(self) -> float:
        """Thigh centre of mass from the hip, m."""
    @property
    def d_s(self) -> float:
        """Shank centre of mass from the knee, m."""
    @property
    def d_f(self) -> float:
        """Foot centre of mass from the ankle, m."""
    def __eq__(self, other: object) -> bool: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, float]]: ...

def evaluate(
    q: npt.NDArray[np.float64],
    qdot: npt.NDArray[np.float64],
    strike_index: npt.NDArray[np.float64],
    body: Body | None,
    ankle: str,
    knee: str,
    leg: str,
    restitution: npt.NDArray[np.float64],
    friction: npt.NDArray[np.float64] | None,
    fill: tuple[float, int] | None = None,
) -> dict[str, Any]:
    """Raw result columns for (N, 5), (N, 5), (N,) float64 C-contiguous inputs and the model
    options (``restitution`` and ``friction`` of shape (N,); N may be 1 for an input shared
    by all rows): ``rows``, the result fields as arrays with NaN in rejected rows,
    ``status`` (uint32, 5 N code points: ``status.view("U5")`` is ``"ok"`` or ``"error"`` per
    row) and ``errors`` (``{row: message}``). The GIL is released while the rows are
    evaluated, on all cores for large N. ``fill`` (for tests): start the result buffers with
    this number and code point instead of uninitialised. Use ``footstrike.evaluate``."""

def read_trial(
    manifest_path: str | PathLike[str], body: Body | None = None
) -> tuple[str, list[dict[str, Any]]]:
    """``(trial name, [the replay's JSON line of each touchdown, parsed])``. Use
    ``footstrike.read_trial``."""

class _Client:
    """The native client; ``footstrike.Client`` derives from it.

    Every timeout is a positive, finite number of seconds (else ``ValueError``); one longer
    than about a century waits a century."""

    def __init__(
        self,
        prefix: str = "footstrike",
        *,
        ready_timeout: float = 5.0,
        max_in_flight: int = 256,
        stall_timeout: float = 5.0,
        pipeline: int | None = None,
        subject: int = 0,
    ) -> None: ...
    @property
    def prefix(self) -> str:
        """The service prefix."""
    @property
    def source(self) -> tuple[int, int]:
        """``(pipeline, subject)`` stamped on this client's touchdowns."""
    @property
    def in_flight(self) -> int:
        """Touchdowns submitted whose results have not arrived yet."""
    @property
    def max_in_flight(self) -> int:
        """Most touchdowns in flight at once."""
    @property
    def closed(self) -> bool:
        """Whether ``close()`` was called."""
    def stats(self) -> dict[str, int]:
        """Counters since the client connected: ``submitted``, ``results``, ``lost``,
        ``late``, ``duplicates``, ``unknown``, ``foreign``, ``probes``."""
    def close(self) -> None:
        """Closes the connection; later calls raise ``ClientError``."""
    def register_body(self, body: Body) -> int:
        """Registers ``body`` with the daemon for this client's touchdowns and returns its id
        (for ``body_id``); kept until ``remove_body``, ``close`` or the client's end, and
        registered again by the client itself after a daemon restart. The daemon's refusal
        (``TooManyBodies``, ``InvalidBody``, ...) raises ``BodyRefusedError``."""
    def remove_body(self, body_id: int) -> None:
        """Removes the body ``body_id`` this client registered (``BodyRefusedError`` with
        ``status == "InvalidBodyId"`` for an id it does not hold)."""
    def recv(self, timeout: float = 5.0) -> dict[str, Any]:
        """The next reply, waiting up to ``timeout`` seconds (``ResultTimeoutError``)."""
    def try_recv(self) -> dict[str, Any] | None:
        """The next reply if one has arrived, else ``None``; never blocks."""
    def _evaluate(
        self,
        q: npt.NDArray[np.float64],
        qdot: npt.NDArray[np.float64],
        strike_index: npt.NDArray[np.float64],
        body_id: int,
        timeout: float,
        ankle: str,
        knee: str,
        leg: str,
        restitution: npt.NDArray[np.float64],
        friction: npt.NDArray[np.float64] | None,
    ) -> dict[str, Any]: ...
    def _submit(
        self,
        q: npt.NDArray[np.float64],
        qdot: npt.NDArray[np.float64],
        strike_index: float,
        body_id: int,
        capture_time_ns: int,
        ankle: str,
        knee: str,
        leg: str,
        restitution: npt.NDArray[np.float64],
        friction: npt.NDArray[np.float64] | None,
    ) -> int: ...
