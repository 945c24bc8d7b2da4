//! [`ImpactResult`]: the daemon's answer to one [`TouchdownState`](crate::TouchdownState).

use iceoryx2::prelude::ZeroCopySend;
use serde::{Deserialize, Serialize};

use crate::touchdown::SourceId;

/// Outcome of one touchdown. Stable numeric codes: never renumber, only add.
///
/// | code | name | meaning | `error_index`, `error_value` |
/// |---|---|---|---|
/// | 0 | `Ok` | evaluated; all result fields valid | 0, 0 |
/// | 1 | `UnknownVersion` | `version` is not the service's: [`SCHEMA_VERSION`](crate::SCHEMA_VERSION) (1) on the version-1 services, [`SCHEMA_VERSION_V2`](crate::SCHEMA_VERSION_V2) (2) on the version-2 ones | 0, the version received |
/// | 2 | `StrikeIndexNotFinite` | `strike_index` is NaN or infinite | 0, the value |
/// | 3 | `StrikeIndexOutOfRange` | `strike_index` outside `[0, 1]` | 0, the value |
/// | 4 | `QNotFinite` | a component of `q` is NaN or infinite | its index 0-4, the value |
/// | 5 | `QdotNotFinite` | a component of `qdot` is NaN or infinite | its index 0-4, the value |
/// | 6 | `ZeroKineticEnergy` | `T = 0` (qdot is zero): `T_c/T` undefined | 0, 0 |
/// | 7 | `UnknownBodyParameters` | `body_id` names no parameter set of the daemon | 0, the id |
/// | 8 | `Overflow` | velocities too large: the result is not finite | index of the largest `qdot` component, its value |
/// | 9 | `NotPositiveDefinite` | `M` or `Phi M^-1 Phi^T` numerically singular | 0, 0 |
/// | 10 | `Internal` | anything else; the daemon logs it | 0, 0 |
/// | 11 | `Pong` | answer to a readiness probe (`body_id` = [`PING_BODY_ID`]); not a touchdown | 0, 0 |
/// | 12 | `InvalidOption` | a model option out of its range (version 2 only) | 0 restitution, 1 friction, 2 ankle, 3 knee, 4 leg, 5 friction_limited ([`OptionError`](crate::OptionError)); the value |
/// | 13 | `SlidingDoesNotEnd` | the friction-limited impact does not end (Painleve's paradox; version 2 only) | 0, the friction coefficient |
/// | 14 | `BodyRegistered` | answer to a body registration ([`ControlRequest`](crate::ControlRequest)): the body is stored under `body_id` | 0, 0 |
/// | 15 | `BodyRemoved` | answer to a body removal: `body_id` is no longer registered | 0, 0 |
/// | 16 | `InvalidBody` | a registered body is not physical (as `--params` checks it: finite, positive, `0 < d < l`) | the parameter's index in Table 1's order (0 `m_b` ... 12 `d_f`, [`BODY_PARAMETER_NAMES`](crate::BODY_PARAMETER_NAMES)), its value |
/// | 17 | `TooManyBodies` | the client has the daemon's maximum of registered bodies | 0, the maximum |
/// | 18 | `InvalidBodyId` | a registration's id is outside the registered range or taken by other values, or a removal's id is not registered | 0 out of range, 1 taken, 2 not registered; the id |
/// | 19 | `TooManyClients` | the daemon serves its maximum of clients: this client is not served | 0, the maximum |
/// | 20 | `InvalidRequest` | a control request of another version or an unknown kind | 0 version, 1 kind; the value |
/// | 21 | `ForeignClient` | the message names a client id that belongs to another node | 0, the client id |
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StatusCode {
    Ok = 0,
    UnknownVersion = 1,
    StrikeIndexNotFinite = 2,
    StrikeIndexOutOfRange = 3,
    QNotFinite = 4,
    QdotNotFinite = 5,
    ZeroKineticEnergy = 6,
    UnknownBodyParameters = 7,
    Overflow = 8,
    NotPositiveDefinite = 9,
    Internal = 10,
    Pong = 11,
    InvalidOption = 12,
    SlidingDoesNotEnd = 13,
    BodyRegistered = 14,
    BodyRemoved = 15,
    InvalidBody = 16,
    TooManyBodies = 17,
    InvalidBodyId = 18,
    TooManyClients = 19,
    InvalidRequest = 20,
    ForeignClient = 21,
}

/// `body_id` of a readiness probe. A client publishes one probe and waits for its
/// [`StatusCode::Pong`] before streaming: until the daemon's subscriber is connected, samples
/// can be lost while `send()` still succeeds. The daemon answers a probe without evaluating it
/// and does not count it as a touchdown.
pub const PING_BODY_ID: u32 = u32::MAX;

impl StatusCode {
    /// All codes, in numeric order.
    pub const ALL: [StatusCode; 22] = [
        StatusCode::Ok,
        StatusCode::UnknownVersion,
        StatusCode::StrikeIndexNotFinite,
        StatusCode::StrikeIndexOutOfRange,
        StatusCode::QNotFinite,
        StatusCode::QdotNotFinite,
        StatusCode::ZeroKineticEnergy,
        StatusCode::UnknownBodyParameters,
        StatusCode::Overflow,
        StatusCode::NotPositiveDefinite,
        StatusCode::Internal,
        StatusCode::Pong,
        StatusCode::InvalidOption,
        StatusCode::SlidingDoesNotEnd,
        StatusCode::BodyRegistered,
        StatusCode::BodyRemoved,
        StatusCode::InvalidBody,
        StatusCode::TooManyBodies,
        StatusCode::InvalidBodyId,
        StatusCode::TooManyClients,
        StatusCode::InvalidRequest,
        StatusCode::ForeignClient,
    ];

    /// The code for a wire value, or `None` for a value this version does not know.
    pub fn from_u32(v: u32) -> Option<Self> {
        Self::ALL.get(v as usize).copied()
    }

    /// A short, stable, human-readable description.
    pub fn description(self) -> &'static str {
        match self {
            StatusCode::Ok => "ok",
            StatusCode::UnknownVersion => "unknown message schema version",
            StatusCode::StrikeIndexNotFinite => "strike_index is not a finite number",
            StatusCode::StrikeIndexOutOfRange => "strike_index is outside [0, 1]",
            StatusCode::QNotFinite => "a component of q is not a finite number",
            StatusCode::QdotNotFinite => "a component of qdot is not a finite number",
            StatusCode::ZeroKineticEnergy => {
                "qdot is zero: the pre-impact kinetic energy T is 0 and T_c/T is undefined"
            }
            StatusCode::UnknownBodyParameters => "body_id names no body-parameter set",
            StatusCode::Overflow => "the inputs are too large to evaluate in double precision",
            StatusCode::NotPositiveDefinite => "the mass matrix is numerically singular",
            StatusCode::Internal => "internal error",
            StatusCode::Pong => "pong: the daemon is ready",
            StatusCode::InvalidOption => "a model option is out of its range",
            StatusCode::SlidingDoesNotEnd => {
                "the sliding impact does not end (Painleve's paradox): a larger friction sticks"
            }
            StatusCode::BodyRegistered => "body registered",
            StatusCode::BodyRemoved => "body removed",
            StatusCode::InvalidBody => "the body parameters are not a physical body",
            StatusCode::TooManyBodies => "this client has the daemon's maximum of bodies",
            StatusCode::InvalidBodyId => {
                "the body id is outside the registered range, taken, or not registered"
            }
            StatusCode::TooManyClients => "the daemon serves its maximum of clients",
            StatusCode::InvalidRequest => "a control request of another version or kind",
            StatusCode::ForeignClient => "the client id belongs to another client",
        }
    }
}

/// One result as published on `<prefix>/impact`. 160 bytes, `#[repr(C)]`.
///
/// When `status` is not 0 (`Ok`) the numeric result fields are zero and `error_index`,
/// `error_value` say what was rejected (see [`StatusCode`]).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ZeroCopySend)]
#[type_name("footstrike::ImpactResult@1")]
pub struct ImpactResult {
    /// [`SCHEMA_VERSION`](crate::SCHEMA_VERSION) of the daemon.
    pub version: u32,
    /// [`StatusCode`] as `u32`.
    pub status: u32,
    /// Copied from the touchdown.
    pub source: SourceId,
    /// Copied from the touchdown.
    pub sequence: u64,
    /// Copied from the touchdown, ns.
    pub capture_time_ns: u64,
    /// When the daemon computed the result, nanoseconds since the Unix epoch.
    pub compute_time_ns: u64,
    /// Body-parameter set used (copied from the touchdown).
    pub body_id: u32,
    /// For a rejected input: which component (0-4 of `q` or `qdot`), else 0.
    pub error_index: u32,
    /// For a rejected input: the offending value, else 0.
    pub error_value: f64,
    /// Post-impact generalised velocities `qdot+`, m/s and rad/s.
    pub qdot_plus: [f64; 5],
    /// Pre-impact kinetic energy `T`, J.
    pub kinetic_energy: f64,
    /// Post-impact kinetic energy `T+`, J.
    pub kinetic_energy_after: f64,
    /// Constrained motion space kinetic energy (CMSKE) `T_c = T - T+`, J.
    pub cmske: f64,
    /// `T_c / T`.
    pub cmske_ratio: f64,
    /// Effective mass `m_e`, the `y_A` diagonal entry of `M_e = P_c^T M P_c`, kg.
    pub effective_mass: f64,
    /// Critical friction coefficient `mu_c` (eq. 12).
    pub critical_friction: f64,
    /// Contact impulse `[tangential, normal]`, N s.
    pub impulse: [f64; 2],
}

impl ImpactResult {
    /// The status, or `None` when the code is unknown to this version.
    pub fn status_code(&self) -> Option<StatusCode> {
        StatusCode::from_u32(self.status)
    }

    /// Whether the touchdown was evaluated.
    pub fn is_ok(&self) -> bool {
        self.status == StatusCode::Ok as u32
    }
}

impl Default for ImpactResult {
    fn default() -> Self {
        ImpactResult {
            version: crate::SCHEMA_VERSION,
            status: StatusCode::Ok as u32,
            source: SourceId::default(),
            sequence: 0,
            capture_time_ns: 0,
            compute_time_ns: 0,
            body_id: 0,
            error_index: 0,
            error_value: 0.0,
            qdot_plus: [0.0; 5],
            kinetic_energy: 0.0,
            kinetic_energy_after: 0.0,
            cmske: 0.0,
            cmske_ratio: 0.0,
            effective_mass: 0.0,
            critical_friction: 0.0,
            impulse: [0.0; 2],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layout_is_fixed() {
        assert_eq!(std::mem::size_of::<ImpactResult>(), 160);
        assert_eq!(std::mem::align_of::<ImpactResult>(), 8);
    }

    #[test]
    fn status_codes_are_stable() {
        for (i, code) in StatusCode::ALL.iter().enumerate() {
            assert_eq!(*code as u32, i as u32);
            assert_eq!(StatusCode::from_u32(i as u32), Some(*code));
        }
        assert_eq!(StatusCode::from_u32(11), Some(StatusCode::Pong));
        assert_eq!(StatusCode::from_u32(12), Some(StatusCode::InvalidOption));
        assert_eq!(
            StatusCode::from_u32(13),
            Some(StatusCode::SlidingDoesNotEnd)
        );
        assert_eq!(StatusCode::from_u32(21), Some(StatusCode::ForeignClient));
        assert_eq!(StatusCode::from_u32(22), None);
        assert_eq!(StatusCode::QdotNotFinite as u32, 5);
        assert_eq!(StatusCode::UnknownBodyParameters as u32, 7);
    }
}
