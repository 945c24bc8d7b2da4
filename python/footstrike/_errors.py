"""The exceptions of footstrike.

Every exception the package raises for a reason of its own derives from
:class:`FootstrikeError`; where a built-in exception says the same (a bad value, a connection
that failed, a wait that timed out) it derives from that one too, so ``except ValueError`` or
``except TimeoutError`` catch them as well.
"""

from __future__ import annotations


class FootstrikeError(Exception):
    """Base class of the exceptions of footstrike."""


class BodyParameterError(FootstrikeError, ValueError):
    """Body parameters that do not describe a physical body (or a TOML file that does not
    parse): every value finite and positive, each centre of mass inside its segment.

    ``parameter`` names the offending parameter (``"m_b"`` ... ``"d_f"``, ``"mass"``,
    ``"height"``) where one is known, else ``None``.
    """

    parameter: str | None = None


class TrialError(FootstrikeError, ValueError):
    """A trial manifest or one of its data files could not be read."""


class ClientError(FootstrikeError):
    """A call of :class:`footstrike.Client` failed (rejected touchdowns are not errors: their
    results say why)."""


class DaemonNotReachableError(ClientError, ConnectionError):
    """No daemon answered the readiness probe in time: nothing serves the prefix
    (``footstrike serve --prefix PREFIX`` is not running, or runs as another user or with
    another iceoryx2 configuration). ``prefix`` and ``timeout`` (seconds) say which and how
    long."""

    prefix: str | None = None
    timeout: float | None = None


class ServiceOpenError(ClientError):
    """One of the daemon's iceoryx2 services could not be opened. ``service`` is its name and
    ``kind`` iceoryx2's reason as footstrike classifies it (``"SharedMemoryUnavailable"``,
    ``"PermissionDenied"``, ...)."""

    service: str | None = None
    kind: str | None = None


class IncompatibleServiceError(ServiceOpenError):
    """The prefix is served with other settings: another footstrike version (another message
    layout) or other service limits. Client and daemon must be the same version."""


class InvalidPrefixError(ClientError, ValueError):
    """The prefix does not give valid iceoryx2 service names."""

    prefix: str | None = None


class ResultTimeoutError(ClientError, TimeoutError):
    """No result arrived within the timeout (``timeout``, seconds)."""

    timeout: float | None = None


class DaemonStalledError(ClientError, TimeoutError):
    """The daemon took no touchdown for the stall timeout: its input buffer stayed full (it is
    frozen, or overwhelmed for that long). The touchdown was not sent."""

    timeout: float | None = None


class DisconnectedError(ClientError, ConnectionError):
    """The touchdown reached no daemon: it has stopped. Nothing was sent; later calls send
    again once a daemon answers on the prefix."""


class ResultLostError(ClientError):
    """The daemon answered a later touchdown of the same source first: this result was
    lost."""


class InFlightLimitError(ClientError):
    """As many touchdowns as the in-flight limit await their results: receive some before
    submitting more."""


class BodyRefusedError(ClientError):
    """The daemon refused to register or remove a body. ``status`` is its reason:
    ``"InvalidBody"`` (a parameter is not physical: ``index`` in Table 1's order, ``value``),
    ``"TooManyBodies"`` (``value`` the daemon's maximum per client), ``"InvalidBodyId"`` (not
    a body of this client), ``"TooManyClients"`` or ``"InvalidRequest"``."""

    status: str | None = None
    index: int | None = None
    value: float | None = None


__all__ = [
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
