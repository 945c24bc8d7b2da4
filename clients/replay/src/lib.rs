//! footstrike-replay: recorded gaits in, touchdown states out.
//!
//! Readers, one format per module: [`trc`] (OpenSim markers), [`mot`] (OpenSim MOT/STO),
//! [`fukuchi`] (tab-separated marker and force text of the Fukuchi et al. 2017 dataset),
//! [`c3d`] (points, analog channels, force platforms). Every reader reports malformed or
//! truncated input as a [`ReadError`] naming the file, the line or byte offset and what was
//! expected.

pub mod c3d;
pub mod detection;
pub mod error;
pub mod filter;
pub mod fukuchi;
pub mod landmarks;
pub mod manifest;
pub mod markers;
pub mod mot;
pub mod plan;
pub mod recording;
pub mod replay;
pub mod report;
pub mod scaling;
pub mod state;
pub mod table;
pub mod trc;
pub mod trial;

pub use error::{Location, ReadError};
pub use markers::MarkerTrajectories;
pub use table::Table;
