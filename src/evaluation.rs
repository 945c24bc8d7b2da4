//! The one mapping between the model and what leaves the process.
//!
//! - **The wire.** [`impact_result`] answers a version-1 daemon message: it validates the
//!   message (schema version, body-parameter set), calls [`model::evaluate`] and maps every
//!   [`TouchdownError`] to its stable [`StatusCode`] ([`status_of`]). [`impact_result_v2`]
//!   answers a version-2 message the same way, with the options it carries, through
//!   [`model::evaluate_with`]. [`Answer`] picks the one for a message's type.
//! - **Lines for people.** `footstrike eval` and `footstrike sweep` call the model directly and
//!   format its [`ImpactReport`](footstrike_model::ImpactReport) only at the edge:
//!   [`result_fields`] and [`result_line`]. A rejection is worded by [`error_message`], which
//!   is the daemon's message for the same status ([`footstrike_msgs::json::status_message`]).
//!
//! So the same input gives the same numbers and the same words whichever way it travels:
//! `eval`, `sweep`, `send` through the daemon, and the replay.

use footstrike_msgs::json::{ResultFields, ResultLine, TouchdownLine, status_message};
use footstrike_msgs::{
    ImpactResult, ImpactResultV2, SCHEMA_VERSION, SCHEMA_VERSION_V2, SourceId, StatusCode,
    TouchdownMessage, TouchdownState, TouchdownStateV2, WireOptions,
};

use footstrike_msgs::ModelOptions;

use crate::model::{
    self, Body, ImpactOptions, Touchdown, TouchdownError, TouchdownField, VariantReport,
};

/// Evaluates one touchdown message with `body` (`None`: the message's `body_id` names no
/// parameter set) and stamps the result with `compute_time_ns`.
pub fn impact_result(
    state: &TouchdownState,
    body: Option<&Body>,
    compute_time_ns: u64,
) -> ImpactResult {
    let mut out = ImpactResult {
        source: state.source,
        sequence: state.sequence,
        capture_time_ns: state.capture_time_ns,
        compute_time_ns,
        body_id: state.body_id,
        ..ImpactResult::default()
    };
    let reject = |mut out: ImpactResult, code: StatusCode, index: usize, value: f64| {
        out.status = code as u32;
        out.error_index = index as u32;
        out.error_value = value;
        out
    };
    if state.version != SCHEMA_VERSION {
        return reject(out, StatusCode::UnknownVersion, 0, f64::from(state.version));
    }
    let Some(body) = body else {
        return reject(
            out,
            StatusCode::UnknownBodyParameters,
            0,
            f64::from(state.body_id),
        );
    };
    let touchdown = Touchdown::new(state.q, state.qdot, state.strike_index);
    match model::evaluate(body, &touchdown) {
        Ok(r) => {
            out.qdot_plus = r.qdot_plus.into();
            out.kinetic_energy = r.kinetic_energy;
            out.kinetic_energy_after = r.kinetic_energy_after;
            out.cmske = r.cmske;
            out.cmske_ratio = r.cmske_ratio;
            out.effective_mass = r.effective_mass;
            out.critical_friction = r.critical_friction;
            out.impulse = r.impulse.into();
            out
        }
        Err(e) => {
            let (code, index, value) = status_of(&e);
            reject(out, code, index, value)
        }
    }
}

/// Evaluates one version-2 touchdown message with `body` (`None`: the message's `body_id`
/// names no parameter set) and the model options it carries, and stamps the result with
/// `compute_time_ns`.
///
/// Checked in this order: the schema version ([`StatusCode::UnknownVersion`]), the option
/// bytes ([`StatusCode::InvalidOption`] with the [`OptionError`](footstrike_msgs::OptionError)
/// index), the body ([`StatusCode::UnknownBodyParameters`]), then everything the model checks
/// ([`model::evaluate_with`], its errors mapped by [`status_of`]). The result echoes the
/// touchdown's identity, body and options whatever its status.
pub fn impact_result_v2(
    state: &TouchdownStateV2,
    body: Option<&Body>,
    compute_time_ns: u64,
) -> ImpactResultV2 {
    let out = ImpactResultV2 {
        source: state.source,
        sequence: state.sequence,
        capture_time_ns: state.capture_time_ns,
        compute_time_ns,
        body_id: state.body_id,
        options: state.options,
        ..ImpactResultV2::default()
    };
    let reject = |mut out: ImpactResultV2, code: StatusCode, index: u32, value: f64| {
        out.status = code as u32;
        out.error_index = index;
        out.error_value = value;
        out
    };
    if state.version != SCHEMA_VERSION_V2 {
        return reject(out, StatusCode::UnknownVersion, 0, f64::from(state.version));
    }
    let options = match state.options.decode() {
        Ok(o) => o,
        Err(e) => return reject(out, StatusCode::InvalidOption, e.index, e.value),
    };
    let Some(body) = body else {
        return reject(
            out,
            StatusCode::UnknownBodyParameters,
            0,
            f64::from(state.body_id),
        );
    };
    let touchdown = Touchdown::new(state.q, state.qdot, state.strike_index);
    match model::evaluate_with(body, &touchdown, &impact_options(&options)) {
        Ok(v) => out.with_report(&v),
        Err(e) => {
            let (code, index, value) = status_of(&e);
            reject(out, code, index as u32, value)
        }
    }
}

/// A touchdown message of either wire version, answered by its version's function:
/// [`impact_result`] for a [`TouchdownState`], [`impact_result_v2`] for a
/// [`TouchdownStateV2`].
pub trait Answer: TouchdownMessage {
    /// The result for this message with `body` (`None`: its `body_id` names no parameter
    /// set), stamped with `compute_time_ns`.
    fn answer(&self, body: Option<&Body>, compute_time_ns: u64) -> Self::Result;
}

impl Answer for TouchdownState {
    fn answer(&self, body: Option<&Body>, compute_time_ns: u64) -> ImpactResult {
        impact_result(self, body, compute_time_ns)
    }
}

impl Answer for TouchdownStateV2 {
    fn answer(&self, body: Option<&Body>, compute_time_ns: u64) -> ImpactResultV2 {
        impact_result_v2(self, body, compute_time_ns)
    }
}

/// The stable status code of a model error, with the offending component and value.
pub fn status_of(e: &TouchdownError) -> (StatusCode, usize, f64) {
    match *e {
        TouchdownError::StrikeIndexNotFinite(v) => (StatusCode::StrikeIndexNotFinite, 0, v),
        TouchdownError::StrikeIndexOutOfRange(v) => (StatusCode::StrikeIndexOutOfRange, 0, v),
        TouchdownError::NotFinite {
            field: TouchdownField::Q,
            index,
            value,
        } => (StatusCode::QNotFinite, index, value),
        TouchdownError::NotFinite {
            field: TouchdownField::Qdot,
            index,
            value,
        } => (StatusCode::QdotNotFinite, index, value),
        TouchdownError::ZeroKineticEnergy => (StatusCode::ZeroKineticEnergy, 0, 0.0),
        TouchdownError::Overflow { index, value, .. } => (StatusCode::Overflow, index, value),
        TouchdownError::NotPositiveDefinite(_) => (StatusCode::NotPositiveDefinite, 0, 0.0),
        TouchdownError::InvalidOption { name, value, .. } => (
            StatusCode::InvalidOption,
            usize::from(name != "restitution"),
            value,
        ),
        TouchdownError::SlidingDoesNotEnd { friction } => {
            (StatusCode::SlidingDoesNotEnd, 0, friction)
        }
    }
}

/// How a rejected touchdown is worded: the daemon's message for the same status, naming the
/// offending field and value.
pub fn error_message(e: &TouchdownError) -> String {
    let (code, index, value) = status_of(e);
    status_message(code, index as u32, value)
}

/// The output fields of a model report (`footstrike eval`'s `"ok"` line).
#[inline]
pub fn result_fields(v: &VariantReport) -> ResultFields {
    let r = &v.report;
    ResultFields {
        qdot_plus: r.qdot_plus.into(),
        kinetic_energy: r.kinetic_energy,
        kinetic_energy_after: r.kinetic_energy_after,
        cmske: r.cmske,
        cmske_ratio: r.cmske_ratio,
        effective_mass: r.effective_mass,
        critical_friction: r.critical_friction,
        impulse: r.impulse.into(),
        friction_needed: v.friction_needed,
        joint_impulse: v.joint_impulse.into(),
        slid: v.slid,
        slip_velocity: v.slip_velocity,
    }
}

/// The model's options for the options a message or line asks for.
pub fn impact_options(o: &ModelOptions) -> ImpactOptions {
    ImpactOptions::from(*o)
}

/// The options as a message or line carries them, for the model's options: the inverse of
/// [`impact_options`].
pub fn model_options(o: &ImpactOptions) -> ModelOptions {
    ModelOptions::from(*o)
}

/// The output line of input line `id` for what the model made of it.
pub fn result_line(id: u64, outcome: &Result<VariantReport, TouchdownError>) -> ResultLine {
    match outcome {
        Ok(r) => ResultLine::ok(id, result_fields(r)),
        Err(e) => ResultLine::error(Some(id), error_message(e)),
    }
}

/// The model input of one `footstrike eval` input line.
pub fn touchdown(line: &TouchdownLine) -> Touchdown {
    Touchdown::new(line.q, line.qdot, line.strike_index)
}

/// The touchdown message for one `footstrike eval` input line (default body, sequence = id).
pub fn state_from_line(line: &TouchdownLine, source: SourceId) -> TouchdownState {
    TouchdownState::new(source, line.id, line.strike_index, line.q, line.qdot)
}

/// The version-2 touchdown message for one `footstrike eval` input line: default body,
/// sequence = id, and the line's model options.
pub fn state_v2_from_line(line: &TouchdownLine, source: SourceId) -> TouchdownStateV2 {
    TouchdownStateV2 {
        options: WireOptions::from(line.options),
        ..TouchdownStateV2::new(source, line.id, line.strike_index, line.q, line.qdot)
    }
}

/// `footstrike eval` for one parsed line: the output line, straight from the model (with the
/// line's model options).
pub fn evaluate_line(line: &TouchdownLine, body: &Body) -> ResultLine {
    let options = impact_options(&line.options);
    result_line(
        line.id,
        &model::evaluate_with(body, &touchdown(line), &options),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use footstrike_msgs::{JointSetting, LegSetting};
    use footstrike_testkit::random::uniform;

    #[test]
    fn every_model_error_maps_to_its_code_and_message() {
        let body = Body::table_1();
        let good = TouchdownState::new(
            SourceId::new(1, 2, footstrike_msgs::Foot::Left),
            9,
            0.2,
            [0.0, 0.0, 0.1, 0.2, 0.3],
            [3.0, -1.0, 0.0, 0.0, 0.0],
        );
        let ok = impact_result(&good, Some(&body), 5);
        assert!(ok.is_ok());
        assert_eq!(
            (ok.source, ok.sequence, ok.compute_time_ns),
            (good.source, 9, 5)
        );

        let mut s = good;
        s.version = 99;
        assert_eq!(
            impact_result(&s, Some(&body), 0).status,
            StatusCode::UnknownVersion as u32
        );
        assert_eq!(
            impact_result(&good, None, 0).status,
            StatusCode::UnknownBodyParameters as u32
        );

        let mut s = good;
        s.q[3] = f64::NAN;
        let r = impact_result(&s, Some(&body), 0);
        assert_eq!(
            (r.status, r.error_index),
            (StatusCode::QNotFinite as u32, 3)
        );
        assert_eq!(
            footstrike_msgs::json::error_message(&r),
            "q[3] (beta) = NaN is not a finite number"
        );
        // The wire message says what the model says.
        let model_msg = model::evaluate(&body, &Touchdown::new(s.q, s.qdot, s.strike_index))
            .unwrap_err()
            .to_string();
        assert_eq!(model_msg, footstrike_msgs::json::error_message(&r));

        let mut s = good;
        s.strike_index = 2.0;
        let r = impact_result(&s, Some(&body), 0);
        assert_eq!(r.status, StatusCode::StrikeIndexOutOfRange as u32);
        assert_eq!(r.cmske, 0.0);
    }

    /// The one-mapping guarantee: a line evaluated by the model and formatted at the edge
    /// (eval, sweep) equals the line made from the daemon's wire result (send), numbers and
    /// error words alike, over valid and invalid inputs of every kind.
    #[test]
    fn the_edge_and_the_wire_give_the_same_line() {
        let body = Body::table_1();
        let mut next = uniform(0x9e37_79b9_7f4a_7c15);
        let specials = [f64::NAN, f64::INFINITY, -f64::INFINITY, 1e300, -2.0, 0.0];
        let mut kinds = std::collections::BTreeSet::new();
        for id in 0..4000u64 {
            let mut q = [0.0; 5];
            let mut qdot = [0.0; 5];
            for k in 0..5 {
                q[k] = (next() - 0.5) * 1.2;
                qdot[k] = (next() - 0.5) * 8.0;
            }
            let mut strike_index = next();
            match id % 9 {
                0 => strike_index = specials[(id / 9) as usize % specials.len()] + 0.5,
                1 => q[(id / 9) as usize % 5] = specials[(id / 9) as usize % 3],
                2 => qdot[(id / 9) as usize % 5] = specials[(id / 9) as usize % specials.len()],
                3 => qdot = [0.0; 5],
                _ => {}
            }
            let line = TouchdownLine::new(id, strike_index, q, qdot);
            let edge = evaluate_line(&line, &body);
            let state = state_from_line(&line, SourceId::default());
            let wire = ResultLine::from_impact_result(id, &impact_result(&state, Some(&body), 0));
            assert_eq!(edge, wire, "line {id}: {line:?}");
            kinds.insert(match &edge.error {
                None => "ok".to_string(),
                Some(e) => e.split(" = ").next().unwrap_or(e).to_string(),
            });
        }
        // Results and several kinds of rejection were compared, not only one.
        assert!(kinds.len() >= 5, "{kinds:?}");
    }

    /// A touchdown line, bad in one of several ways for some ids.
    fn line(id: u64, next: &mut impl FnMut() -> f64) -> TouchdownLine {
        let mut q = [0.0; 5];
        let mut qdot = [0.0; 5];
        for k in 0..5 {
            q[k] = (next() - 0.5) * 1.2;
            qdot[k] = (next() - 0.5) * 8.0;
        }
        let mut l = TouchdownLine::new(id, next(), q, qdot);
        match id % 13 {
            0 => l.strike_index = 1.5,
            1 => l.q[id as usize % 5] = f64::NAN,
            2 => l.qdot = [0.0; 5],
            _ => {}
        }
        l
    }

    fn options(next: &mut impl FnMut() -> f64) -> ModelOptions {
        let joint = |x: f64| {
            if x < 0.5 {
                JointSetting::Free
            } else {
                JointSetting::Locked
            }
        };
        let pick = next();
        ModelOptions {
            ankle: joint(next()),
            knee: joint(next()),
            restitution: match pick {
                p if p < 0.4 => 0.0,
                p if p < 0.95 => next(),
                _ => 1.0 + next(), // out of range
            },
            friction: match next() {
                f if f < 0.4 => None,
                f if f < 0.97 => Some(next() * 0.8),
                _ => Some(-next()), // out of range
            },
            leg: if next() < 0.75 {
                LegSetting::Full
            } else {
                LegSetting::FootShank
            },
        }
    }

    /// For the paper's options, version 2 answers what version 1 answers, bit for bit, and its
    /// variant outputs are those of the paper's model.
    #[test]
    fn version_2_with_the_papers_options_answers_what_version_1_answers() {
        let body = Body::table_1();
        let mut next = uniform(0x2545_f491_4f6c_dd1d);
        let mut ok = 0;
        for id in 0..3000u64 {
            let l = line(id, &mut next);
            let mut v1 = state_from_line(&l, SourceId::new(1, 2, footstrike_msgs::Foot::Left));
            v1.body_id = u32::from(id % 17 == 5); // sometimes a body the daemon lacks
            let bodies = (v1.body_id == 0).then_some(&body);
            let expected = impact_result(&v1, bodies, 77);
            let v2 = impact_result_v2(&TouchdownStateV2::from(v1), bodies, 77);
            assert_eq!(format!("{:?}", v2.to_v1()), format!("{expected:?}"), "{id}");
            assert_eq!(v2.version, SCHEMA_VERSION_V2);
            assert_eq!(v2.options, WireOptions::PAPER);
            assert_eq!(
                (v2.joint_impulse, v2.slid, v2.slip_velocity),
                ([0.0; 2], 0, 0.0)
            );
            assert_eq!(
                v2.friction_needed(),
                footstrike_msgs::json::friction_ratio(expected.impulse).filter(|_| v2.is_ok())
            );
            ok += usize::from(v2.is_ok());
        }
        assert!(ok > 1000 && ok < 3000, "{ok}");
    }

    /// The one-mapping guarantee for version 2: a line with options evaluated at the edge
    /// (`eval`) equals the line made from the daemon's version-2 result (`send`).
    #[test]
    fn the_edge_and_the_wire_give_the_same_line_with_options() {
        let body = Body::table_1();
        let mut next = uniform(0x9e37_79b9_7f4a_7c15);
        let mut kinds = std::collections::BTreeSet::new();
        let (mut slid, mut locked) = (0, 0);
        for id in 0..4000u64 {
            let mut l = line(id, &mut next);
            l.options = options(&mut next);
            let edge = evaluate_line(&l, &body);
            let state = state_v2_from_line(&l, SourceId::default());
            let r = impact_result_v2(&state, Some(&body), 0);
            assert_eq!(ModelOptions::try_from(r.options), Ok(l.options));
            let wire = ResultLine::from_impact_result_v2(id, &r);
            assert_eq!(edge, wire, "line {id}: {l:?}");
            assert_eq!(edge.to_json(), wire.to_json());
            slid += usize::from(r.slid());
            locked += usize::from(r.joint_impulse != [0.0; 2]);
            kinds.insert(match &edge.error {
                None => "ok".to_string(),
                Some(e) => e.split(" = ").next().unwrap_or(e).to_string(),
            });
        }
        // Results of sliding and of locked joints, and the option errors, were compared too.
        assert!(slid > 50 && locked > 500, "slid {slid}, locked {locked}");
        for kind in ["ok", "restitution", "friction", "strike_index"] {
            assert!(kinds.contains(kind), "{kinds:?}");
        }
    }

    #[test]
    fn version_2_rejects_unknown_versions_and_option_bytes_with_their_index() {
        let body = Body::table_1();
        let good = TouchdownStateV2::new(
            SourceId::new(1, 2, footstrike_msgs::Foot::Right),
            9,
            0.2,
            [0.0, 0.0, 0.1, 0.2, 0.3],
            [3.0, -1.0, 0.0, 0.0, 0.0],
        );
        assert!(impact_result_v2(&good, Some(&body), 0).is_ok());
        let status = |s: &TouchdownStateV2| {
            let r = impact_result_v2(s, Some(&body), 0);
            assert_eq!(r.options, s.options, "options echoed");
            assert_eq!((r.source, r.sequence), (s.source, s.sequence));
            (r.status_code(), r.error_index, r.error_value, r.cmske)
        };
        let bad = |f: fn(&mut TouchdownStateV2)| {
            let mut s = good;
            f(&mut s);
            status(&s)
        };
        assert_eq!(
            bad(|s| s.version = 1),
            (Some(StatusCode::UnknownVersion), 0, 1.0, 0.0)
        );
        assert_eq!(
            bad(|s| s.version = 3),
            (Some(StatusCode::UnknownVersion), 0, 3.0, 0.0)
        );
        assert_eq!(
            bad(|s| s.options.ankle = 2),
            (Some(StatusCode::InvalidOption), 2, 2.0, 0.0)
        );
        assert_eq!(
            bad(|s| s.options.knee = 9),
            (Some(StatusCode::InvalidOption), 3, 9.0, 0.0)
        );
        assert_eq!(
            bad(|s| s.options.leg = 200),
            (Some(StatusCode::InvalidOption), 4, 200.0, 0.0)
        );
        assert_eq!(
            bad(|s| s.options.friction_limited = 2),
            (Some(StatusCode::InvalidOption), 5, 2.0, 0.0)
        );
        assert_eq!(
            bad(|s| s.options.restitution = 1.25),
            (Some(StatusCode::InvalidOption), 0, 1.25, 0.0)
        );
        assert_eq!(
            bad(|s| {
                s.options.friction_limited = 1;
                s.options.friction = -0.5;
            }),
            (Some(StatusCode::InvalidOption), 1, -0.5, 0.0)
        );
        // Without the flag the friction number is not read.
        assert_eq!(bad(|s| s.options.friction = -0.5).0, Some(StatusCode::Ok));
        let r = impact_result_v2(&good, None, 0);
        assert_eq!(
            (r.status_code(), r.error_value),
            (Some(StatusCode::UnknownBodyParameters), 0.0)
        );
    }
}
