//! Many touchdowns at once: [`evaluate_each`] and [`evaluate_many`], bit for bit what
//! [`evaluate`] gives for each touchdown, and [`evaluate_each_with`] and [`evaluate_many_with`],
//! bit for bit what [`evaluate_with`] gives with the same options. [`evaluate_fours_with`]
//! gives [`evaluate_each_with`]'s results to callers that fill columns: a chunk of four
//! touchdowns that all ran in the lanes and all stuck comes field by field ([`FourReports`]),
//! so that each column takes one store of four values. [`evaluate_rows_with`] does the same
//! for touchdowns laid out as rows of flat arrays ([`TouchdownRows`], numpy's layout), whose
//! lanes it reads from the arrays themselves.
//!
//! The lanes compute the paper's model (eq. 2-13). The variants that [`evaluate_with`]
//! computes from the paper's report (free joints, full leg, `e = 0`, any floor friction) take
//! it from the lanes and finish each touchdown as [`evaluate_with`] does (a touchdown that
//! slides goes through the general map on its own); the other variants (locked joints,
//! restitution, the foot-shank leg) are evaluated by [`evaluate_with`] one touchdown at a time.
//! `cargo bench -p footstrike-model --bench batch` measures the time per touchdown of both.
//!
//! ## What holds
//!
//! For every touchdown `i`, the result handed over is `evaluate(body, &touchdown(i))`
//! exactly: every `f64` of the [`ImpactReport`] bit for bit (signs of zeros included), and for
//! a rejected touchdown the same [`TouchdownError`]; for [`evaluate_fours_with`], every field
//! of every lane of a [`FourReports`] is that touchdown's field of [`evaluate_with`]'s report.
//! `model/tests/model/batch.rs` checks this on hundreds of thousands of random touchdowns of
//! random bodies (the model's range and far beyond it, heel and toe strikes), every error
//! kind (NaN and infinite inputs, strike indices outside `[0, 1]`, zero and overflowing
//! velocities) mixed into the chunks, and every batch length from 0 to 9, on each code path
//! the CPU has ([`CodePath`]: eight AVX-512 lanes, four AVX2 lanes, four portable lanes); and
//! the variants' reports against [`evaluate_with`]'s, for options of both kinds and invalid
//! ones. On a CPU without AVX-512F, [`CodePath::Detected`] is the AVX2 path, so the eight
//! lanes are tested only where the CPU has them.
//!
//! ## How
//!
//! The touchdowns go through in chunks of four or eight, one `f64` lane each: the three
//! `sin_cos` of each touchdown in lanes ([`crate::trig`]'s lane form: the operations of the
//! scalar `sin_cos` that [`evaluate`] calls), then eq. (2), (4) and the contact-point elimination
//! of [`crate::impact`] (one `L D L^T` solve of `M_ff`, the Schur complement `S = A^-1`,
//! `Phi^+`, `P_c`), then `T`, `g = Phi qdot-`, `Lambda = -S g`,
//! `qdot+ = qdot- - Phi^+ g`, `T_c`, `T+`, `M_e = Phi^T S Phi` and `mu_c` (eq. 6-13), each
//! lane with the very operations, in the very order, that
//! [`ImpactMap::new`](crate::ImpactMap::new) and [`evaluate`] perform on `f64` (including
//! nalgebra's order of summation in its matrix products, and its products with the structural
//! zeros of `Phi` and `M`, which decide the signs of zeros).
//! Every check of the scalar path (the touchdown's validation, the pivots of `M_ff`, `S`, `T`
//! finite and nonzero, the result finite) is a per-lane test; a lane that fails any of them,
//! or whose `T+` is zero or NaN (where `f64::max` decides the sign of a zero), is handed to
//! [`evaluate`] instead, so its error, or its result, is the scalar one by definition. The
//! touchdowns after the last whole chunk go to [`evaluate`] as well.
//!
//! On x86-64 the chunks are of eight lanes in AVX-512 registers when the CPU has AVX-512F
//! (`F64x8` of `model/src/lanes/eight.rs`, one AVX-512F instruction per operation), else of
//! four lanes in AVX registers when it has AVX2 (`F64x4Avx` of `model/src/lanes/avx2.rs`),
//! else of four lanes in SSE2 pairs (checked once per call). All three have the same IEEE 754
//! operations, only of different widths, and no fused multiply-add is involved.
//! [`evaluate_fours_with`] hands an eight-lane chunk over as two fours. Like [`evaluate`],
//! nothing is allocated.

use nalgebra::{Matrix5, Vector2, Vector5};

use crate::body::Body;
use crate::contact::{NORMAL, TANGENTIAL};
use crate::error::TouchdownError;
use crate::general::{VariantReport, evaluate_with, starts_from_the_paper, with_paper_report};
use crate::impact::{ImpactReport, Touchdown, evaluate};
use crate::lanes::{F64x4, LaneMask, Lanes};
#[cfg(target_arch = "x86_64")]
use crate::lanes::{F64x4Avx, F64x8};
use crate::mass_matrix::Coefficients;
use crate::options::ImpactOptions;
use crate::trig::sin_cos_lanes;

/// Evaluates touchdowns `0..n` of the paper's model: `result(i, evaluate(body,
/// &touchdown(i)))` for every `i`, computed four or eight at a time.
///
/// `touchdown` is called once for each `i`, in increasing order, and so is `result`;
/// `touchdown(i)` comes before `result(i, ..)`, at most eight indices ahead. The callbacks let
/// a caller read its inputs from and write its outputs to wherever they live (columns of an
/// array, say) without an intermediate buffer.
///
/// ```
/// use footstrike_model::{Body, Touchdown, evaluate, evaluate_each};
/// let body = Body::table_1();
/// let tds: Vec<Touchdown> = (0..10)
///     .map(|i| Touchdown::new([0.0, 0.0, 0.1, 0.2, 0.3], [4.0, -1.0, 0.0, 0.0, 0.0], i as f64 / 9.0))
///     .collect();
/// let mut ratios = vec![0.0; tds.len()];
/// evaluate_each(&body, tds.len(), |i| tds[i], |i, r| ratios[i] = r.unwrap().cmske_ratio);
/// assert_eq!(ratios[3], evaluate(&body, &tds[3]).unwrap().cmske_ratio);
/// ```
#[inline]
pub fn evaluate_each<T, R>(body: &Body, n: usize, touchdown: T, result: R)
where
    T: FnMut(usize) -> Touchdown,
    R: FnMut(usize, Result<ImpactReport, TouchdownError>),
{
    evaluate_each_via(CodePath::Detected, body, n, touchdown, result);
}

/// Evaluates touchdowns `0..n` with a variant of the model: `result(i, evaluate_with(body,
/// &touchdown(i), options))` for every `i`, bit for bit, with the callbacks called as by
/// [`evaluate_each`].
///
/// Which options run in the lanes: those for which [`evaluate_with`] starts from the paper's
/// report, that is free ankle and knee, [`LegModel::Full`](crate::LegModel::Full) and
/// `restitution == 0.0`, with any `friction` (a touchdown whose friction need exceeds the
/// floor's coefficient then slides, computed on its own by the general map, as
/// [`evaluate_with`] does). Every other variant (locked joints, restitution, the foot-shank
/// leg), and options that fail [`ImpactOptions::validate`], go through [`evaluate_with`] one
/// touchdown at a time: the same results, at the scalar speed.
#[inline]
pub fn evaluate_each_with<T, R>(
    body: &Body,
    options: &ImpactOptions,
    n: usize,
    touchdown: T,
    result: R,
) where
    T: FnMut(usize) -> Touchdown,
    R: FnMut(usize, Result<VariantReport, TouchdownError>),
{
    evaluate_each_with_via(CodePath::Detected, body, options, n, touchdown, result);
}

/// Which code the chunks run ([`evaluate_each_via`]).
#[doc(hidden)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CodePath {
    /// Eight AVX-512 lanes where the CPU has AVX-512F, else four AVX2 lanes where it has
    /// AVX2, else the portable code: as [`evaluate_each`] does.
    Detected,
    /// Four AVX2 lanes where the CPU has AVX2 (even if it has AVX-512F), else the portable
    /// code.
    Avx2,
    /// The portable code (SSE2 on x86-64), whatever the CPU has.
    Portable,
}

/// [`evaluate_each`] on a chosen code path; returns how many touchdowns the lanes gave
/// (the others went to [`evaluate`] on their own). For the tests, which compare both paths
/// with [`evaluate`] and check that the lanes do the work.
#[doc(hidden)]
#[inline]
pub fn evaluate_each_via<T, R>(
    path: CodePath,
    body: &Body,
    n: usize,
    mut touchdown: T,
    mut result: R,
) -> usize
where
    T: FnMut(usize) -> Touchdown,
    R: FnMut(usize, Result<ImpactReport, TouchdownError>),
{
    run(
        path,
        body,
        n,
        &mut touchdown,
        #[inline(always)]
        |i, _: &Touchdown, r| result(i, r),
    )
}

/// [`evaluate_each_with`] on a chosen code path; returns how many reports came from the
/// lanes (0 for the options that do not run in them). For the tests.
#[doc(hidden)]
#[inline]
pub fn evaluate_each_with_via<T, R>(
    path: CodePath,
    body: &Body,
    options: &ImpactOptions,
    n: usize,
    mut touchdown: T,
    mut result: R,
) -> usize
where
    T: FnMut(usize) -> Touchdown,
    R: FnMut(usize, Result<VariantReport, TouchdownError>),
{
    if !runs_in_lanes(options) {
        for i in 0..n {
            result(i, evaluate_with(body, &touchdown(i), options));
        }
        return 0;
    }
    // evaluate_with: options.validate() (passed), then evaluate, then with_paper_report.
    run(
        path,
        body,
        n,
        &mut touchdown,
        #[inline(always)]
        |i, td: &Touchdown, r| {
            result(
                i,
                r.and_then(|report| with_paper_report(body, td, options, report)),
            )
        },
    )
}

/// [`evaluate_each`] over a slice: `out[i] = evaluate(body, &touchdowns[i])`.
///
/// # Panics
/// If `out` is not as long as `touchdowns`.
pub fn evaluate_many(
    body: &Body,
    touchdowns: &[Touchdown],
    out: &mut [Result<ImpactReport, TouchdownError>],
) {
    assert_eq!(
        touchdowns.len(),
        out.len(),
        "evaluate_many: one result per touchdown"
    );
    evaluate_each(body, touchdowns.len(), |i| touchdowns[i], |i, r| out[i] = r);
}

/// [`evaluate_each_with`] over a slice: `out[i] = evaluate_with(body, &touchdowns[i],
/// options)`.
///
/// # Panics
/// If `out` is not as long as `touchdowns`.
pub fn evaluate_many_with(
    body: &Body,
    options: &ImpactOptions,
    touchdowns: &[Touchdown],
    out: &mut [Result<VariantReport, TouchdownError>],
) {
    assert_eq!(
        touchdowns.len(),
        out.len(),
        "evaluate_many_with: one result per touchdown"
    );
    evaluate_each_with(
        body,
        options,
        touchdowns.len(),
        |i| touchdowns[i],
        |i, r| out[i] = r,
    );
}

/// Four consecutive touchdowns' results, field by field: lane `l` of every field is
/// touchdown `i + l`'s (see [`Handed::Four`]), bit for bit the field of the [`VariantReport`]
/// that [`evaluate_with`] gives for it. The fields of `footstrike eval`'s output; the matrices
/// `M_e` and `P_c`, and the variants' fields (zero joint impulses, no slip: every touchdown of
/// a [`Handed::Four`] stuck), are left out.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FourReports {
    /// `qdot+` (eq. 7), `[coordinate][lane]`.
    pub qdot_plus: [[f64; 4]; 5],
    /// `T` before the impact, J.
    pub kinetic_energy: [f64; 4],
    /// `T+` after it, J.
    pub kinetic_energy_after: [f64; 4],
    /// `T_c = T - T+`, the CMSKE (eq. 13), J.
    pub cmske: [f64; 4],
    /// `T_c / T`.
    pub cmske_ratio: [f64; 4],
    /// `m_e`, the `y_A` diagonal entry of `M_e = P_c^T M P_c`, kg.
    pub effective_mass: [f64; 4],
    /// `mu_c` (eq. 12).
    pub critical_friction: [f64; 4],
    /// The contact impulse `Lambda = [tangential, normal]`, N s, `[component][lane]`.
    pub impulse: [[f64; 4]; 2],
    /// [`VariantReport::friction_needed`], NaN where it is `None` (`Lambda_n <= 0`).
    pub friction_needed: [f64; 4],
}

/// How [`evaluate_fours_with`] hands touchdowns over.
// Passed by value straight into the caller's (inlined) callback: boxing the large variant
// would allocate once per touchdown.
#[allow(clippy::large_enum_variant)]
#[derive(Debug)]
pub enum Handed<'a> {
    /// Touchdowns `i..i + 4`, each evaluated in the lanes, none rejected and none sliding.
    Four(&'a FourReports),
    /// Touchdown `i` on its own: `evaluate_with(body, &touchdown(i), options)`.
    One(Result<VariantReport, TouchdownError>),
}

/// [`evaluate_each_with`] for callers that fill columns: the same results, bit for bit, but
/// a chunk of four consecutive touchdowns that all ran in the lanes and all stuck comes as
/// one `result(i, Handed::Four(..))`, field by field, which a caller writes with one store per
/// field instead of four; every other touchdown comes as `result(i, Handed::One(outcome))`
/// with [`evaluate_with`]'s outcome.
///
/// `touchdown` is called once for each `i`, in increasing order; `result` covers every `i`
/// once, in increasing order (a [`Handed::Four`] at `i` covers `i..i + 4`). Options that do
/// not run in the lanes (see [`evaluate_each_with`]) give only [`Handed::One`].
///
/// ```
/// use footstrike_model::{Body, Handed, ImpactOptions, Touchdown, evaluate_fours_with, evaluate_with};
/// let body = Body::table_1();
/// let tds: Vec<Touchdown> = (0..10)
///     .map(|i| Touchdown::new([0.0, 0.0, 0.1, 0.2, 0.3], [4.0, -1.0, 0.0, 0.0, 0.0], i as f64 / 9.0))
///     .collect();
/// let options = ImpactOptions::PAPER;
/// let mut ratios = vec![0.0; tds.len()];
/// evaluate_fours_with(&body, &options, tds.len(), |i| tds[i], |i, handed| match handed {
///     Handed::Four(f) => ratios[i..i + 4].copy_from_slice(&f.cmske_ratio),
///     Handed::One(r) => ratios[i] = r.unwrap().report.cmske_ratio,
/// });
/// let want = evaluate_with(&body, &tds[3], &options).unwrap().report.cmske_ratio;
/// assert_eq!(ratios[3], want);
/// ```
#[inline]
pub fn evaluate_fours_with<T, R>(
    body: &Body,
    options: &ImpactOptions,
    n: usize,
    touchdown: T,
    result: R,
) where
    T: FnMut(usize) -> Touchdown,
    R: FnMut(usize, Handed<'_>),
{
    evaluate_fours_with_via(CodePath::Detected, body, options, n, touchdown, result);
}

/// [`evaluate_fours_with`] on a chosen code path; returns how many touchdowns came in
/// [`Handed::Four`]s. For the tests.
#[doc(hidden)]
#[inline]
pub fn evaluate_fours_with_via<T, R>(
    path: CodePath,
    body: &Body,
    options: &ImpactOptions,
    n: usize,
    mut touchdown: T,
    mut result: R,
) -> usize
where
    T: FnMut(usize) -> Touchdown,
    R: FnMut(usize, Handed<'_>),
{
    in_fours(
        path,
        body,
        options,
        n,
        &mut CalledBack(&mut touchdown),
        &mut result,
    )
}

/// [`evaluate_fours_with_via`] from any [`Source`]: the options that do not run in the lanes
/// touchdown by touchdown through [`evaluate_with`], the others through the lanes.
#[inline(always)]
fn in_fours<S, R>(
    path: CodePath,
    body: &Body,
    options: &ImpactOptions,
    n: usize,
    source: &mut S,
    result: &mut R,
) -> usize
where
    S: Source,
    R: FnMut(usize, Handed<'_>),
{
    if !runs_in_lanes(options) {
        for i in 0..n {
            result(
                i,
                Handed::One(evaluate_with(body, &source.touchdown(i), options)),
            );
        }
        return 0;
    }
    let mut handler = InFours {
        body,
        options,
        result,
        fours: 0,
    };
    run_handler(path, body, n, source, &mut handler);
    handler.fours
}

/// Touchdowns laid out as rows of flat arrays, the layout of C-ordered numpy arrays of shape
/// `(N, 5)` and `(N,)`: `q` and `qdot` five values a row (`x_A, y_A, alpha, beta, gamma` and
/// their rates), `strike_index` one. Each holds either one row for every touchdown or a row
/// per touchdown. Row `i` is touchdown `i` ([`TouchdownRows::touchdown`]).
#[derive(Debug, Clone, Copy)]
pub struct TouchdownRows<'a> {
    q: &'a [f64],
    qdot: &'a [f64],
    strike_index: &'a [f64],
    len: usize,
}

/// An input of [`TouchdownRows::new`] that holds neither one row nor one per touchdown.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "{input} holds {values} values: neither one row of {width} nor {rows} rows (one per touchdown)"
)]
pub struct RowsError {
    /// `"q"`, `"qdot"` or `"strike_index"`.
    pub input: &'static str,
    /// How many values it holds.
    pub values: usize,
    /// Values a row: 5, or 1 for the strike index.
    pub width: usize,
    /// The number of touchdowns asked for.
    pub rows: usize,
}

impl<'a> TouchdownRows<'a> {
    /// `len` touchdowns from `q` and `qdot` (5 or `5 len` values each) and `strike_index` (1
    /// or `len` values); an input of one row is every touchdown's.
    pub fn new(
        q: &'a [f64],
        qdot: &'a [f64],
        strike_index: &'a [f64],
        len: usize,
    ) -> Result<Self, RowsError> {
        for (input, v, width) in [
            ("q", q, 5),
            ("qdot", qdot, 5),
            ("strike_index", strike_index, 1),
        ] {
            if v.len() != width && width.checked_mul(len) != Some(v.len()) {
                return Err(RowsError {
                    input,
                    values: v.len(),
                    width,
                    rows: len,
                });
            }
        }
        Ok(TouchdownRows {
            q,
            qdot,
            strike_index,
            len,
        })
    }

    /// The number of touchdowns.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Touchdown `i`: row `i` of each input, or its one row.
    ///
    /// # Panics
    /// If `i >= len`.
    #[inline]
    pub fn touchdown(&self, i: usize) -> Touchdown {
        assert!(i < self.len, "touchdown {i} of {}", self.len);
        #[inline(always)]
        fn row(v: &[f64], i: usize) -> [f64; 5] {
            let k = if v.len() == 5 { 0 } else { 5 * i };
            v[k..k + 5].try_into().expect("five values")
        }
        let s = self.strike_index;
        Touchdown::new(
            row(self.q, i),
            row(self.qdot, i),
            s[if s.len() == 1 { 0 } else { i }],
        )
    }

    /// Touchdowns `start .. start + len` as rows of their own (an input of one row stays
    /// every touchdown's).
    ///
    /// # Panics
    /// If `start + len` exceeds [`TouchdownRows::len`].
    pub fn rows(&self, start: usize, len: usize) -> Self {
        assert!(
            start.checked_add(len).is_some_and(|end| end <= self.len),
            "rows {start}..{start}+{len} of {}",
            self.len
        );
        let part = |v: &'a [f64], width: usize| {
            if v.len() == width {
                v
            } else {
                &v[width * start..width * (start + len)]
            }
        };
        TouchdownRows {
            q: part(self.q, 5),
            qdot: part(self.qdot, 5),
            strike_index: part(self.strike_index, 1),
            len,
        }
    }
}

/// [`evaluate_fours_with`] for touchdowns laid out as rows ([`TouchdownRows`]): the same
/// results handed over the same way, `touchdown(i)` being `rows.touchdown(i)`. The lanes are
/// read straight from the arrays (on AVX2, four rows of `q` or `qdot` in four loads and a
/// transpose), without a [`Touchdown`] per row.
///
/// ```
/// use footstrike_model::{Body, Handed, ImpactOptions, TouchdownRows, evaluate_rows_with, evaluate_with};
/// let body = Body::table_1();
/// let q: Vec<f64> = (0..10).flat_map(|i| [0.0, 0.0, 0.1, 0.2, 0.03 * i as f64]).collect();
/// let qdot = [4.0, -1.0, 0.0, 0.0, 0.0]; // one row: every touchdown's
/// let strike_index = [0.5];
/// let rows = TouchdownRows::new(&q, &qdot, &strike_index, 10).unwrap();
/// let mut ratios = vec![0.0; rows.len()];
/// evaluate_rows_with(&body, &ImpactOptions::PAPER, &rows, |i, handed| match handed {
///     Handed::Four(f) => ratios[i..i + 4].copy_from_slice(&f.cmske_ratio),
///     Handed::One(r) => ratios[i] = r.unwrap().report.cmske_ratio,
/// });
/// let want = evaluate_with(&body, &rows.touchdown(7), &ImpactOptions::PAPER).unwrap();
/// assert_eq!(ratios[7], want.report.cmske_ratio);
/// ```
#[inline]
pub fn evaluate_rows_with<R>(
    body: &Body,
    options: &ImpactOptions,
    rows: &TouchdownRows<'_>,
    result: R,
) where
    R: FnMut(usize, Handed<'_>),
{
    evaluate_rows_with_via(CodePath::Detected, body, options, rows, result);
}

/// [`evaluate_rows_with`] on a chosen code path; returns how many touchdowns came in
/// [`Handed::Four`]s. For the tests.
#[doc(hidden)]
#[inline]
pub fn evaluate_rows_with_via<R>(
    path: CodePath,
    body: &Body,
    options: &ImpactOptions,
    rows: &TouchdownRows<'_>,
    mut result: R,
) -> usize
where
    R: FnMut(usize, Handed<'_>),
{
    in_fours(path, body, options, rows.len(), &mut { *rows }, &mut result)
}

/// The handler of [`evaluate_fours_with`].
struct InFours<'a, R> {
    body: &'a Body,
    options: &'a ImpactOptions,
    result: &'a mut R,
    /// Touchdowns handed over in fours.
    fours: usize,
}

impl<R> Handler for InFours<'_, R>
where
    R: FnMut(usize, Handed<'_>),
{
    const TAKES_QUARTERS: bool = true;

    /// [`with_paper_report`] in lanes: `friction_needed = |Lambda_t / Lambda_n|` where
    /// `Lambda_n > 0`; every lane sticks without a floor friction, and with `mu` where
    /// `Lambda_n > 0` and the need is at most `mu`. A quarter with a lane that fails a check
    /// or slides goes lane by lane.
    #[inline(always)]
    fn quarter<V: Lanes>(&mut self, i: usize, c: &Chunk<V>, q: usize) -> bool {
        let zero = V::splat(0.0);
        let normal = c.impulse[NORMAL];
        let pressed = normal.gt(zero);
        let need = (c.impulse[TANGENTIAL] / normal).abs();
        let sticks = match self.options.friction {
            None => c.ok,
            Some(mu) => c.ok & pressed & need.le(V::splat(mu)),
        };
        if !sticks.quarter_all(q) {
            return false;
        }
        let four = FourReports {
            qdot_plus: c.qdot_plus.map(|v| v.quarter(q)),
            kinetic_energy: c.kinetic_energy.quarter(q),
            kinetic_energy_after: c.kinetic_energy_after.quarter(q),
            cmske: c.cmske.quarter(q),
            cmske_ratio: c.cmske_ratio.quarter(q),
            effective_mass: c.effective_mass_matrix[1][1].quarter(q),
            critical_friction: c.critical_friction.quarter(q),
            impulse: c.impulse.map(|v| v.quarter(q)),
            friction_needed: V::select(pressed, need, V::splat(f64::NAN)).quarter(q),
        };
        (self.result)(i + 4 * q, Handed::Four(&four));
        self.fours += 4;
        true
    }

    #[inline(always)]
    fn one(&mut self, i: usize, td: &Touchdown, outcome: Result<ImpactReport, TouchdownError>) {
        let outcome =
            outcome.and_then(|report| with_paper_report(self.body, td, self.options, report));
        (self.result)(i, Handed::One(outcome))
    }
}

/// Whether touchdowns with `options` run in the lanes: valid options for which
/// [`evaluate_with`] starts from the paper's report (see [`evaluate_each_with`]).
fn runs_in_lanes(options: &ImpactOptions) -> bool {
    options.validate().is_ok() && starts_from_the_paper(options)
}

/// What [`each`] does with the chunks and the touchdowns it evaluates.
trait Handler {
    /// Whether [`Handler::quarter`] takes a chunk's lanes four at a time (then a quarter it
    /// refuses, the rare case, goes through [`evaluate`] touchdown by touchdown, so that no
    /// lane's whole report is ever taken from the lanes and LLVM drops the chunk's `M_e` and
    /// `P_c`).
    const TAKES_QUARTERS: bool;

    /// Lanes `4 q .. 4 q + 4` of the chunk at `i` (touchdowns `i + 4 q ..`), evaluated in the
    /// lanes: returns whether they were taken whole; if not, [`each`] hands them over one by
    /// one with [`Handler::one`], each with [`evaluate`]'s outcome.
    fn quarter<V: Lanes>(&mut self, i: usize, chunk: &Chunk<V>, q: usize) -> bool;

    /// Touchdown `i` with its outcome (its report from the lanes, or from [`evaluate`]).
    fn one(&mut self, i: usize, td: &Touchdown, outcome: Result<ImpactReport, TouchdownError>);
}

/// The handler of [`evaluate_each`] and [`evaluate_each_with`]: every touchdown on its own.
struct OneByOne<'a, R>(&'a mut R);

impl<R> Handler for OneByOne<'_, R>
where
    R: FnMut(usize, &Touchdown, Result<ImpactReport, TouchdownError>),
{
    const TAKES_QUARTERS: bool = false;

    #[inline(always)]
    fn quarter<V: Lanes>(&mut self, _: usize, _: &Chunk<V>, _: usize) -> bool {
        false
    }

    #[inline(always)]
    fn one(&mut self, i: usize, td: &Touchdown, outcome: Result<ImpactReport, TouchdownError>) {
        (self.0)(i, td, outcome)
    }
}

/// [`each`] on `path`, every touchdown handed to `result` on its own.
#[inline(always)]
fn run<T, R>(path: CodePath, body: &Body, n: usize, touchdown: &mut T, mut result: R) -> usize
where
    T: FnMut(usize) -> Touchdown,
    R: FnMut(usize, &Touchdown, Result<ImpactReport, TouchdownError>),
{
    run_handler(
        path,
        body,
        n,
        &mut CalledBack(touchdown),
        &mut OneByOne(&mut result),
    )
}

/// [`each`] on `path`: eight AVX-512 lanes or four AVX2 lanes where asked for and the CPU has
/// them, four portable lanes otherwise.
#[inline(always)]
fn run_handler<S, H>(
    path: CodePath,
    body: &Body,
    n: usize,
    source: &mut S,
    handler: &mut H,
) -> usize
where
    S: Source,
    H: Handler,
{
    #[cfg(target_arch = "x86_64")]
    {
        if path == CodePath::Detected && std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU has AVX-512F (just checked).
            return unsafe { each_avx512(body, n, source, handler) };
        }
        if path != CodePath::Portable && std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (just checked).
            return unsafe { each_avx2(body, n, source, handler) };
        }
    }
    let _ = path;
    each::<F64x4, S, H>(body, n, source, handler)
}

/// [`each`] in four AVX lanes ([`F64x4Avx`]), compiled for AVX2 so that the lanes' intrinsics
/// are inlined.
///
/// # Safety
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn each_avx2<S, H>(body: &Body, n: usize, source: &mut S, handler: &mut H) -> usize
where
    S: Source,
    H: Handler,
{
    each::<F64x4Avx, S, H>(body, n, source, handler)
}

/// [`each`] in eight AVX-512 lanes ([`F64x8`]), compiled for AVX-512F so that the lanes'
/// intrinsics are inlined.
///
/// # Safety
/// The CPU must support AVX-512F.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn each_avx512<S, H>(body: &Body, n: usize, source: &mut S, handler: &mut H) -> usize
where
    S: Source,
    H: Handler,
{
    each::<F64x8, S, H>(body, n, source, handler)
}

/// The chunks of `V::N` touchdowns, then the rest one by one; returns how many results came
/// from the lanes. A chunk the handler does not take whole goes to it touchdown by touchdown.
#[inline(always)]
fn each<V, S, H>(body: &Body, n: usize, source: &mut S, handler: &mut H) -> usize
where
    V: Lanes,
    S: Source,
    H: Handler,
{
    let k = Coefficients::of(body);
    let l_f = body.params().l_f;
    let mut i = 0;
    let mut in_lanes = 0;
    while i + V::N <= n {
        let (inputs, kept) = source.lanes::<V>(i);
        let chunk = Chunk::<V>::new(&k, l_f, inputs);
        // Lane `l` on its own: its report from the lanes, or from `evaluate` if it failed a
        // check. Two calls rather than one of a merged value: each is inlined on its own.
        macro_rules! hand_over {
            ($l:expr) => {
                let td = source.in_chunk(&kept, i, $l);
                if chunk.ok.lane($l) {
                    in_lanes += 1;
                    handler.one(i + $l, &td, Ok(chunk.report($l)));
                } else {
                    handler.one(i + $l, &td, scalar(body, &td));
                }
            };
        }
        if H::TAKES_QUARTERS {
            for q in 0..V::N / 4 {
                if handler.quarter(i, &chunk, q) {
                    in_lanes += 4;
                } else {
                    // The rare case: the quarter's touchdowns through the scalar path, so
                    // that no lane's whole report (`M_e`, `P_c`) is needed and the chunk's
                    // matrices are not computed.
                    for l in 4 * q..4 * q + 4 {
                        let td = source.in_chunk(&kept, i, l);
                        handler.one(i + l, &td, scalar(body, &td));
                    }
                }
            }
            i += V::N;
            continue;
        }
        // Lane by lane with constant lane numbers, so that each lane's values are register
        // extracts and the fields a caller does not read are dead code.
        hand_over!(0);
        hand_over!(1);
        hand_over!(2);
        hand_over!(3);
        if V::N == 8 {
            hand_over!(4);
            hand_over!(5);
            hand_over!(6);
            hand_over!(7);
        }
        i += V::N;
    }
    while i < n {
        let td = source.touchdown(i);
        handler.one(i, &td, evaluate(body, &td));
        i += 1;
    }
    in_lanes
}

/// A chunk's touchdowns, one lane each: `q`, `qdot` and the strike index.
struct LaneInputs<V> {
    q: [V; 5],
    qdot: [V; 5],
    strike_index: V,
}

/// Where [`each`] reads its touchdowns.
trait Source {
    /// What [`Source::lanes`] keeps of a chunk's touchdowns for [`Source::in_chunk`]: a value
    /// of [`each`]'s own, so that it can stay in registers.
    type Kept<V: Lanes>;

    /// Touchdowns `i .. i + V::N` in lanes. Asked for chunk after chunk, in increasing order.
    fn lanes<V: Lanes>(&mut self, i: usize) -> (LaneInputs<V>, Self::Kept<V>);

    /// Touchdown `i + l` of the chunk at `i` (`kept` from its [`Source::lanes`]), for
    /// [`Handler::one`] and the scalar path.
    fn in_chunk<V: Lanes>(&mut self, kept: &Self::Kept<V>, i: usize, l: usize) -> Touchdown;

    /// Touchdown `i`, in increasing order: one of those after the last whole chunk, or any
    /// when none go through the lanes.
    fn touchdown(&mut self, i: usize) -> Touchdown;
}

/// A [`Source`] that calls back for each touchdown, once each and in increasing order: a
/// chunk keeps its touchdowns for [`Source::in_chunk`].
struct CalledBack<'a, T>(&'a mut T);

impl<T> Source for CalledBack<'_, T>
where
    T: FnMut(usize) -> Touchdown,
{
    type Kept<V: Lanes> = V::Array<Touchdown>;

    #[inline(always)]
    fn lanes<V: Lanes>(&mut self, i: usize) -> (LaneInputs<V>, V::Array<Touchdown>) {
        let kept = V::array(|l| (self.0)(i + l));
        let tds = kept.as_ref();
        let inputs = LaneInputs {
            q: gather_five::<V>(tds, |td| &td.q),
            qdot: gather_five::<V>(tds, |td| &td.qdot),
            strike_index: gather::<V>(tds, |td| td.strike_index),
        };
        (inputs, kept)
    }

    #[inline(always)]
    fn in_chunk<V: Lanes>(&mut self, kept: &V::Array<Touchdown>, _: usize, l: usize) -> Touchdown {
        kept.as_ref()[l]
    }

    #[inline(always)]
    fn touchdown(&mut self, i: usize) -> Touchdown {
        (self.0)(i)
    }
}

impl Source for TouchdownRows<'_> {
    type Kept<V: Lanes> = ();

    #[inline(always)]
    fn lanes<V: Lanes>(&mut self, i: usize) -> (LaneInputs<V>, ()) {
        #[inline(always)]
        fn five<V: Lanes>(v: &[f64], i: usize) -> [V; 5] {
            if v.len() == 5 {
                [
                    V::splat(v[0]),
                    V::splat(v[1]),
                    V::splat(v[2]),
                    V::splat(v[3]),
                    V::splat(v[4]),
                ]
            } else {
                V::columns_of_five(&v[5 * i..])
            }
        }
        let s = self.strike_index;
        let inputs = LaneInputs {
            q: five(self.q, i),
            qdot: five(self.qdot, i),
            strike_index: if s.len() == 1 {
                V::splat(s[0])
            } else {
                V::load(&s[i..])
            },
        };
        (inputs, ())
    }

    #[inline(always)]
    fn in_chunk<V: Lanes>(&mut self, _: &(), i: usize, l: usize) -> Touchdown {
        TouchdownRows::touchdown(self, i + l)
    }

    #[inline(always)]
    fn touchdown(&mut self, i: usize) -> Touchdown {
        TouchdownRows::touchdown(self, i)
    }
}

/// [`evaluate`] for the lanes that failed a check: out of line, the rare case.
#[cold]
#[inline(never)]
fn scalar(body: &Body, td: &Touchdown) -> Result<ImpactReport, TouchdownError> {
    evaluate(body, td)
}

/// The reports of a chunk's touchdowns, one lane each, and which lanes passed every check.
struct Chunk<V: Lanes> {
    qdot_plus: [V; 5],
    kinetic_energy: V,
    kinetic_energy_after: V,
    cmske: V,
    cmske_ratio: V,
    /// `M_e`, `[row][column]`.
    effective_mass_matrix: [[V; 5]; 5],
    critical_friction: V,
    impulse: [V; 2],
    /// `P_c`, `[row][column]`.
    constrained_projection: [[V; 5]; 5],
    /// Lanes whose report is [`evaluate`]'s; the others are to be evaluated on their own.
    ok: V::Mask,
}

impl<V: Lanes> Chunk<V> {
    /// The reports of the `V::N` touchdowns of `inputs`, one lane each. The comments name the
    /// scalar code each step mirrors.
    #[inline(always)]
    fn new(k: &Coefficients, l_f: f64, inputs: LaneInputs<V>) -> Self {
        let LaneInputs {
            q,
            qdot: qd,
            strike_index: s,
        } = inputs;

        // Touchdown::validate: everything finite, 0 <= s <= 1.
        let mut ok = s.ge(V::splat(0.0)) & s.le(V::splat(1.0));
        for (p, v) in q.iter().zip(&qd) {
            ok = ok & p.is_finite() & v.is_finite();
        }

        // trig::sin_cos of alpha, beta, gamma, as mass_matrix and constraint_jacobian call it,
        // in lanes.
        let (s_a, c_a) = sin_cos_lanes(q[2]);
        let (s_b, c_b) = sin_cos_lanes(q[3]);
        let (s_g, c_g) = sin_cos_lanes(q[4]);

        // mass_matrix (eq. 2).
        let s_ab = s_a * c_b + c_a * s_b;
        let s_ag = s_a * c_g + c_a * s_g;
        let c_bg = c_b * c_g + s_b * s_g;
        let m11 = V::splat(k.m11);
        let zero = V::splat(0.0);
        let m13 = V::splat(k.foot) * s_a;
        let m23 = V::splat(k.foot) * c_a;
        let m33 = V::splat(k.m33);
        let m14 = V::splat(k.shank) * c_b;
        let m24 = V::splat(k.shank) * s_b;
        let m34 = V::splat(k.l_f_shank) * s_ab;
        let m44 = V::splat(k.m44);
        let m15 = V::splat(k.thigh) * c_g;
        let m25 = V::splat(k.thigh) * s_g;
        let m35 = V::splat(k.l_f_thigh) * s_ag;
        let m45 = V::splat(k.l_s_thigh) * c_bg;
        let m55 = V::splat(k.m55);
        #[rustfmt::skip]
        let m = [
            [m11, zero, m13, m14, m15],
            [zero, m11, m23, m24, m25],
            [m13, m23, m33, m34, m35],
            [m14, m24, m34, m44, m45],
            [m15, m25, m35, m45, m55],
        ];

        // constraint_jacobian (eq. 4).
        let r = (V::splat(1.0) - s) * l_f;
        let (c0, c1) = (r * s_a, r * c_a);
        let one = V::splat(1.0);
        #[rustfmt::skip]
        let phi = [
            [one, zero, c0, zero, zero],
            [zero, one, c1, zero, zero],
        ];

        // ImpactMap::new: M_z, the L D L^T solve of M_ff, S.
        // (No closures in the kernel: a closure is a function of its own, which would not be
        // compiled for AVX2 when it is not inlined.)
        macro_rules! v {
            ($i:expr) => {
                c0 * m[$i][0] + c1 * m[$i][1]
            };
        }
        let (v0, v1, v2) = (v!(0), v!(1), v!(2));
        let f00 = m[2][2] - V::splat(2.0) * v2 + c0 * v0 + c1 * v1;
        let f10 = m[3][2] - v!(3);
        let f20 = m[4][2] - v!(4);
        let (f11, f21, f22) = (m[3][3], m[4][3], m[4][4]);
        let coupling = [
            [m[0][2] - v0, m[1][2] - v1],
            [m[0][3], m[1][3]],
            [m[0][4], m[1][4]],
        ];
        let d0 = f00;
        let r0 = V::splat(1.0) / d0;
        let l10 = f10 * r0;
        let l20 = f20 * r0;
        let d1 = f11 - l10 * f10;
        let r1 = V::splat(1.0) / d1;
        let e21 = f21 - l20 * f10;
        let l21 = e21 * r1;
        let d2 = f22 - l20 * f20 - l21 * e21;
        let r2 = V::splat(1.0) / d2;
        ok = ok & d0.gt(zero) & d1.gt(zero) & d2.gt(zero);
        let mut x = [[zero; 2]; 3];
        for c in 0..2 {
            let y0 = coupling[0][c];
            let y1 = coupling[1][c] - l10 * y0;
            let y2 = coupling[2][c] - l20 * y0 - l21 * y1;
            let x2 = y2 * r2;
            let x1 = y1 * r1 - l21 * x2;
            let x0 = y0 * r0 - l10 * x1 - l20 * x2;
            x[0][c] = x0;
            x[1][c] = x1;
            x[2][c] = x2;
        }
        // `Iterator::sum` of f64 starts at -0.0, and -0.0 + p = p for every p.
        macro_rules! cx {
            ($a:expr, $b:expr) => {
                coupling[0][$a] * x[0][$b] + coupling[1][$a] * x[1][$b] + coupling[2][$a] * x[2][$b]
            };
        }
        let s00 = m[0][0] - cx!(0, 0);
        let s01 = m[0][1] - cx!(0, 1);
        let s11 = m[1][1] - cx!(1, 1);
        let det = s00 * s11 - s01 * s01;
        ok = ok & s00.gt(zero) & det.gt(zero);
        let sm = [[s00, s01], [s01, s11]];
        // contact_compliance = Matrix2::new(s11, -s01, -s01, s00) / det: the entries
        // critical_friction reads.
        let a10 = -s01 / det;
        let a11 = s00 / det;
        #[rustfmt::skip]
        let pinv = [
            [V::splat(1.0) + c0 * x[0][0], c0 * x[0][1]],
            [c1 * x[0][0], V::splat(1.0) + c1 * x[0][1]],
            [-x[0][0], -x[0][1]],
            [-x[1][0], -x[1][1]],
            [-x[2][0], -x[2][1]],
        ];
        let mut pc = [[zero; 5]; 5];
        for (row, p) in pc.iter_mut().zip(&pinv) {
            row[0] = p[0];
            row[1] = p[1];
            row[2] = p[0] * c0 + p[1] * c1;
        }

        // evaluate: nalgebra's `A * x` sums a_i0 x_0 + a_i1 x_1 + ... left to right, starting
        // with the first product; `u.dot(v)` of length 5 starts from 0.0, of length 2 does not.
        let t = kinetic_energy(&m, &qd);
        // T finite and T >= f64::MIN_POSITIVE.
        ok = ok & t.is_finite() & t.ge(V::splat(f64::MIN_POSITIVE));

        macro_rules! phi_qdot {
            ($i:expr) => {
                phi[$i][0] * qd[0]
                    + phi[$i][1] * qd[1]
                    + phi[$i][2] * qd[2]
                    + phi[$i][3] * qd[3]
                    + phi[$i][4] * qd[4]
            };
        }
        let g = [phi_qdot!(0), phi_qdot!(1)];
        let s_g = [
            sm[0][0] * g[0] + sm[0][1] * g[1],
            sm[1][0] * g[0] + sm[1][1] * g[1],
        ];
        let impulse = [-s_g[0], -s_g[1]];
        macro_rules! after {
            ($r:expr) => {
                qd[$r] - (pinv[$r][0] * g[0] + pinv[$r][1] * g[1])
            };
        }
        let qdot_plus = [after!(0), after!(1), after!(2), after!(3), after!(4)];
        // (0.5 g.s_g).clamp(0.0, t): `if x < 0 { 0 }`, then `if x > t { t }`.
        let tc = V::splat(0.5) * (g[0] * s_g[0] + g[1] * s_g[1]);
        let tc = V::select(tc.lt(zero), zero, tc);
        let cmske = V::select(tc.gt(t), t, tc);
        // kinetic_energy(M, qdot+).max(0.0): x where x > 0, 0.0 where x < 0; a zero or NaN
        // goes to the scalar path.
        let t_plus = kinetic_energy(&m, &qdot_plus);
        ok = ok & (t_plus.gt(zero) | t_plus.lt(zero));
        let kinetic_energy_after = V::select(t_plus.lt(zero), zero, t_plus);
        // M_e = (Phi^T S) Phi.
        macro_rules! phi_t_s {
            ($r:expr) => {
                [
                    phi[0][$r] * sm[0][0] + phi[1][$r] * sm[1][0],
                    phi[0][$r] * sm[0][1] + phi[1][$r] * sm[1][1],
                ]
            };
        }
        let pts = [
            phi_t_s!(0),
            phi_t_s!(1),
            phi_t_s!(2),
            phi_t_s!(3),
            phi_t_s!(4),
        ];
        let mut me = [[zero; 5]; 5];
        for (row, p) in me.iter_mut().zip(&pts) {
            for (e, j) in row.iter_mut().zip(0..5) {
                *e = p[0] * phi[0][j] + p[1] * phi[1][j];
            }
        }
        let critical_friction = (a10 / a11).abs();

        for v in qdot_plus.iter().chain(&impulse) {
            ok = ok & v.is_finite();
        }
        ok = ok
            & kinetic_energy_after.is_finite()
            & cmske.is_finite()
            & critical_friction.is_finite();

        Chunk {
            qdot_plus,
            kinetic_energy: t,
            kinetic_energy_after,
            cmske,
            cmske_ratio: cmske / t,
            effective_mass_matrix: me,
            critical_friction,
            impulse,
            constrained_projection: pc,
            ok,
        }
    }

    /// Lane `l` as a report.
    #[inline(always)]
    fn report(&self, l: usize) -> ImpactReport {
        let me = &self.effective_mass_matrix;
        let pc = &self.constrained_projection;
        ImpactReport {
            qdot_plus: Vector5::from_fn(|r, _| self.qdot_plus[r].lane(l)),
            kinetic_energy: self.kinetic_energy.lane(l),
            kinetic_energy_after: self.kinetic_energy_after.lane(l),
            cmske: self.cmske.lane(l),
            cmske_ratio: self.cmske_ratio.lane(l),
            effective_mass_matrix: Matrix5::from_fn(|r, c| me[r][c].lane(l)),
            effective_mass: me[1][1].lane(l),
            critical_friction: self.critical_friction.lane(l),
            impulse: Vector2::new(self.impulse[0].lane(l), self.impulse[1].lane(l)),
            constrained_projection: Matrix5::from_fn(|r, c| pc[r][c].lane(l)),
        }
    }
}

/// `kinetic_energy(M, v) = 0.5 * v.dot(&(M * v))` as nalgebra sums: each row of `M v` from its
/// first product on, the dot product of length 5 from 0.0.
#[inline(always)]
fn kinetic_energy<V: Lanes>(m: &[[V; 5]; 5], v: &[V; 5]) -> V {
    let mut mv = [V::splat(0.0); 5];
    for (y, row) in mv.iter_mut().zip(m) {
        *y = row[0] * v[0] + row[1] * v[1] + row[2] * v[2] + row[3] * v[3] + row[4] * v[4];
    }
    let [mv0, mv1, mv2, mv3, mv4] = mv;
    let zero = V::splat(0.0);
    V::splat(0.5) * (zero + v[0] * mv0 + v[1] * mv1 + v[2] * mv2 + v[3] * mv3 + v[4] * mv4)
}

/// One value of each of four touchdowns, as lanes.
#[inline(always)]
fn gather<V: Lanes>(tds: &[Touchdown], f: impl Fn(&Touchdown) -> f64) -> V {
    V::from_fn(|l| f(&tds[l]))
}

/// The five values of a vector of each touchdown (`q` or `qdot`), as five lanes. (Listed
/// rather than made by `std::array::from_fn`, whose closure LLVM does not inline into the
/// AVX2 code.)
#[inline(always)]
fn gather_five<V: Lanes>(tds: &[Touchdown], f: impl Fn(&Touchdown) -> &Vector5<f64>) -> [V; 5] {
    [
        gather::<V>(tds, |td| f(td)[0]),
        gather::<V>(tds, |td| f(td)[1]),
        gather::<V>(tds, |td| f(td)[2]),
        gather::<V>(tds, |td| f(td)[3]),
        gather::<V>(tds, |td| f(td)[4]),
    ]
}
