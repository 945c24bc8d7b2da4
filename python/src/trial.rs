//! `read_trial`: a trial manifest's touchdowns, evaluated locally, as the replay reports them.

use std::path::PathBuf;

use footstrike::evaluation::impact_result_v2;
use footstrike_model::Body;
use footstrike_msgs::{ModelOptions, TouchdownStateV2};
use footstrike_replay::plan::from_trial;
use footstrike_replay::replay::Outcome;
use footstrike_replay::report::json_line;
use footstrike_replay::scaling::scaled_body;
use footstrike_replay::trial::Trial;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use serde_json::Value;

use crate::body::PyBody;
use crate::errors::raise;

/// Loads the trial at `manifest_path`, detects its touchdowns and turns each into its state
/// exactly as `footstrike-replay` does (`plan::from_trial`), evaluates every state with `body`
/// (default: the subject's body scaled to the manifest's mass and height, the body the replay
/// registers with the daemon) through the daemon's own path to the model, and returns
/// `(trial name, [one dict per touchdown])`. Each dict is the replay's JSON line for that
/// touchdown (`report::json_line`), parsed: the same keys and the same numbers as
/// `footstrike-replay TRIAL --json` prints.
#[pyfunction]
#[pyo3(signature = (manifest_path, body=None))]
pub fn read_trial<'py>(
    py: Python<'py>,
    manifest_path: PathBuf,
    body: Option<PyRef<'py, PyBody>>,
) -> PyResult<(String, Bound<'py, PyList>)> {
    let body = body.map(|b| b.body);
    let (name, lines) = py
        .detach(|| -> Result<(String, Vec<String>), String> {
            let trial = Trial::load(&manifest_path).map_err(|e| e.to_string())?;
            let subject = &trial.manifest.manifest.subject;
            let body = match body {
                Some(b) => b,
                None => scaled_body(subject.mass_kg, subject.height_m)
                    .and_then(Body::new)
                    .map_err(|e| format!("the subject's body: {e}"))?,
            };
            // As the replay sends them: version 2, with the manifest's model options.
            let model = trial.manifest.manifest.model.over(ModelOptions::PAPER);
            let lines = from_trial(&trial)
                .iter()
                .map(|item| {
                    let outcome = match &item.state {
                        Ok(state) => {
                            let state = TouchdownStateV2::from(*state).with_options(model);
                            Outcome::Result(impact_result_v2(&state, Some(&body), 0))
                        }
                        Err(why) => Outcome::Error(why.clone()),
                    };
                    json_line(item, &outcome)
                })
                .collect();
            Ok((trial.manifest.manifest.name.clone(), lines))
        })
        .map_err(|message| raise(py, "TrialError", message, &[]))?;
    let list = PyList::empty(py);
    for line in lines {
        let value: Value = serde_json::from_str(&line).map_err(|e| {
            raise(
                py,
                "TrialError",
                format!("the replay's JSON line does not parse: {e}"),
                &[],
            )
        })?;
        list.append(to_python(py, &value)?)?;
    }
    Ok((name, list))
}

/// A JSON value as the Python object `json.loads` makes of its text: `null` None, numbers
/// `int` (integers) or `float`, arrays lists, objects dicts.
pub fn to_python<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => b.into_pyobject(py)?.to_owned().into_any(),
        Value::Number(n) => {
            if let Some(u) = n.as_u64() {
                u.into_pyobject(py)?.into_any()
            } else if let Some(i) = n.as_i64() {
                i.into_pyobject(py)?.into_any()
            } else {
                n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any()
            }
        }
        Value::String(s) => s.into_pyobject(py)?.into_any(),
        Value::Array(items) => {
            let list = PyList::empty(py);
            for item in items {
                list.append(to_python(py, item)?)?;
            }
            list.into_any()
        }
        Value::Object(map) => {
            let dict = PyDict::new(py);
            for (k, item) in map {
                dict.set_item(k, to_python(py, item)?)?;
            }
            dict.into_any()
        }
    })
}
