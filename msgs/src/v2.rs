//! The version-2 payloads: a touchdown that names the variant of the model it asks for
//! ([`TouchdownStateV2`]) and a result that carries the variant's outputs ([`ImpactResultV2`]).
//!
//! Each begins with the byte layout of its version-1 counterpart ([`TouchdownState`], 120
//! bytes; [`ImpactResult`], 160 bytes) and appends the new fields, so a reader of the version-1
//! fields reads them at the same offsets. They travel on services of their own
//! (`<prefix>/v2/touchdown`, `<prefix>/v2/impact`, see [`ServiceNames`](crate::ServiceNames)):
//! iceoryx2 checks the payload type when a port opens a service, so the two versions cannot
//! share one.
//!
//! The options are numbers on the wire ([`WireOptions`]), never Rust enums: any bit pattern a
//! sender writes is a valid value, and a byte out of range is answered with
//! [`StatusCode::InvalidOption`] naming the field ([`OptionError`]).

use iceoryx2::prelude::ZeroCopySend;
use serde::{Deserialize, Serialize};

use crate::options::{JointSetting, LegSetting, ModelOptions};
use crate::result::{ImpactResult, StatusCode};
use crate::touchdown::{SourceId, TouchdownState};

/// [`SCHEMA_VERSION`](crate::SCHEMA_VERSION) of the version-2 payloads: the `version` of every
/// [`TouchdownStateV2`] and [`ImpactResultV2`].
pub const SCHEMA_VERSION_V2: u32 = 2;

/// The model options of a [`TouchdownStateV2`] as fixed-layout numbers. 24 bytes, `#[repr(C)]`.
///
/// [`WireOptions::PAPER`] (all zeros) is the paper's model, so a zeroed message asks for it.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ZeroCopySend)]
#[type_name("footstrike::WireOptions@2")]
pub struct WireOptions {
    /// The ankle: 0 free, 1 locked ([`JointSetting`] `as u8`).
    pub ankle: u8,
    /// The knee: 0 free, 1 locked ([`JointSetting`] `as u8`).
    pub knee: u8,
    /// The leg: 0 full, 1 foot-shank ([`LegSetting`] `as u8`).
    pub leg: u8,
    /// 1: the floor's friction coefficient is `friction`; 0: the contact never slips (the
    /// paper) and `friction` is not read.
    pub friction_limited: u8,
    /// The sender's client id ([`TouchdownStateV2::client`]): not a model option but the
    /// connection the result goes back on; 0 none (the shared result service). In a result
    /// it is 0 (the client's own service says whose result it is); [`WireOptions::decode`]
    /// does not read it.
    #[serde(skip)]
    pub client: u32,
    /// Coefficient of restitution `e` in `[0, 1]` (0: plastic, the paper).
    pub restitution: f64,
    /// Floor friction coefficient `mu >= 0`, when `friction_limited` is 1; else 0.
    pub friction: f64,
}

impl Default for WireOptions {
    fn default() -> Self {
        WireOptions::PAPER
    }
}

/// Which option of a [`WireOptions`] is out of range, as carried in
/// [`ImpactResultV2::error_index`] and [`ImpactResultV2::error_value`] with
/// [`StatusCode::InvalidOption`]. Indices 0 (restitution) and 1 (friction) are the numbers the
/// model checks; 2 and up are the bytes of the wire encoding.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OptionError {
    /// 2 `ankle`, 3 `knee`, 4 `leg`, 5 `friction_limited` (see [`OptionError::ANKLE`] ...).
    pub index: u32,
    /// The byte received.
    pub value: f64,
}

impl OptionError {
    /// `error_index` of an out-of-range restitution (checked by the model).
    pub const RESTITUTION: u32 = 0;
    /// `error_index` of an out-of-range friction coefficient (checked by the model).
    pub const FRICTION: u32 = 1;
    /// `error_index` of an `ankle` byte other than 0 or 1.
    pub const ANKLE: u32 = 2;
    /// `error_index` of a `knee` byte other than 0 or 1.
    pub const KNEE: u32 = 3;
    /// `error_index` of a `leg` byte other than 0 or 1.
    pub const LEG: u32 = 4;
    /// `error_index` of a `friction_limited` byte other than 0 or 1.
    pub const FRICTION_LIMITED: u32 = 5;
}

impl WireOptions {
    /// The paper's model: all zeros.
    pub const PAPER: WireOptions = WireOptions {
        ankle: 0,
        knee: 0,
        leg: 0,
        friction_limited: 0,
        client: 0,
        restitution: 0.0,
        friction: 0.0,
    };

    /// The options these numbers encode. The bytes must be 0 or 1; the numbers are passed on
    /// unchecked (their ranges are the model's to check, as for a JSON line). `client` is
    /// not read.
    pub fn decode(&self) -> Result<ModelOptions, OptionError> {
        let joint = |byte: u8, index: u32| match byte {
            0 => Ok(JointSetting::Free),
            1 => Ok(JointSetting::Locked),
            _ => Err(OptionError {
                index,
                value: f64::from(byte),
            }),
        };
        let leg = match self.leg {
            0 => LegSetting::Full,
            1 => LegSetting::FootShank,
            b => {
                return Err(OptionError {
                    index: OptionError::LEG,
                    value: f64::from(b),
                });
            }
        };
        let friction = match self.friction_limited {
            0 => None,
            1 => Some(self.friction),
            b => {
                return Err(OptionError {
                    index: OptionError::FRICTION_LIMITED,
                    value: f64::from(b),
                });
            }
        };
        Ok(ModelOptions {
            ankle: joint(self.ankle, OptionError::ANKLE)?,
            knee: joint(self.knee, OptionError::KNEE)?,
            restitution: self.restitution,
            friction,
            leg,
        })
    }
}

impl From<ModelOptions> for WireOptions {
    /// The encoding of `o`; [`WireOptions::decode`] gives `o` back.
    fn from(o: ModelOptions) -> Self {
        WireOptions {
            ankle: o.ankle as u8,
            knee: o.knee as u8,
            leg: o.leg as u8,
            friction_limited: u8::from(o.friction.is_some()),
            client: 0,
            restitution: o.restitution,
            friction: o.friction.unwrap_or(0.0),
        }
    }
}

impl TryFrom<WireOptions> for ModelOptions {
    type Error = OptionError;

    /// [`WireOptions::decode`].
    fn try_from(w: WireOptions) -> Result<Self, OptionError> {
        w.decode()
    }
}

/// One touchdown as published on `<prefix>/v2/touchdown`: a [`TouchdownState`] (same fields,
/// same offsets) followed by the model options it asks for. 144 bytes, `#[repr(C)]`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ZeroCopySend)]
#[type_name("footstrike::TouchdownState@2")]
pub struct TouchdownStateV2 {
    /// [`SCHEMA_VERSION_V2`] of the sender.
    pub version: u32,
    /// Body-parameter set: 0 the daemon's default, others named sets of its configuration;
    /// [`PING_BODY_ID`](crate::PING_BODY_ID) a readiness probe.
    pub body_id: u32,
    /// Who sent it.
    pub source: SourceId,
    /// Sequence number per source, incremented by one per touchdown.
    pub sequence: u64,
    /// Capture timestamp, nanoseconds (the pipeline's clock; Unix time recommended).
    pub capture_time_ns: u64,
    /// Strike index `s` in `[0, 1]` (0 heel, 1 toe).
    pub strike_index: f64,
    /// Generalised coordinates `q = [x_A, y_A, alpha, beta, gamma]`, m and rad.
    pub q: [f64; 5],
    /// Pre-impact generalised velocities, m/s and rad/s.
    pub qdot: [f64; 5],
    /// The variant of the model to evaluate with.
    pub options: WireOptions,
}

impl TouchdownStateV2 {
    /// A touchdown of [`SCHEMA_VERSION_V2`] with the default body (`body_id` 0) and the
    /// paper's model.
    pub fn new(
        source: SourceId,
        sequence: u64,
        strike_index: f64,
        q: [f64; 5],
        qdot: [f64; 5],
    ) -> Self {
        TouchdownStateV2::from(TouchdownState::new(source, sequence, strike_index, q, qdot))
    }

    /// A touchdown of what the caller knows, its motion: strike index, pose and pre-impact
    /// velocities (the paper's model, the default body). Source and sequence are 0: the client
    /// library sets them when it submits.
    pub fn from_motion(strike_index: f64, q: [f64; 5], qdot: [f64; 5]) -> Self {
        TouchdownStateV2::from(TouchdownState::from_motion(strike_index, q, qdot))
    }

    /// This touchdown asking for `options` (its client id is kept).
    pub fn with_options(mut self, options: ModelOptions) -> Self {
        let client = self.options.client;
        self.options = options.into();
        self.options.client = client;
        self
    }

    /// The client id it was sent with: the per-client result service its answer goes to
    /// (`<prefix>/v2/impact/<client>`, see [`ServiceNames::client_impact`](crate::ServiceNames::client_impact)),
    /// or 0: the shared `<prefix>/v2/impact`.
    pub fn client(&self) -> u32 {
        self.options.client
    }

    /// Sets [`TouchdownStateV2::client`].
    pub fn set_client(&mut self, client: u32) {
        self.options.client = client;
    }

    /// The options it asks for ([`WireOptions::decode`]).
    pub fn model_options(&self) -> Result<ModelOptions, OptionError> {
        self.options.decode()
    }
}

impl Default for TouchdownStateV2 {
    fn default() -> Self {
        TouchdownStateV2::from(TouchdownState::default())
    }
}

impl From<TouchdownState> for TouchdownStateV2 {
    /// The same touchdown in the version-2 layout, asking for the paper's model (what the
    /// version-1 service evaluates). `version` becomes [`SCHEMA_VERSION_V2`]: it names the
    /// layout, which the conversion changes; every other field is copied.
    fn from(s: TouchdownState) -> Self {
        TouchdownStateV2 {
            version: SCHEMA_VERSION_V2,
            body_id: s.body_id,
            source: s.source,
            sequence: s.sequence,
            capture_time_ns: s.capture_time_ns,
            strike_index: s.strike_index,
            q: s.q,
            qdot: s.qdot,
            options: WireOptions::PAPER,
        }
    }
}

/// One result as published on `<prefix>/v2/impact`: an [`ImpactResult`] (same fields, same
/// offsets) followed by the options it was evaluated with and the outputs of the model's
/// variants. 224 bytes, `#[repr(C)]`.
///
/// When `status` is not 0 (`Ok`) the numeric result fields (`qdot_plus` to `impulse`, and
/// `friction_needed` to `slid`) are zero and `error_index`, `error_value` say what was
/// rejected (see [`StatusCode`]; for [`StatusCode::InvalidOption`], [`OptionError`]).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ZeroCopySend)]
#[type_name("footstrike::ImpactResult@2")]
pub struct ImpactResultV2 {
    /// [`SCHEMA_VERSION_V2`] of the daemon.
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
    /// For a rejected input: which component or option, else 0.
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
    /// Effective mass `m_e`, kg.
    pub effective_mass: f64,
    /// Critical friction coefficient `mu_c` (eq. 12).
    pub critical_friction: f64,
    /// Contact impulse `[tangential, normal]`, N s.
    pub impulse: [f64; 2],
    /// The options evaluated with, copied from the touchdown (also when it was rejected).
    pub options: WireOptions,
    /// `|impulse_t / impulse_n|` of the sticking impulse: the least floor friction with which
    /// the foot sticks; valid when `has_friction_needed` is 1, else 0.
    pub friction_needed: f64,
    /// Impulsive moments of the locked joints `[ankle, knee]`, N m s; 0 where free.
    pub joint_impulse: [f64; 2],
    /// Tangential velocity of the contact point after the impact, m/s; 0 when it stuck.
    pub slip_velocity: f64,
    /// 1 when `friction_needed` holds a value; 0 when the sticking impulse does not press the
    /// foot on the ground (no friction is enough), or the touchdown was rejected.
    pub has_friction_needed: u8,
    /// 1 when the contact slid during the impact, else 0.
    pub slid: u8,
    /// Reserved, zero.
    #[serde(skip)]
    pub reserved: [u8; 2],
    /// The instance of the daemon that answered (random, nonzero, fixed while it runs) on a
    /// per-client result service; 0 on the shared one. A client that sees it change knows
    /// the daemon restarted and has forgotten its registered bodies.
    pub daemon: u32,
}

impl ImpactResultV2 {
    /// This result with the model's outputs of `v` filled in (the identity fields and the
    /// status stay as they are): the one mapping from a model report to the version-2 result.
    pub fn with_report(mut self, v: &footstrike_model::VariantReport) -> Self {
        let r = &v.report;
        self.qdot_plus = r.qdot_plus.into();
        self.kinetic_energy = r.kinetic_energy;
        self.kinetic_energy_after = r.kinetic_energy_after;
        self.cmske = r.cmske;
        self.cmske_ratio = r.cmske_ratio;
        self.effective_mass = r.effective_mass;
        self.critical_friction = r.critical_friction;
        self.impulse = r.impulse.into();
        self.friction_needed = v.friction_needed.unwrap_or(0.0);
        self.has_friction_needed = u8::from(v.friction_needed.is_some());
        self.joint_impulse = v.joint_impulse.into();
        self.slip_velocity = v.slip_velocity;
        self.slid = u8::from(v.slid);
        self
    }

    /// The status, or `None` when the code is unknown to this version.
    pub fn status_code(&self) -> Option<StatusCode> {
        StatusCode::from_u32(self.status)
    }

    /// Whether the touchdown was evaluated.
    pub fn is_ok(&self) -> bool {
        self.status == StatusCode::Ok as u32
    }

    /// `friction_needed`, or `None` when `has_friction_needed` is 0.
    pub fn friction_needed(&self) -> Option<f64> {
        (self.has_friction_needed != 0).then_some(self.friction_needed)
    }

    /// Whether the contact slid.
    pub fn slid(&self) -> bool {
        self.slid != 0
    }

    /// The fields a version-1 result has, in the version-1 layout (`version` 1); the options
    /// and the variants' outputs are left out. For a touchdown of the paper's options this is
    /// what the version-1 service answers for the same touchdown (computed at this result's
    /// `compute_time_ns`).
    pub fn to_v1(&self) -> ImpactResult {
        ImpactResult {
            version: crate::SCHEMA_VERSION,
            status: self.status,
            source: self.source,
            sequence: self.sequence,
            capture_time_ns: self.capture_time_ns,
            compute_time_ns: self.compute_time_ns,
            body_id: self.body_id,
            error_index: self.error_index,
            error_value: self.error_value,
            qdot_plus: self.qdot_plus,
            kinetic_energy: self.kinetic_energy,
            kinetic_energy_after: self.kinetic_energy_after,
            cmske: self.cmske,
            cmske_ratio: self.cmske_ratio,
            effective_mass: self.effective_mass,
            critical_friction: self.critical_friction,
            impulse: self.impulse,
        }
    }
}

impl Default for ImpactResultV2 {
    fn default() -> Self {
        ImpactResultV2 {
            version: SCHEMA_VERSION_V2,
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
            options: WireOptions::PAPER,
            friction_needed: 0.0,
            joint_impulse: [0.0; 2],
            slip_velocity: 0.0,
            has_friction_needed: 0,
            slid: 0,
            reserved: [0; 2],
            daemon: 0,
        }
    }
}

#[cfg(test)]
mod tests {
    use std::mem::{align_of, offset_of, size_of};

    use super::*;
    use crate::Foot;

    #[test]
    fn layout_is_fixed() {
        assert_eq!(size_of::<WireOptions>(), 24);
        assert_eq!(
            [
                offset_of!(WireOptions, ankle),
                offset_of!(WireOptions, knee),
                offset_of!(WireOptions, leg),
                offset_of!(WireOptions, friction_limited),
                offset_of!(WireOptions, client),
                offset_of!(WireOptions, restitution),
                offset_of!(WireOptions, friction),
            ],
            [0, 1, 2, 3, 4, 8, 16]
        );

        assert_eq!(size_of::<TouchdownStateV2>(), 144);
        assert_eq!(align_of::<TouchdownStateV2>(), 8);
        assert_eq!(offset_of!(TouchdownStateV2, options), 120);

        assert_eq!(size_of::<ImpactResultV2>(), 224);
        assert_eq!(align_of::<ImpactResultV2>(), 8);
        assert_eq!(
            [
                offset_of!(ImpactResultV2, options),
                offset_of!(ImpactResultV2, friction_needed),
                offset_of!(ImpactResultV2, joint_impulse),
                offset_of!(ImpactResultV2, slip_velocity),
                offset_of!(ImpactResultV2, has_friction_needed),
                offset_of!(ImpactResultV2, slid),
                offset_of!(ImpactResultV2, reserved),
                offset_of!(ImpactResultV2, daemon),
            ],
            [160, 184, 192, 208, 216, 217, 218, 220]
        );
    }

    /// Version 2 begins with the layout of version 1: every version-1 field at its offset.
    #[test]
    fn the_version_1_fields_keep_their_offsets() {
        macro_rules! same {
            ($v1:ty, $v2:ty, $($field:ident),+) => {
                $(assert_eq!(
                    offset_of!($v1, $field),
                    offset_of!($v2, $field),
                    stringify!($field)
                );)+
            };
        }
        same!(
            TouchdownState,
            TouchdownStateV2,
            version,
            body_id,
            source,
            sequence,
            capture_time_ns,
            strike_index,
            q,
            qdot
        );
        same!(
            ImpactResult,
            ImpactResultV2,
            version,
            status,
            source,
            sequence,
            capture_time_ns,
            compute_time_ns,
            body_id,
            error_index,
            error_value,
            qdot_plus,
            kinetic_energy,
            kinetic_energy_after,
            cmske,
            cmske_ratio,
            effective_mass,
            critical_friction,
            impulse
        );
        assert_eq!(
            offset_of!(TouchdownStateV2, options),
            size_of::<TouchdownState>()
        );
        assert_eq!(
            offset_of!(ImpactResultV2, options),
            size_of::<ImpactResult>()
        );
    }

    #[test]
    fn options_round_trip_through_the_wire_encoding() {
        for ankle in [JointSetting::Free, JointSetting::Locked] {
            for knee in [JointSetting::Free, JointSetting::Locked] {
                for leg in [LegSetting::Full, LegSetting::FootShank] {
                    for friction in [None, Some(0.0), Some(0.35), Some(f64::NAN)] {
                        let o = ModelOptions {
                            ankle,
                            knee,
                            restitution: 0.4,
                            friction,
                            leg,
                        };
                        let w = WireOptions::from(o);
                        let back = ModelOptions::try_from(w).unwrap();
                        // NaN is kept (the model rejects it), so compare by bits.
                        assert_eq!(format!("{back:?}"), format!("{o:?}"));
                    }
                }
            }
        }
        assert_eq!(WireOptions::from(ModelOptions::PAPER), WireOptions::PAPER);
        assert_eq!(WireOptions::PAPER.decode(), Ok(ModelOptions::PAPER));
        // Without the flag, the friction number is not read.
        let w = WireOptions {
            friction: 0.2,
            ..WireOptions::PAPER
        };
        assert_eq!(w.decode().unwrap().friction, None);
    }

    #[test]
    fn a_byte_out_of_range_names_its_option() {
        let bad = |f: fn(&mut WireOptions), index: u32, value: f64| {
            let mut w = WireOptions::PAPER;
            f(&mut w);
            assert_eq!(w.decode(), Err(OptionError { index, value }), "{w:?}");
        };
        bad(|w| w.ankle = 2, OptionError::ANKLE, 2.0);
        bad(|w| w.knee = 255, OptionError::KNEE, 255.0);
        bad(|w| w.leg = 7, OptionError::LEG, 7.0);
        bad(
            |w| w.friction_limited = 3,
            OptionError::FRICTION_LIMITED,
            3.0,
        );
        let mut w = WireOptions::PAPER;
        w.client = 0xdead_beef;
        assert_eq!(w.decode(), Ok(ModelOptions::PAPER));
    }

    #[test]
    fn a_version_1_touchdown_converts_with_the_papers_options() {
        let mut v1 = TouchdownState::new(
            SourceId::new(3, 4, Foot::Right),
            17,
            0.3,
            [0.0, 0.0, 0.1, 0.2, 0.3],
            [1.0, -1.0, 0.5, 0.25, 0.125],
        );
        v1.body_id = 6;
        v1.capture_time_ns = 99;
        let v2 = TouchdownStateV2::from(v1);
        assert_eq!(v2.version, SCHEMA_VERSION_V2);
        assert_eq!(
            (v2.body_id, v2.source, v2.sequence, v2.capture_time_ns),
            (6, v1.source, 17, 99)
        );
        assert_eq!((v2.strike_index, v2.q, v2.qdot), (0.3, v1.q, v1.qdot));
        assert_eq!(v2.model_options(), Ok(ModelOptions::PAPER));
        let locked = ModelOptions {
            knee: JointSetting::Locked,
            ..ModelOptions::PAPER
        };
        assert_eq!(v2.with_options(locked).model_options(), Ok(locked));
        assert_eq!(
            TouchdownStateV2::new(v1.source, 17, 0.3, v1.q, v1.qdot),
            TouchdownStateV2 {
                body_id: 0,
                capture_time_ns: 0,
                ..v2
            }
        );
    }

    #[test]
    fn a_result_reads_its_flags_and_its_version_1_fields() {
        let r = ImpactResultV2 {
            status: StatusCode::Ok as u32,
            sequence: 5,
            cmske_ratio: 0.5,
            impulse: [0.1, 2.0],
            friction_needed: 0.05,
            has_friction_needed: 1,
            slid: 1,
            ..ImpactResultV2::default()
        };
        assert!(r.is_ok());
        assert_eq!(r.friction_needed(), Some(0.05));
        assert!(r.slid());
        let v1 = r.to_v1();
        assert_eq!(v1.version, crate::SCHEMA_VERSION);
        assert_eq!(
            (v1.sequence, v1.cmske_ratio, v1.impulse),
            (5, 0.5, [0.1, 2.0])
        );
        let none = ImpactResultV2::default();
        assert_eq!(none.friction_needed(), None);
        assert!(!none.slid());
        assert_eq!(none.version, SCHEMA_VERSION_V2);
    }
}
