//! The one path from a wire message to the model and back.
//!
//! `footstrike eval`, the daemon and `footstrike send` all answer a touchdown with the same
//! [`ImpactResult`]: [`impact_result`] validates the message (schema version, body-parameter
//! set), calls [`model::evaluate`] and maps every [`TouchdownError`] to its stable
//! [`StatusCode`], so the same input gives the same output line whichever way it travels.

use footstrike_msgs::json::{ResultLine, TouchdownLine};
use footstrike_msgs::{ImpactResult, SCHEMA_VERSION, SourceId, StatusCode, TouchdownState};

use crate::model::{self, Body, Touchdown, TouchdownError, TouchdownField};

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
    }
}

/// The touchdown message for one `footstrike eval` input line (default body, sequence = id).
pub fn state_from_line(line: &TouchdownLine, source: SourceId) -> TouchdownState {
    TouchdownState::new(source, line.id, line.strike_index, line.q, line.qdot)
}

/// `footstrike eval` for one parsed line: the output line.
pub fn evaluate_line(line: &TouchdownLine, body: &Body) -> ResultLine {
    let state = state_from_line(line, SourceId::default());
    ResultLine::from_impact_result(line.id, &impact_result(&state, Some(body), 0))
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
