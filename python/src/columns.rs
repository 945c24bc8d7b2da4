//! Touchdowns in and results out as columns: the layout numpy hands over and gets back.
//!
//! [`Inputs`] reads row `i` of `q` (N x 5), `qdot` (N x 5), the strike index (N) and the
//! model options ([`RowOptions`]: restitution and friction per row), each of which may also
//! hold a single row that every touchdown shares (numpy-style broadcasting of length 1). [`Columns`] holds one column per field of `footstrike eval`'s output line, in the
//! same units, with NaN in the rows that were rejected; the rejected rows' messages are kept
//! apart, by row.

use footstrike_model::{FourReports, ImpactOptions, Touchdown, TouchdownRows};
use footstrike_msgs::json::ResultFields;
use footstrike_msgs::{ModelOptions, SourceId, TouchdownStateV2};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PySlice};

/// The model options of the rows: the joints and the leg shared by all, the restitution and
/// the floor friction per row (one value for all, or N).
#[derive(Debug, Clone, Copy)]
pub struct RowOptions<'a> {
    /// The ankle, knee and leg of every row (its restitution and friction are replaced by
    /// the rows' own).
    pub shared: ModelOptions,
    /// The coefficient of restitution, 1 or N values.
    pub restitution: &'a [f64],
    /// The floor friction, 1 or N values; `None`: the contact never slips (the paper).
    pub friction: Option<&'a [f64]>,
}

/// Touchdowns as borrowed columns, `q` and `qdot` row-major with 5 values a row, and their
/// model options.
#[derive(Debug, Clone, Copy)]
pub struct Inputs<'a> {
    touchdowns: TouchdownRows<'a>,
    options: RowOptions<'a>,
}

/// Row `i` of a column of 1 (shared) or N values.
#[inline]
fn pick(column: &[f64], i: usize) -> f64 {
    column[if column.len() == 1 { 0 } else { i }]
}

impl<'a> Inputs<'a> {
    /// Checks the shapes: each input has either one row or the same number `N` of rows as the
    /// others that have more than one.
    pub fn new(
        q: &'a [f64],
        qdot: &'a [f64],
        strike_index: &'a [f64],
        options: RowOptions<'a>,
    ) -> Result<Self, String> {
        for (name, v) in [("q", q), ("qdot", qdot)] {
            if v.len() % 5 != 0 {
                return Err(format!(
                    "{name} must have 5 columns [x_A, y_A, alpha, beta, gamma], found {} values",
                    v.len()
                ));
            }
        }
        let mut counts = vec![
            ("q", q.len() / 5),
            ("qdot", qdot.len() / 5),
            ("strike_index", strike_index.len()),
            ("restitution", options.restitution.len()),
        ];
        if let Some(f) = options.friction {
            counts.push(("friction", f.len()));
        }
        // numpy's rule: lengths that are not 1 must agree, and give the number of rows (0
        // included: no rows give no results).
        let rows = counts.iter().map(|c| c.1).find(|n| *n != 1).unwrap_or(1);
        if let Some((name, n)) = counts.iter().find(|(_, n)| *n != 1 && *n != rows) {
            let shapes: Vec<String> = counts.iter().map(|(k, n)| format!("{k}: {n}")).collect();
            return Err(format!(
                "{name} has {n} rows, another input {rows}: every input needs the same number \
                 of rows N, or a single row for all ({})",
                shapes.join(", ")
            ));
        }
        let touchdowns =
            TouchdownRows::new(q, qdot, strike_index, rows).map_err(|e| e.to_string())?;
        Ok(Inputs {
            touchdowns,
            options,
        })
    }

    /// The number of touchdowns.
    pub fn rows(&self) -> usize {
        self.touchdowns.len()
    }

    /// The touchdown of row `i`, as `footstrike eval` reads it from an input line.
    #[inline]
    pub fn touchdown(&self, i: usize) -> Touchdown {
        self.touchdowns.touchdown(i)
    }

    /// The touchdowns of rows `start .. start + len`, as the model's batch reads them.
    #[inline]
    pub fn touchdown_rows(&self, start: usize, len: usize) -> TouchdownRows<'a> {
        self.touchdowns.rows(start, len)
    }

    /// The model options of row `i`, as a message or an input line carries them.
    #[inline]
    pub fn options(&self, i: usize) -> ModelOptions {
        ModelOptions {
            restitution: pick(self.options.restitution, i),
            friction: self.options.friction.map(|f| pick(f, i)),
            ..self.options.shared
        }
    }

    /// The model's options of row `i`.
    #[inline]
    pub fn impact_options(&self, i: usize) -> ImpactOptions {
        ImpactOptions::from(self.options(i))
    }

    /// The model's options of every row, when all rows have the same (the restitution and
    /// the friction given once, not per row).
    pub fn shared_impact_options(&self) -> Option<ImpactOptions> {
        let one = |v: &[f64]| v.len() == 1;
        (one(self.options.restitution) && self.options.friction.is_none_or(one))
            .then(|| self.impact_options(0))
    }

    /// The touchdown of row `i` as the version-2 message `footstrike send` builds for an
    /// input line (default body, sequence = row, the row's options).
    pub fn state(&self, i: usize) -> TouchdownStateV2 {
        let t = self.touchdown(i);
        TouchdownStateV2::new(
            SourceId::default(),
            i as u64,
            t.strike_index,
            t.q.into(),
            t.qdot.into(),
        )
        .with_options(self.options(i))
    }
}

/// The numeric result columns: name, values per row.
const WIDTHS: [(&str, usize); 11] = [
    ("qdot_plus", 5),
    ("kinetic_energy", 1),
    ("kinetic_energy_after", 1),
    ("cmske", 1),
    ("cmske_ratio", 1),
    ("effective_mass", 1),
    ("critical_friction", 1),
    ("impulse", 2),
    ("friction_needed", 1),
    ("joint_impulse", 2),
    ("slip_velocity", 1),
];

/// Numbers a row, over all columns of [`WIDTHS`].
const ROW_WIDTH: usize = {
    let mut sum = 0;
    let mut c = 0;
    while c < WIDTHS.len() {
        sum += WIDTHS[c].1;
        c += 1;
    }
    sum
};

/// Code points of a row's status: numpy's `U5`, the length of `"error"`.
pub const STATUS_WIDTH: usize = 5;

/// `"ok"` as a `U5` element (UCS-4, padded with NUL).
const OK: [u32; STATUS_WIDTH] = ['o' as u32, 'k' as u32, 0, 0, 0];

/// `"error"` as a `U5` element.
const ERROR: [u32; STATUS_WIDTH] = ['e' as u32, 'r' as u32, 'r' as u32, 'o' as u32, 'r' as u32];

/// One column per result field of `footstrike eval`'s output line, `rows` rows, in the same
/// units; a rejected row has NaN in its numeric fields and its message kept apart. A row the
/// model evaluated whose `friction_needed` is `null` in `eval`'s line (the sticking impulse
/// does not press the foot on the ground) has NaN there. Every row is to be set once, with a
/// result ([`Rows::set`]) or without one ([`Rows::set_missing`]); until then its fields are
/// zero.
#[derive(Debug, Clone, PartialEq)]
pub struct Columns {
    rows: usize,
    /// The columns of [`WIDTHS`], in its order.
    numbers: [Vec<f64>; 11],
    slid: Vec<bool>,
    /// [`STATUS_WIDTH`] code points a row, [`OK`] or [`ERROR`].
    status: Vec<u32>,
    /// `(row, message)` of every row that has no result, in row order.
    errors: Vec<(usize, String)>,
}

impl Columns {
    /// `rows` rows, all fields zero. The zeroed allocation (calloc) leaves its pages
    /// untouched, so the first write to each page, the costly part of filling a large column,
    /// happens where the rows are set, on as many threads as set them.
    pub fn new(rows: usize) -> Self {
        Columns {
            rows,
            numbers: WIDTHS.map(|(_, k)| vec![0.0; rows * k]),
            slid: vec![false; rows],
            status: vec![0; rows * STATUS_WIDTH],
            errors: Vec::new(),
        }
    }

    /// All rows, writable, as one [`Rows`] starting at row 0.
    pub fn rows_mut(&mut self) -> Rows<'_> {
        let [a, b, c, d, e, f, g, h, i, j, k] = &mut self.numbers;
        Rows {
            start: 0,
            numbers: [a, b, c, d, e, f, g, h, i, j, k].map(|v| v.as_mut_slice()),
            slid: &mut self.slid,
            status: &mut self.status,
        }
    }

    /// Row `i` has no result: NaN in its fields, and `message` says why.
    pub fn push_error(&mut self, i: usize, message: String) {
        self.rows_mut().set_missing(i);
        self.errors.push((i, message));
    }

    /// Appends the messages of rejected rows (from [`Rows::set`]), keeping row order.
    pub fn extend_errors(&mut self, errors: impl IntoIterator<Item = (usize, String)>) {
        self.errors.extend(errors);
        if self.errors.windows(2).any(|w| w[0].0 > w[1].0) {
            self.errors.sort_by_key(|e| e.0);
        }
    }

    /// Sets row `i` from a result, or records its message when it was rejected.
    pub fn set(&mut self, i: usize, outcome: Result<ResultFields, String>) {
        match outcome {
            Ok(fields) => self.rows_mut().set(i, &fields),
            Err(message) => self.push_error(i, message),
        }
    }

    /// The columns as a dict of numpy arrays (`qdot_plus` N x 5, `impulse` and
    /// `joint_impulse` N x 2, the others N), plus `status` (`uint32`, [`STATUS_WIDTH`] N code
    /// points, a `U5` array of `"ok"` and `"error"` as a view) and `errors`
    /// (`{row: message}`), for the Python side to shape.
    pub fn into_py<'py>(self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let n = self.rows;
        for ((name, k), values) in WIDTHS.into_iter().zip(self.numbers) {
            if k == 1 {
                d.set_item(name, PyArray1::from_vec(py, values))?;
            } else {
                let m = Array2::from_shape_vec((n, k), values)
                    .expect("a column has rows x width values");
                d.set_item(name, m.into_pyarray(py))?;
            }
        }
        finish_dict(
            &d,
            n,
            PyArray1::from_vec(py, self.slid),
            PyArray1::from_vec(py, self.status),
            self.errors,
        )?;
        Ok(d)
    }
}

/// Adds the row count, `slid`, `status` and the messages of the rejected rows to a dict of
/// result columns.
fn finish_dict<'py>(
    d: &Bound<'py, PyDict>,
    rows: usize,
    slid: Bound<'py, PyArray1<bool>>,
    status: Bound<'py, PyArray1<u32>>,
    messages: Vec<(usize, String)>,
) -> PyResult<()> {
    let py = d.py();
    d.set_item("rows", rows)?;
    d.set_item("slid", slid)?;
    d.set_item("status", status)?;
    let errors = PyDict::new(py);
    for (i, message) in messages {
        errors.set_item(i, message)?;
    }
    d.set_item("errors", errors)?;
    Ok(())
}

/// The result columns in memory numpy allocated: every numeric column a view of one
/// `float64` buffer, back to back in the order of [`WIDTHS`], the status code points in a
/// buffer of their own, and the `slid` column.
///
/// One large buffer from numpy's allocator gets transparent huge pages where the kernel
/// offers them (numpy advises them for arrays of 4 MiB and more), so first writing the
/// output (17 values a row, 13.6 MB for 100 000 rows) takes a few page faults instead of one
/// per 4 KiB; with a column per allocation, faulting the fresh pages in took about as long as
/// evaluating the rows. The numbers and the status are not initialised: [`Rows`] writes every
/// value of every row it sets (zeroing 13.6 MB on the calling thread, where the allocator
/// hands back memory it had, took longer than writing the results on two cores), and every
/// row is set before the columns reach Python. `slid` starts `false` (0.1 MB).
pub struct NumpyColumns<'py> {
    rows: usize,
    numbers: Bound<'py, PyArray1<f64>>,
    slid: Bound<'py, PyArray1<bool>>,
    status: Bound<'py, PyArray1<u32>>,
}

impl<'py> NumpyColumns<'py> {
    /// `rows` rows, their numbers and status not yet written.
    pub fn new(py: Python<'py>, rows: usize) -> Self {
        // SAFETY: f64 and u32 are plain values; every element is written (by `Rows`) before
        // the arrays are handed to Python (`into_py`), and none is read before.
        let (numbers, status) = unsafe {
            (
                PyArray1::new(py, rows * ROW_WIDTH, false),
                PyArray1::new(py, rows * STATUS_WIDTH, false),
            )
        };
        NumpyColumns {
            rows,
            numbers,
            slid: PyArray1::zeros(py, rows, false),
            status,
        }
    }

    /// [`NumpyColumns::new`] with every number `number` and every status code point `code`
    /// instead of uninitialised: a value still there once the rows are set is one no row wrote.
    pub fn filled(py: Python<'py>, rows: usize, number: f64, code: u32) -> Self {
        NumpyColumns {
            rows,
            numbers: PyArray1::from_vec(py, vec![number; rows * ROW_WIDTH]),
            slid: PyArray1::zeros(py, rows, false),
            status: PyArray1::from_vec(py, vec![code; rows * STATUS_WIDTH]),
        }
    }

    /// All rows, writable, as one [`Rows`] starting at row 0.
    pub fn rows_mut(&mut self) -> PyResult<Rows<'_>> {
        let not_contiguous = |e| pyo3::exceptions::PyRuntimeError::new_err(format!("{e}"));
        // SAFETY: the three arrays were created by `new` or `filled` and have not been handed to Python
        // yet: no other reference to their data exists while the returned `Rows` (which
        // borrows `self` mutably) lives.
        let (numbers, slid, status) = unsafe {
            (
                self.numbers.as_slice_mut().map_err(not_contiguous)?,
                self.slid.as_slice_mut().map_err(not_contiguous)?,
                self.status.as_slice_mut().map_err(not_contiguous)?,
            )
        };
        let mut columns: [&mut [f64]; 11] = Default::default();
        let mut rest = numbers;
        for (c, (_, k)) in WIDTHS.into_iter().enumerate() {
            let (head, tail) = std::mem::take(&mut rest).split_at_mut(self.rows * k);
            columns[c] = head;
            rest = tail;
        }
        Ok(Rows {
            start: 0,
            numbers: columns,
            slid,
            status,
        })
    }

    /// The columns as [`Columns::into_py`] gives them, the numeric ones views of the one
    /// buffer; `errors` are the rejected rows' messages, in row order.
    pub fn into_py(self, errors: Vec<(usize, String)>) -> PyResult<Bound<'py, PyDict>> {
        let py = self.numbers.py();
        let d = PyDict::new(py);
        let n = self.rows;
        let mut start = 0;
        for (name, k) in WIDTHS {
            let end = start + n * k;
            let view = self
                .numbers
                .get_item(PySlice::new(py, start as isize, end as isize, 1))?;
            if k == 1 {
                d.set_item(name, view)?;
            } else {
                d.set_item(name, view.call_method1("reshape", ((n, k),))?)?;
            }
            start = end;
        }
        finish_dict(&d, n, self.slid, self.status, errors)?;
        Ok(d)
    }
}

/// A writable run of consecutive rows of [`Columns`], from row `start` on; split into disjoint
/// runs to fill them on several threads.
#[derive(Debug)]
pub struct Rows<'a> {
    start: usize,
    numbers: [&'a mut [f64]; 11],
    slid: &'a mut [bool],
    /// [`STATUS_WIDTH`] code points a row.
    status: &'a mut [u32],
}

impl<'a> Rows<'a> {
    /// The first row (of the whole [`Columns`]) of this run.
    pub fn start(&self) -> usize {
        self.start
    }

    /// The number of rows of this run.
    pub fn len(&self) -> usize {
        self.slid.len()
    }

    /// The first `at` rows and the rest.
    pub fn split_at(self, at: usize) -> (Rows<'a>, Rows<'a>) {
        let mut head: [&'a mut [f64]; 11] = Default::default();
        let mut tail: [&'a mut [f64]; 11] = Default::default();
        for (c, column) in self.numbers.into_iter().enumerate() {
            let (h, t) = column.split_at_mut(at * WIDTHS[c].1);
            head[c] = h;
            tail[c] = t;
        }
        let (slid0, slid1) = self.slid.split_at_mut(at);
        let (status0, status1) = self.status.split_at_mut(at * STATUS_WIDTH);
        (
            Rows {
                start: self.start,
                numbers: head,
                slid: slid0,
                status: status0,
            },
            Rows {
                start: self.start + at,
                numbers: tail,
                slid: slid1,
                status: status1,
            },
        )
    }

    /// Runs of at most `size` rows covering this one, in order.
    pub fn chunks(self, size: usize) -> Vec<Rows<'a>> {
        let size = size.max(1);
        let mut out = Vec::with_capacity(self.len().div_ceil(size));
        let mut rest = self;
        while rest.len() > size {
            let (head, tail) = rest.split_at(size);
            out.push(head);
            rest = tail;
        }
        out.push(rest);
        out
    }

    /// Sets row `i` (of the whole [`Columns`]), not set before, from the fields of an
    /// evaluated result, the fields of `footstrike eval`'s `"ok"` line.
    #[inline(always)]
    pub fn set(&mut self, i: usize, r: &ResultFields) {
        let k = i - self.start;
        let [qp, t, tp, tc, ratio, me, mu, imp, need, joint, slip] = &mut self.numbers;
        qp[k * 5..k * 5 + 5].copy_from_slice(&r.qdot_plus);
        t[k] = r.kinetic_energy;
        tp[k] = r.kinetic_energy_after;
        tc[k] = r.cmske;
        ratio[k] = r.cmske_ratio;
        me[k] = r.effective_mass;
        mu[k] = r.critical_friction;
        imp[k * 2..k * 2 + 2].copy_from_slice(&r.impulse);
        need[k] = r.friction_needed.unwrap_or(f64::NAN);
        joint[k * 2..k * 2 + 2].copy_from_slice(&r.joint_impulse);
        slip[k] = r.slip_velocity;
        self.slid[k] = r.slid;
        self.set_status(k, 1, &OK);
    }

    /// Sets rows `i..i + 4` (of the whole [`Columns`]), not set before, from four results
    /// that came from the lanes together: the fields [`Rows::set`] writes for each, one store
    /// of four per column (the four stuck: their variants' columns are zero, none slid).
    #[inline(always)]
    pub fn set_four(&mut self, i: usize, f: &FourReports) {
        let k = i - self.start;
        let [qp, t, tp, tc, ratio, me, mu, imp, need, joint, slip] = &mut self.numbers;
        let qp = &mut qp[k * 5..k * 5 + 20];
        for l in 0..4 {
            for (j, column) in f.qdot_plus.iter().enumerate() {
                qp[l * 5 + j] = column[l];
            }
        }
        t[k..k + 4].copy_from_slice(&f.kinetic_energy);
        tp[k..k + 4].copy_from_slice(&f.kinetic_energy_after);
        tc[k..k + 4].copy_from_slice(&f.cmske);
        ratio[k..k + 4].copy_from_slice(&f.cmske_ratio);
        me[k..k + 4].copy_from_slice(&f.effective_mass);
        mu[k..k + 4].copy_from_slice(&f.critical_friction);
        let imp = &mut imp[k * 2..k * 2 + 8];
        for l in 0..4 {
            imp[l * 2] = f.impulse[0][l];
            imp[l * 2 + 1] = f.impulse[1][l];
        }
        need[k..k + 4].copy_from_slice(&f.friction_needed);
        joint[k * 2..k * 2 + 8].fill(0.0);
        slip[k..k + 4].fill(0.0);
        self.slid[k..k + 4].fill(false);
        self.set_status(k, 4, &OK);
    }

    /// Row `i` has no result: NaN in every numeric field, not ok, not slid.
    pub fn set_missing(&mut self, i: usize) {
        let k = i - self.start;
        for (c, column) in self.numbers.iter_mut().enumerate() {
            let w = WIDTHS[c].1;
            column[k * w..k * w + w].fill(f64::NAN);
        }
        self.slid[k] = false;
        self.set_status(k, 1, &ERROR);
    }

    /// The status of the `count` rows from `k` (of this run) on: `code` each.
    #[inline(always)]
    fn set_status(&mut self, k: usize, count: usize, code: &[u32; STATUS_WIDTH]) {
        let rows = &mut self.status[k * STATUS_WIDTH..(k + count) * STATUS_WIDTH];
        for status in rows.chunks_exact_mut(STATUS_WIDTH) {
            status.copy_from_slice(code);
        }
    }
}
