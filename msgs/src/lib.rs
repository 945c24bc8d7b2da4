//! Wire types of footstrike, shared by the daemon and every client.
//!
//! - [`touchdown`] and [`result`]: the fixed-layout iceoryx2 payloads of version 1
//!   ([`TouchdownState`] in, [`ImpactResult`] out), `#[repr(C)]`, `Copy`, `ZeroCopySend`: the
//!   paper's model.
//! - [`v2`]: the payloads of version 2 ([`TouchdownStateV2`], [`ImpactResultV2`]): version 1's
//!   fields followed by the model options in and the variants' outputs out.
//! - [`control`]: a version-2 client's control requests ([`ControlRequest`]): registering
//!   and removing its body-parameter sets, saying goodbye.
//! - [`wire`]: the versions as types ([`V1`], [`V2`]) for code written once for both.
//! - [`service`]: service names under a configurable prefix, one pair per version.
//! - [`options`]: [`ModelOptions`], the variant of the model a touchdown asks for.
//! - [`json`]: the JSON-lines contract of `footstrike eval` (also spoken by `footstrike send`
//!   and the replay client).
//!
//! Units are SI throughout: metres, radians, seconds, kilograms, joules, newton seconds.
//! Vectors are in the order of the model's generalised coordinates
//! `q = [x_A, y_A, alpha, beta, gamma]`.

pub mod control;
pub mod json;
pub mod options;
pub mod result;
pub mod service;
pub mod touchdown;
pub mod v2;
pub mod wire;

pub use control::{
    BODY_PARAMETER_NAMES, ControlKind, ControlRequest, REGISTERED_BODY_IDS, body_parameter_index,
};
pub use options::{JointSetting, LegSetting, ModelOptions};
pub use result::{ImpactResult, PING_BODY_ID, StatusCode};
pub use service::ServiceNames;
pub use touchdown::{Foot, SourceId, TouchdownState};
pub use v2::{ImpactResultV2, OptionError, SCHEMA_VERSION_V2, TouchdownStateV2, WireOptions};
pub use wire::{ResultMessage, TouchdownMessage, V1, V2, Wire};

/// Version of the binary layout of [`TouchdownState`] and [`ImpactResult`]. A receiver answers
/// a message of any other version with [`StatusCode::UnknownVersion`]. The version-2 layout
/// is [`SCHEMA_VERSION_V2`], on services of its own.
pub const SCHEMA_VERSION: u32 = 1;
