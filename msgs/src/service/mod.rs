//! The daemon's iceoryx2 services: their names, their quality of service, how to open them,
//! the readiness probe, how a receiver re-checks after an empty wake-up and how long a wait
//! may be. Daemon and clients both take them from here, so the two sides cannot
//! drift apart.
//!
//! | service | pattern | payload |
//! |---|---|---|
//! | `<prefix>/touchdown` | publish-subscribe | [`TouchdownState`](crate::TouchdownState) |
//! | `<prefix>/touchdown` | event | "a touchdown was published" |
//! | `<prefix>/impact` | publish-subscribe | [`ImpactResult`](crate::ImpactResult) |
//! | `<prefix>/impact` | event | "a result was published" |
//! | `<prefix>/v2/touchdown` | publish-subscribe | [`TouchdownStateV2`](crate::TouchdownStateV2) |
//! | `<prefix>/v2/touchdown` | event | "a touchdown was published" |
//! | `<prefix>/v2/impact` | publish-subscribe | [`ImpactResultV2`](crate::ImpactResultV2) |
//! | `<prefix>/v2/impact` | event | "a result was published" |
//! | `<prefix>/v2/impact/<client>` | publish-subscribe | [`ImpactResultV2`](crate::ImpactResultV2): one client's results and control answers |
//! | `<prefix>/v2/impact/<client>` | event | "a result was published" |
//! | `<prefix>/v2/remote/<client>` | publish-subscribe + event | as `<prefix>/v2/impact/<client>`, for a client on another host ([`REMOTE_CLIENT_BIT`]) |
//! | `<prefix>/v2/control` | publish-subscribe | [`ControlRequest`](crate::ControlRequest) |
//! | `<prefix>/v2/control` | event | "a request was published" |
//!
//! Each version has services of its own (iceoryx2 checks the payload type on open), with the
//! same [`ServiceLimits`] as version 1: the touchdown limits for both touchdown services, the
//! result limits for both result services. A client's own result service,
//! `<prefix>/v2/impact/<client>`, is created by that client with
//! [`ServiceLimits::CLIENT_IMPACT`] (two nodes at most: the client's and the daemon's) and
//! opened, never created, by the daemon.
//!
//! iceoryx2 keeps publish-subscribe and event services apart by messaging pattern, so each
//! pub/sub service and its wake-up event share one name.
//!
//! - [`config`]: iceoryx2's own configuration, settled once per process ([`config::load`]).
//! - [`names`]: [`ServiceNames`] under a prefix.
//! - [`limits`]: [`ServiceLimits`], the quality of service iceoryx2 checks on open.
//! - [`open`]: opening (or creating) a service with those limits; [`OpenError`] says why not.
//! - [`probe`]: the readiness handshake's messages.
//! - [`recheck`]: [`Recheck`], bounded re-checks after a wake-up that found no sample.
//! - [`wait`]: the timeouts a listener's timed wait and a deadline can keep
//!   ([`listener_timeout`], [`deadline_after`], [`timeout_from_secs`]).

pub mod config;
pub mod limits;
pub mod names;
pub mod open;
pub mod probe;
pub mod recheck;
pub mod wait;

pub use limits::ServiceLimits;
pub use names::{DEFAULT_PREFIX, REMOTE_CLIENT_BIT, ServiceNames};
pub use open::{
    OpenError, OpenErrorKind, create_event, create_publish_subscribe, open_event,
    open_existing_event, open_existing_publish_subscribe, open_publish_subscribe, service_name,
};
pub use recheck::Recheck;
pub use wait::{
    LONGEST_TIMEOUT, SHORTEST_LISTENER_TIMEOUT, deadline_after, listener_timeout, option_seconds,
    timeout_from_secs,
};
