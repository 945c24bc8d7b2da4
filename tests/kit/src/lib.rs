//! What the footstrike tests and benches share.
//!
//! - [`unique_prefix`]: a service prefix no other test, and no other test process, uses.
//! - [`files`]: temporary files and scratch directories unique to the process, line edits.
//! - [`run_binary`]: a one-shot command with stdin, killed and failed after 60 s.
//! - [`ChildDaemon`]: `footstrike serve` as a child process (tests and benches alike).
//! - [`random`]: reproducible pseudo-random numbers (xorshift64), no dependency.
//! - `ports` (feature `ports`): raw iceoryx2 clients and stand-in daemons built from the
//!   documented QoS numbers, deterministic touchdowns, and `ports::assert_numbers_equal_model`.
//! - `readers` (feature `readers`): a reader fails with a located error, never a panic.
//! - `strategies` (feature `strategies`): proptest strategies of bodies and touchdowns.
//! - `bench` (feature `bench`): the criterion benches' thread-CPU-time measurement and
//!   varied touchdowns.
//!
//! Nothing here knows where a binary or a data file is: the caller passes the path (e.g.
//! `env!("CARGO_BIN_EXE_footstrike")`, `env!("CARGO_MANIFEST_DIR")`).

#[cfg(feature = "bench")]
pub mod bench;
pub mod daemon;
pub mod files;
#[cfg(feature = "ports")]
pub mod ports;
mod prefix;
mod process;
pub mod random;
#[cfg(feature = "readers")]
pub mod readers;
#[cfg(feature = "strategies")]
pub mod strategies;

pub use daemon::{ChildDaemon, Memory, ServeCommand};
pub use prefix::unique_prefix;
pub use process::run_binary;
