//! Client of the footstrike daemon (`footstrike serve`): submit touchdown states, receive
//! impact results, over iceoryx2 zero-copy shared memory.
//!
//! ```no_run
//! use std::time::Duration;
//! use footstrike_client::{Client, ClientError};
//! use footstrike_msgs::{JointSetting, ModelOptions, TouchdownStateV2};
//!
//! # fn main() -> Result<(), ClientError> {
//! // Waits up to 5 s for the daemon on prefix "footstrike" to answer a readiness probe.
//! let mut client = Client::connect("footstrike")?;
//! // Heel strike, knee extended 15 degrees behind, falling at 1 m/s.
//! // Source and sequence are set by the client.
//! let touchdown = TouchdownStateV2::from_motion(
//!     0.0,
//!     [0.0, 0.0, 0.0, 15f64.to_radians(), 15f64.to_radians()],
//!     [0.0, -1.0, 0.0, 0.0, 0.0],
//! );
//! let result = client.evaluate(touchdown, Duration::from_secs(1))?;
//! println!("T_c/T = {:.3}", result.cmske_ratio);
//! // The same touchdown with the ankle locked for the impact.
//! let locked = ModelOptions { ankle: JointSetting::Locked, ..ModelOptions::PAPER };
//! let result = client.evaluate(touchdown.with_options(locked), Duration::from_secs(1))?;
//! println!("T_c/T = {:.3}, ankle impulse {:.3} N m s", result.cmske_ratio, result.joint_impulse[0]);
//! # Ok(())
//! # }
//! ```
//!
//! - [`Client`]: one connection (one thread: iceoryx2 ports are not `Send`), on one wire
//!   version: version 2 by default (touchdowns carry the model options, results the
//!   variants' outputs), version 1 with [`ClientBuilder::wire`]`::<`[`V1`](footstrike_msgs::V1)`>()`.
//!   [`Client::evaluate`] is a blocking round trip; [`Client::submit`] with
//!   [`Client::try_recv`] / [`Client::recv_timeout`] pipelines many touchdowns.
//! - [`Pending`]: matches results to touchdowns by `(source, sequence)` ([`Ticket`]) and
//!   reports lost, duplicate and unknown results; the client uses it internally, and it is
//!   public for callers that track touchdowns of their own.
//! - [`ClientError`]: typed errors; the library never panics on the daemon's behaviour.
//!
//! Wire types and the service definitions come from [`footstrike_msgs`]; the services are
//! `<prefix>/v2/touchdown`, `<prefix>/v2/control` and the client's own
//! `<prefix>/v2/impact/<id>` (created by the client; `<prefix>/v2/remote/<id>` behind the
//! zenoh tunnel), version 1: `<prefix>/touchdown` and `<prefix>/impact`, opened through
//! [`footstrike_msgs::service`] with the daemon's settings. A version-2 client registers
//! body-parameter sets with [`Client::register_body`].

mod client;
mod error;
pub mod pending;

pub use client::{Client, ClientBuilder, ClientStats, Reply};
pub use error::{BodyError, ClientError, NodeError, PortError};
pub use footstrike_msgs;
pub use pending::{Match, Pending, Ticket};

/// The README's example, compiled as a doc test so that it cannot go stale.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeExample;
