//! The JSON-lines contract of `footstrike eval` (and `footstrike send`).
//!
//! In, one object per line (unknown keys are ignored, blank lines skipped):
//!
//! ```json
//! {"id": 7, "strike_index": 0.25, "q": [0, 0, 0, 0.26, 0.26], "qdot": [0, -1, 0, 0, 0]}
//! ```
//!
//! The model options are optional keys, each defaulting to the paper's model: `"ankle"` and
//! `"knee"` (`"free"` or `"locked"`), `"restitution"` (`e` in `[0, 1]`), `"friction"` (the
//! floor's `mu >= 0`; absent: no slip limit) and `"leg"` (`"full"` or `"foot-shank"`).
//!
//! Out, one line per input line, in input order:
//!
//! ```json
//! {"id": 7, "status": "ok", "qdot_plus": [..5], "kinetic_energy": 36.48, "cmske": 33.6,
//!  "cmske_ratio": 0.92, "effective_mass": 67.2, "critical_friction": 0.1, "impulse": [t, n], ...}
//! {"id": 7, "status": "error", "error": "strike_index = 1.5 is outside [0, 1] (0 = heel, 1 = toe)"}
//! ```
//!
//! `id` is `null` in an error line when the input line gives no usable id. SI units, angles in
//! radians, vectors in the order of `q = [x_A, y_A, alpha, beta, gamma]`.

use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::options::{JointSetting, LegSetting, ModelOptions};
use crate::result::{ImpactResult, StatusCode};
use crate::v2::{ImpactResultV2, OptionError};
use crate::wire::ResultMessage;

/// Names of the five generalised coordinates, in the order of `q`.
pub const COORDINATE_NAMES: [&str; 5] = ["x_A", "y_A", "alpha", "beta", "gamma"];

/// One parsed input line.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TouchdownLine {
    /// The caller's id, echoed in the output line.
    pub id: u64,
    /// Strike index `s` (range checked by the model, not here).
    pub strike_index: f64,
    /// `[x_A, y_A, alpha, beta, gamma]`, m and rad.
    pub q: [f64; 5],
    /// Pre-impact velocities, m/s and rad/s.
    pub qdot: [f64; 5],
    /// The model options (absent keys: the paper's model).
    #[serde(flatten)]
    pub options: ModelOptions,
}

impl TouchdownLine {
    /// A line of the paper's model.
    pub fn new(id: u64, strike_index: f64, q: [f64; 5], qdot: [f64; 5]) -> Self {
        TouchdownLine {
            id,
            strike_index,
            q,
            qdot,
            options: ModelOptions::PAPER,
        }
    }
}

/// An input line that could not be read: the id when one was found, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct LineError {
    /// The line's id, when it had a valid one.
    pub id: Option<u64>,
    /// What is wrong, naming the field and the bad value.
    pub message: String,
}

impl TouchdownLine {
    /// Parses one line of `footstrike eval` input. Errors name the field and the bad value.
    pub fn parse(line: &str) -> Result<TouchdownLine, LineError> {
        let (value, huge) = parse_json(line)?;
        let Value::Object(obj) = value else {
            return Err(LineError {
                id: None,
                message: format!("expected a JSON object, found {}", short(&value)),
            });
        };
        let id = match obj.get("id") {
            None => {
                return Err(LineError {
                    id: None,
                    message: "missing field id".into(),
                });
            }
            Some(v) => v.as_u64().ok_or_else(|| LineError {
                id: None,
                message: format!("id = {} is not an unsigned 64-bit integer", short(v)),
            })?,
        };
        let fail = |message: String| LineError {
            id: Some(id),
            message,
        };
        let strike_index = match obj.get("strike_index") {
            None => return Err(fail("missing field strike_index".into())),
            Some(v) => number(v, &huge).map_err(|why| fail(format!("strike_index = {why}")))?,
        };
        let q = vector5(&obj, "q", &huge).map_err(fail)?;
        let qdot = vector5(&obj, "qdot", &huge).map_err(fail)?;
        let options = options(&obj, &huge).map_err(fail)?;
        Ok(TouchdownLine {
            id,
            strike_index,
            q,
            qdot,
            options,
        })
    }
}

/// Parses a line as JSON. A number beyond the range of `f64` (say `1e400`) is a JSON syntax
/// error for serde_json; so that such a line keeps its id and its message names the field,
/// each such number is re-read as a string and remembered in the returned list.
fn parse_json(line: &str) -> Result<(Value, Vec<String>), LineError> {
    let mut text = std::borrow::Cow::Borrowed(line);
    let mut huge = Vec::new();
    loop {
        match serde_json::from_str::<Value>(&text) {
            Ok(v) => return Ok((v, huge)),
            Err(e) if e.to_string().starts_with("number out of range") && huge.len() < 16 => {
                let Some((start, end)) = number_token_at(&text, e.line(), e.column()) else {
                    return Err(LineError {
                        id: None,
                        message: format!("not valid JSON: {e}"),
                    });
                };
                let token = text[start..end].to_string();
                text = format!("{}\"{token}\"{}", &text[..start], &text[end..]).into();
                huge.push(token);
            }
            Err(e) => {
                return Err(LineError {
                    id: None,
                    message: format!("not valid JSON: {e}"),
                });
            }
        }
    }
}

/// Byte range of the JSON number that ends at (1-based) `line`, `column` of `text`.
fn number_token_at(text: &str, line: usize, column: usize) -> Option<(usize, usize)> {
    let line_start = text
        .split_inclusive('\n')
        .take(line.saturating_sub(1))
        .map(str::len)
        .sum::<usize>();
    let bytes = text.as_bytes();
    let is_num = |b: u8| b.is_ascii_digit() || matches!(b, b'-' | b'+' | b'.' | b'e' | b'E');
    let mut end = (line_start + column).min(bytes.len());
    while end > 0 && !is_num(bytes[end - 1]) {
        end -= 1;
    }
    while end < bytes.len() && is_num(bytes[end]) {
        end += 1;
    }
    let mut start = end;
    while start > 0 && is_num(bytes[start - 1]) {
        start -= 1;
    }
    (start < end).then_some((start, end))
}

/// A JSON value as an `f64`; the error text is `<value> is not a number` or says the number
/// lies beyond double precision.
fn number(v: &Value, huge: &[String]) -> Result<f64, String> {
    if let Some(x) = v.as_f64() {
        return Ok(x);
    }
    match v {
        Value::String(s) if huge.contains(s) => Err(format!(
            "{s} is beyond the range of double precision (about 1.8e308)"
        )),
        _ => Err(format!("{} is not a number", short(v))),
    }
}

fn vector5(
    obj: &serde_json::Map<String, Value>,
    field: &str,
    huge: &[String],
) -> Result<[f64; 5], String> {
    let v = obj
        .get(field)
        .ok_or_else(|| format!("missing field {field}"))?;
    let Value::Array(items) = v else {
        return Err(format!(
            "{field} = {} is not an array of 5 numbers [x_A, y_A, alpha, beta, gamma]",
            short(v)
        ));
    };
    if items.len() != 5 {
        return Err(format!(
            "{field} has {} elements, expected 5 [x_A, y_A, alpha, beta, gamma]",
            items.len()
        ));
    }
    let mut out = [0.0; 5];
    for (i, item) in items.iter().enumerate() {
        out[i] = number(item, huge).map_err(|why| {
            let name = COORDINATE_NAMES[i];
            match field {
                "qdot" => format!("{field}[{i}] (d{name}/dt) = {why}"),
                _ => format!("{field}[{i}] ({name}) = {why}"),
            }
        })?;
    }
    Ok(out)
}

/// The optional model keys of a line; their ranges are checked by the model.
fn options(obj: &serde_json::Map<String, Value>, huge: &[String]) -> Result<ModelOptions, String> {
    let mut o = ModelOptions::PAPER;
    let word = |key: &str, allowed: &str| -> Result<Option<String>, String> {
        match obj.get(key) {
            None | Some(Value::Null) => Ok(None),
            Some(Value::String(s)) => Ok(Some(s.clone())),
            Some(v) => Err(format!("{key} = {} is not {allowed}", short(v))),
        }
    };
    for (key, slot) in [("ankle", &mut o.ankle), ("knee", &mut o.knee)] {
        if let Some(w) = word(key, "\"free\" or \"locked\"")? {
            *slot = JointSetting::from_name(&w)
                .ok_or_else(|| format!("{key} = \"{w}\" is not \"free\" or \"locked\""))?;
        }
    }
    if let Some(w) = word("leg", "\"full\" or \"foot-shank\"")? {
        o.leg = LegSetting::from_name(&w)
            .ok_or_else(|| format!("leg = \"{w}\" is not \"full\" or \"foot-shank\""))?;
    }
    match obj.get("restitution") {
        None | Some(Value::Null) => {}
        Some(v) => o.restitution = number(v, huge).map_err(|why| format!("restitution = {why}"))?,
    }
    match obj.get("friction") {
        None | Some(Value::Null) => {}
        Some(v) => o.friction = Some(number(v, huge).map_err(|why| format!("friction = {why}"))?),
    }
    Ok(o)
}

/// A value as text for an error message, cut to a readable length.
fn short(v: &Value) -> String {
    let s = v.to_string();
    if s.chars().count() > 40 {
        let cut: String = s.chars().take(37).collect();
        format!("{cut}...")
    } else {
        s
    }
}

/// `"ok"` or `"error"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LineStatus {
    Ok,
    Error,
}

/// The result fields of an `"ok"` output line.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ResultFields {
    /// Post-impact velocities `qdot+`, m/s and rad/s.
    pub qdot_plus: [f64; 5],
    /// Pre-impact kinetic energy `T`, J.
    pub kinetic_energy: f64,
    /// Post-impact kinetic energy `T+`, J.
    pub kinetic_energy_after: f64,
    /// CMSKE `T_c`, J.
    pub cmske: f64,
    /// `T_c / T`.
    pub cmske_ratio: f64,
    /// Effective mass `m_e`, kg.
    pub effective_mass: f64,
    /// Critical friction coefficient `mu_c`.
    pub critical_friction: f64,
    /// Contact impulse `[tangential, normal]`, N s.
    pub impulse: [f64; 2],
    /// `|impulse_t / impulse_n|` of the sticking impulse: the least floor friction with which
    /// the foot sticks at these velocities; `null` when the sticking impulse does not press
    /// the foot on the ground (no friction is enough).
    #[serde(default)]
    pub friction_needed: Option<f64>,
    /// Impulsive moments of the locked joints `[ankle, knee]`, N m s; 0 where free.
    #[serde(default)]
    pub joint_impulse: [f64; 2],
    /// Whether the contact slid during the impact (only with a floor friction).
    #[serde(default)]
    pub slid: bool,
    /// Tangential velocity of the contact point after the impact, m/s; 0 when it stuck.
    #[serde(default)]
    pub slip_velocity: f64,
}

/// `|t / n|` for a normal impulse `n > 0`, else `None`.
pub fn friction_ratio(impulse: [f64; 2]) -> Option<f64> {
    (impulse[1] > 0.0).then(|| (impulse[0] / impulse[1]).abs())
}

impl From<&ImpactResult> for ResultFields {
    /// The fields of a version-1 result: the paper's model, so the contact stuck, no joint was
    /// locked, and the friction needed is the ratio of its impulse.
    fn from(r: &ImpactResult) -> Self {
        ResultFields {
            qdot_plus: r.qdot_plus,
            kinetic_energy: r.kinetic_energy,
            kinetic_energy_after: r.kinetic_energy_after,
            cmske: r.cmske,
            cmske_ratio: r.cmske_ratio,
            effective_mass: r.effective_mass,
            critical_friction: r.critical_friction,
            impulse: r.impulse,
            friction_needed: friction_ratio(r.impulse),
            joint_impulse: [0.0; 2],
            slid: false,
            slip_velocity: 0.0,
        }
    }
}

impl From<&ImpactResultV2> for ResultFields {
    /// The fields of a version-2 result: every output of the variant it was evaluated with.
    fn from(r: &ImpactResultV2) -> Self {
        ResultFields {
            qdot_plus: r.qdot_plus,
            kinetic_energy: r.kinetic_energy,
            kinetic_energy_after: r.kinetic_energy_after,
            cmske: r.cmske,
            cmske_ratio: r.cmske_ratio,
            effective_mass: r.effective_mass,
            critical_friction: r.critical_friction,
            impulse: r.impulse,
            friction_needed: r.friction_needed(),
            joint_impulse: r.joint_impulse,
            slid: r.slid(),
            slip_velocity: r.slip_velocity,
        }
    }
}

/// One output line.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ResultLine {
    /// The input line's id (`null` when it had none).
    pub id: Option<u64>,
    /// `"ok"` or `"error"`.
    pub status: LineStatus,
    /// The result, for `"ok"`.
    #[serde(flatten, default, skip_serializing_if = "Option::is_none")]
    pub result: Option<ResultFields>,
    /// Why the line was rejected, for `"error"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

impl ResultLine {
    /// An `"ok"` line.
    pub fn ok(id: u64, result: ResultFields) -> Self {
        ResultLine {
            id: Some(id),
            status: LineStatus::Ok,
            result: Some(result),
            error: None,
        }
    }

    /// An `"error"` line.
    pub fn error(id: Option<u64>, message: impl Into<String>) -> Self {
        ResultLine {
            id,
            status: LineStatus::Error,
            result: None,
            error: Some(message.into()),
        }
    }

    /// The line for a daemon result (ok or rejected) answering input line `id`.
    pub fn from_impact_result(id: u64, r: &ImpactResult) -> Self {
        if r.is_ok() {
            ResultLine::ok(id, ResultFields::from(r))
        } else {
            ResultLine::error(Some(id), error_message(r))
        }
    }

    /// The line for a version-2 daemon result (ok or rejected) answering input line `id`: for
    /// the same touchdown and options, the line `footstrike eval` prints.
    pub fn from_impact_result_v2(id: u64, r: &ImpactResultV2) -> Self {
        if r.is_ok() {
            ResultLine::ok(id, ResultFields::from(r))
        } else {
            ResultLine::error(Some(id), error_message(r))
        }
    }

    /// The line for an input line that did not parse.
    pub fn from_line_error(e: &LineError) -> Self {
        ResultLine::error(e.id, e.message.clone())
    }

    /// The line as compact JSON (no trailing newline).
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("a ResultLine always serialises")
    }
}

/// The human-readable message for a rejected result ([`ImpactResult`] or [`ImpactResultV2`]),
/// naming the field and value. An unknown version is worded with the version the result's
/// own service expects.
pub fn error_message<R: ResultMessage>(r: &R) -> String {
    match r.status_code() {
        Some(StatusCode::UnknownVersion) => unknown_version(r.error_value(), R::VERSION),
        Some(code) => status_message(code, r.error_index(), r.error_value()),
        None => format!("unknown status code {}", r.status()),
    }
}

fn unknown_version(received: f64, expected: u32) -> String {
    format!("version = {received} is not a known message schema version (expected {expected})")
}

/// The human-readable message of status `code` with its offending component `index` and
/// `value` (as carried in [`ImpactResult::error_index`] and [`ImpactResult::error_value`]).
/// Every way a result reaches a person (`footstrike eval`, `send`, `sweep`, the replay) words
/// a rejection with this function.
pub fn status_message(code: StatusCode, index: u32, value: f64) -> String {
    let v = value;
    let i = index as usize;
    let name = COORDINATE_NAMES.get(i).copied().unwrap_or("?");
    match code {
        StatusCode::Ok => "ok".into(),
        StatusCode::UnknownVersion => unknown_version(v, crate::SCHEMA_VERSION),
        StatusCode::StrikeIndexNotFinite => {
            format!("strike_index = {v:?} is not a finite number")
        }
        StatusCode::StrikeIndexOutOfRange => {
            format!("strike_index = {v:?} is outside [0, 1] (0 = heel, 1 = toe)")
        }
        StatusCode::QNotFinite => format!("q[{i}] ({name}) = {v:?} is not a finite number"),
        StatusCode::QdotNotFinite => {
            format!("qdot[{i}] (d{name}/dt) = {v:?} is not a finite number")
        }
        StatusCode::Overflow => format!(
            "qdot[{i}] (d{name}/dt) = {v:?} is too large: the result overflows double precision"
        ),
        StatusCode::UnknownBodyParameters => {
            format!("body_id = {v} names no body-parameter set of the daemon")
        }
        StatusCode::InvalidOption => match index {
            OptionError::RESTITUTION => format!("restitution = {v:?} must be a number in [0, 1]"),
            OptionError::FRICTION => format!("friction = {v:?} must be a finite number >= 0"),
            OptionError::ANKLE => format!("ankle = {v} is not 0 (free) or 1 (locked)"),
            OptionError::KNEE => format!("knee = {v} is not 0 (free) or 1 (locked)"),
            OptionError::LEG => format!("leg = {v} is not 0 (full) or 1 (foot-shank)"),
            OptionError::FRICTION_LIMITED => {
                format!("friction_limited = {v} is not 0 (no slip limit) or 1 (friction applies)")
            }
            _ => format!("model option {index} = {v:?} is out of its range"),
        },
        StatusCode::SlidingDoesNotEnd => format!(
            "the sliding impact does not end for friction = {v:?}: sliding makes the contact \
             approach faster (Painleve's paradox); a larger friction coefficient sticks"
        ),
        StatusCode::InvalidBody => {
            let p = crate::BODY_PARAMETER_NAMES.get(i).copied().unwrap_or("?");
            format!(
                "body parameter {p} = {v:?} is not physical (every parameter finite and > 0, \
                 every centre of mass inside its segment: d < l)"
            )
        }
        StatusCode::TooManyBodies => {
            format!("this client already has the daemon's maximum of {v} registered bodies")
        }
        StatusCode::InvalidBodyId => match index {
            0 => format!(
                "body_id = {v} is outside the registered range [{}, {}]",
                crate::REGISTERED_BODY_IDS.start,
                crate::REGISTERED_BODY_IDS.end - 1
            ),
            1 => format!("body_id = {v} is registered with other values"),
            _ => format!("body_id = {v} is not registered by this client"),
        },
        StatusCode::TooManyClients => {
            format!("the daemon already serves its maximum of {v} clients")
        }
        StatusCode::InvalidRequest => match index {
            0 => unknown_version(v, crate::SCHEMA_VERSION_V2),
            _ => format!("control request kind {v} is not known"),
        },
        StatusCode::ForeignClient => {
            format!("client id {v} belongs to another client")
        }
        code @ (StatusCode::ZeroKineticEnergy
        | StatusCode::NotPositiveDefinite
        | StatusCode::Internal
        | StatusCode::Pong
        | StatusCode::BodyRegistered
        | StatusCode::BodyRemoved) => code.description().into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_the_contract_example() {
        let l = TouchdownLine::parse(
            r#"{"id": 7, "strike_index": 0.25, "q": [0, 0, 0, 0.2, 0.3], "qdot": [1, -1, 0, 0, 0], "note": "x"}"#,
        )
        .unwrap();
        assert_eq!(l.id, 7);
        assert_eq!(l.strike_index, 0.25);
        assert_eq!(l.q, [0.0, 0.0, 0.0, 0.2, 0.3]);
        assert_eq!(l.qdot[0], 1.0);
    }

    #[test]
    fn errors_name_the_field_and_value() {
        let cases = [
            ("not json", None, "not valid JSON"),
            ("[1, 2]", None, "expected a JSON object"),
            (r#"{"strike_index": 0}"#, None, "missing field id"),
            (r#"{"id": -3}"#, None, "id = -3"),
            (
                r#"{"id": 1, "q": []}"#,
                Some(1),
                "missing field strike_index",
            ),
            (
                r#"{"id": 1, "strike_index": "heel"}"#,
                Some(1),
                "strike_index = \"heel\" is not a number",
            ),
            (
                r#"{"id": 2, "strike_index": 0, "q": [0, 0, 0, 0], "qdot": [0,0,0,0,0]}"#,
                Some(2),
                "q has 4 elements, expected 5",
            ),
            (
                r#"{"id": 2, "strike_index": 0, "q": [0, 0, 0, 0, 0], "qdot": [0,0,null,0,0]}"#,
                Some(2),
                "qdot[2] (dalpha/dt) = null is not a number",
            ),
            (
                r#"{"id": 4, "strike_index": 0, "q": [0, 0, 0, 0, 0], "qdot": [1e400,0,0,0,0]}"#,
                Some(4),
                "qdot[0] (dx_A/dt) = 1e400 is beyond the range of double precision",
            ),
            (
                r#"{"id": 5, "strike_index": -2E+999, "q": [0, 0, 0, 0, 0], "qdot": [0,0,0,0,0]}"#,
                Some(5),
                "strike_index = -2E+999 is beyond",
            ),
            (
                r#"{"id": 2, "strike_index": 0, "q": 5, "qdot": [0,0,0,0,0]}"#,
                Some(2),
                "q = 5 is not an array",
            ),
        ];
        for (line, id, expected) in cases {
            let e = TouchdownLine::parse(line).unwrap_err();
            assert_eq!(e.id, id, "{line}");
            assert!(
                e.message.contains(expected),
                "{:?} lacks {expected:?}",
                e.message
            );
        }
    }

    #[test]
    fn output_lines_follow_the_contract() {
        let r = ImpactResult {
            cmske_ratio: 0.5,
            ..ImpactResult::default()
        };
        let ok: Value =
            serde_json::from_str(&ResultLine::from_impact_result(7, &r).to_json()).unwrap();
        assert_eq!(ok["id"], 7);
        assert_eq!(ok["status"], "ok");
        assert_eq!(ok["cmske_ratio"], 0.5);
        assert_eq!(ok["qdot_plus"].as_array().unwrap().len(), 5);
        assert_eq!(ok["impulse"].as_array().unwrap().len(), 2);
        assert!(ok.get("error").is_none());

        let bad = ImpactResult {
            status: StatusCode::StrikeIndexOutOfRange as u32,
            error_value: 1.5,
            ..ImpactResult::default()
        };
        let line = ResultLine::from_impact_result(8, &bad);
        let err: Value = serde_json::from_str(&line.to_json()).unwrap();
        assert_eq!(err["status"], "error");
        assert_eq!(
            err["error"],
            "strike_index = 1.5 is outside [0, 1] (0 = heel, 1 = toe)"
        );
        assert!(err.get("cmske").is_none());
        let back: ResultLine = serde_json::from_str(&line.to_json()).unwrap();
        assert_eq!(back, line);

        let unparsed = ResultLine::error(None, "not valid JSON");
        assert_eq!(
            unparsed.to_json(),
            r#"{"id":null,"status":"error","error":"not valid JSON"}"#
        );
    }

    #[test]
    fn version_2_lines_carry_the_variants_outputs_and_name_the_bad_option() {
        let r = ImpactResultV2 {
            cmske_ratio: 0.5,
            friction_needed: 0.25,
            has_friction_needed: 1,
            joint_impulse: [1.5, -2.0],
            slid: 1,
            slip_velocity: 0.125,
            ..ImpactResultV2::default()
        };
        let line = ResultLine::from_impact_result_v2(3, &r);
        let f = line.result.unwrap();
        assert_eq!(f.cmske_ratio, 0.5);
        assert_eq!(f.friction_needed, Some(0.25));
        assert_eq!(f.joint_impulse, [1.5, -2.0]);
        assert!(f.slid);
        assert_eq!(f.slip_velocity, 0.125);
        let none = ImpactResultV2 {
            friction_needed: 0.0,
            has_friction_needed: 0,
            ..r
        };
        assert_eq!(ResultFields::from(&none).friction_needed, None);

        let reject = |status: StatusCode, index: u32, value: f64| {
            let r = ImpactResultV2 {
                status: status as u32,
                error_index: index,
                error_value: value,
                ..ImpactResultV2::default()
            };
            ResultLine::from_impact_result_v2(4, &r).error.unwrap()
        };
        assert_eq!(
            reject(StatusCode::InvalidOption, 0, 1.5),
            "restitution = 1.5 must be a number in [0, 1]"
        );
        assert_eq!(
            reject(StatusCode::InvalidOption, 1, -1.0),
            "friction = -1.0 must be a finite number >= 0"
        );
        assert_eq!(
            reject(StatusCode::InvalidOption, 2, 7.0),
            "ankle = 7 is not 0 (free) or 1 (locked)"
        );
        assert_eq!(
            reject(StatusCode::InvalidOption, 4, 9.0),
            "leg = 9 is not 0 (full) or 1 (foot-shank)"
        );
        assert_eq!(
            reject(StatusCode::InvalidOption, 5, 3.0),
            "friction_limited = 3 is not 0 (no slip limit) or 1 (friction applies)"
        );
        // Each version's unknown-version message names the version its service expects.
        assert_eq!(
            reject(StatusCode::UnknownVersion, 0, 3.0),
            "version = 3 is not a known message schema version (expected 2)"
        );
        let v1 = ImpactResult {
            status: StatusCode::UnknownVersion as u32,
            error_value: 3.0,
            ..ImpactResult::default()
        };
        assert_eq!(
            error_message(&v1),
            "version = 3 is not a known message schema version (expected 1)"
        );
    }
}
