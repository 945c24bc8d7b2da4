//! The daemon (`footstrike serve`): touchdown states in, impact results out, over iceoryx2
//! zero-copy shared memory.
//!
//! Thin glue: every version-1 message goes through [`crate::evaluation::impact_result`],
//! every version-2 message through [`crate::evaluation::impact_result_v2`] (the model
//! options it carries, evaluated by the same `evaluate_with` as `footstrike eval`); this module
//! only moves messages, keeps counters and logs. Both versions are served at once, each on
//! its own services.
//! See `docs/daemon.md` for the behaviour as seen from outside.
//!
//! - [`config`]: defaults and the optional TOML file.
//! - [`bodies`]: the body-parameter sets and the answer to one message (probe or touchdown).
//! - [`ports`]: the iceoryx2 services, their QoS, and the slow-subscriber drop policy.
//! - [`clients`]: version-2 clients: each one's result service, registered bodies, and who
//!   may speak for it.
//! - [`daemon`]: the WaitSet event loop, in-process ([`Daemon::spawn`]) or on the caller's
//!   thread ([`Daemon::run`]).
//! - [`stats`]: counters and the periodic stats log.
//! - [`shutdown`]: SIGINT/SIGTERM and [`StopHandle`].
//! - [`logging`]: the `tracing` subscriber and iceoryx2's log routing.
//!
//! ```no_run
//! use footstrike::service::{Daemon, DaemonConfig};
//! let daemon = Daemon::spawn(DaemonConfig::with_prefix("lab3")).unwrap();
//! // ... clients publish on lab3/touchdown (lab3/v2/touchdown) and read lab3/impact
//! // (lab3/v2/impact) ...
//! let stats = daemon.stop().unwrap();
//! println!("answered {} touchdowns", stats.received);
//! ```

pub mod bodies;
pub mod clients;
pub mod config;
pub mod daemon;
pub mod logging;
pub mod ports;
pub mod shutdown;
pub mod stats;

pub use bodies::{Answered, BodySets, RegisteredBodies};
pub use clients::ClientCounters;
pub use config::{ClientLimits, ConfigError, DaemonConfig};
pub use daemon::{Daemon, DaemonError, RunningDaemon, StopReason};
pub use logging::LogFormat;
pub use shutdown::StopHandle;
pub use stats::{SourceStats, Stats};
