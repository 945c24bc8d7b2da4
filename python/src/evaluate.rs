//! `evaluate`: the impact model over N touchdowns, on all cores, without the GIL.

use footstrike::evaluation::{error_message, result_fields};
use footstrike_model::{
    Body, Handed, TouchdownError, VariantReport, evaluate_rows_with, evaluate_with,
};
use footstrike_msgs::{JointSetting, LegSetting, ModelOptions};
use numpy::{PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;

use crate::body::PyBody;
use crate::columns::{Inputs, NumpyColumns, RowOptions, Rows};

/// Rows per task of the parallel loop. Fewer than two tasks' worth run on the calling thread:
/// one evaluation takes about 0.1 us, so a task of 4096 rows (about 0.4 ms) outweighs handing
/// it to another thread many times over.
const CHUNK: usize = 4096;

/// Every row of `inputs` through [`evaluate_with`] with `body` and the row's options: the
/// call `footstrike eval` makes for an input line, its report formatted by the same
/// [`result_fields`] and its rejection worded by the same [`error_message`], so each row's
/// numbers and error text are those of `eval`'s output line. Fills `rows` (all of them unset
/// so far) and returns the rejected rows' messages in row order.
pub fn evaluate_rows(rows: Rows<'_>, inputs: &Inputs<'_>, body: &Body) -> Vec<(usize, String)> {
    let mut errors: Vec<(usize, String)> = if rows.len() < 2 * CHUNK {
        let mut rows = rows;
        fill(&mut rows, inputs, body)
    } else {
        rows.chunks(CHUNK)
            .into_par_iter()
            .flat_map_iter(|mut rows| fill(&mut rows, inputs, body))
            .collect()
    };
    if errors.windows(2).any(|w| w[0].0 > w[1].0) {
        errors.sort_by_key(|e| e.0);
    }
    errors
}

/// Evaluates the rows of one run; returns the messages of the rejected ones. Rows that share
/// their options go through [`evaluate_rows_with`] (eight touchdowns at a time in AVX-512
/// lanes, or four in AVX2 lanes, read straight from the input arrays; the same bits as
/// [`evaluate_with`] for each, written four rows at a time where all four stuck), rows with
/// options of their own through [`evaluate_with`].
fn fill(rows: &mut Rows<'_>, inputs: &Inputs<'_>, body: &Body) -> Vec<(usize, String)> {
    let mut errors = Vec::new();
    let (start, len) = (rows.start(), rows.len());
    match inputs.shared_impact_options() {
        Some(options) => evaluate_rows_with(
            body,
            &options,
            &inputs.touchdown_rows(start, len),
            #[inline(always)]
            |k, handed| match handed {
                Handed::Four(four) => rows.set_four(start + k, four),
                Handed::One(outcome) => put(rows, &mut errors, start + k, outcome),
            },
        ),
        None => {
            for i in start..start + len {
                let outcome = evaluate_with(body, &inputs.touchdown(i), &inputs.impact_options(i));
                put(rows, &mut errors, i, outcome);
            }
        }
    }
    errors
}

/// Row `i` from its outcome: its fields, or NaN and its message in `errors`. Inlined into the
/// batch's loop, so that only the fields written are computed.
#[inline(always)]
fn put(
    rows: &mut Rows<'_>,
    errors: &mut Vec<(usize, String)>,
    i: usize,
    outcome: Result<VariantReport, TouchdownError>,
) {
    match outcome {
        Ok(report) => rows.set(i, &result_fields(&report)),
        Err(e) => {
            rows.set_missing(i);
            errors.push((i, error_message(&e)));
        }
    }
}

/// The touchdowns of `q`, `qdot` and `strike_index` with the model options `options`, their
/// shapes checked (a `ValueError` naming the input that does not fit).
pub fn inputs<'a>(
    q: &'a PyReadonlyArray2<'_, f64>,
    qdot: &'a PyReadonlyArray2<'_, f64>,
    strike_index: &'a PyReadonlyArray1<'_, f64>,
    options: &'a OptionArgs<'_>,
) -> PyResult<Inputs<'a>> {
    Inputs::new(
        matrix5("q", q)?,
        matrix5("qdot", qdot)?,
        vector("strike_index", strike_index)?,
        options.rows()?,
    )
    .map_err(PyValueError::new_err)
}

/// Checks that a 2-D input has 5 columns and is C-contiguous; returns its values.
pub fn matrix5<'a>(name: &str, a: &'a PyReadonlyArray2<'_, f64>) -> PyResult<&'a [f64]> {
    if a.shape()[1] != 5 {
        return Err(PyValueError::new_err(format!(
            "{name} must have 5 columns [x_A, y_A, alpha, beta, gamma], found shape {:?}",
            a.shape()
        )));
    }
    a.as_slice()
        .map_err(|e| PyValueError::new_err(format!("{name}: {e}")))
}

/// Checks that a 1-D input is contiguous; returns its values.
pub fn vector<'a>(name: &str, a: &'a PyReadonlyArray1<'_, f64>) -> PyResult<&'a [f64]> {
    a.as_slice()
        .map_err(|e| PyValueError::new_err(format!("{name}: {e}")))
}

/// The model options as the Python side passes them: the joints' and the leg's names (as
/// `footstrike eval` spells them), the restitution (1 or N values) and the floor friction
/// (1 or N values, or `None`: the contact never slips). A name that is not a setting is a
/// `ValueError` naming the valid ones; the numbers are the model's to check, row by row, as
/// for an `eval` input line.
pub struct OptionArgs<'py> {
    /// `"free"` or `"locked"`.
    pub ankle: String,
    /// `"free"` or `"locked"`.
    pub knee: String,
    /// `"full"` or `"foot-shank"`.
    pub leg: String,
    /// Coefficient of restitution per row.
    pub restitution: PyReadonlyArray1<'py, f64>,
    /// Floor friction per row.
    pub friction: Option<PyReadonlyArray1<'py, f64>>,
}

impl<'py> OptionArgs<'py> {
    /// The options of the rows, borrowing the arrays.
    pub fn rows(&self) -> PyResult<RowOptions<'_>> {
        let joint = |name: &str, value: &str| {
            JointSetting::from_name(value).ok_or_else(|| {
                PyValueError::new_err(format!(
                    "{name} must be \"free\" or \"locked\", found {value:?}"
                ))
            })
        };
        let leg = LegSetting::from_name(&self.leg).ok_or_else(|| {
            PyValueError::new_err(format!(
                "leg must be \"full\" or \"foot-shank\", found {:?}",
                self.leg
            ))
        })?;
        Ok(RowOptions {
            shared: ModelOptions {
                ankle: joint("ankle", &self.ankle)?,
                knee: joint("knee", &self.knee)?,
                leg,
                ..ModelOptions::PAPER
            },
            restitution: vector("restitution", &self.restitution)?,
            friction: self
                .friction
                .as_ref()
                .map(|f| vector("friction", f))
                .transpose()?,
        })
    }
}

/// The native `evaluate`: `q`, `qdot` (N x 5 or 1 x 5, float64, C-contiguous), the strike
/// index (N or 1) and the model options to raw result columns (see [`NumpyColumns::into_py`]);
/// `footstrike.evaluate` shapes them. The GIL is released while the rows are evaluated.
///
/// `fill` (`(number, code point)`, for the tests) starts the result buffers with those values
/// instead of uninitialised, so that a value no row wrote shows.
#[pyfunction]
#[pyo3(signature = (q, qdot, strike_index, body, ankle, knee, leg, restitution, friction, fill=None))]
#[allow(clippy::too_many_arguments)] // the Python signature, one argument per model option
pub fn evaluate<'py>(
    py: Python<'py>,
    q: PyReadonlyArray2<'py, f64>,
    qdot: PyReadonlyArray2<'py, f64>,
    strike_index: PyReadonlyArray1<'py, f64>,
    body: Option<PyRef<'py, PyBody>>,
    ankle: String,
    knee: String,
    leg: String,
    restitution: PyReadonlyArray1<'py, f64>,
    friction: Option<PyReadonlyArray1<'py, f64>>,
    fill: Option<(f64, u32)>,
) -> PyResult<Bound<'py, PyDict>> {
    let body = body.map_or_else(Body::table_1, |b| b.body);
    let options = OptionArgs {
        ankle,
        knee,
        leg,
        restitution,
        friction,
    };
    let inputs = inputs(&q, &qdot, &strike_index, &options)?;
    let mut columns = match fill {
        None => NumpyColumns::new(py, inputs.rows()),
        Some((number, code)) => NumpyColumns::filled(py, inputs.rows(), number, code),
    };
    let rows = columns.rows_mut()?;
    let errors = py.detach(|| evaluate_rows(rows, &inputs, &body));
    columns.into_py(errors)
}
