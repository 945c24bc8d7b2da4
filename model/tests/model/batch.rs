//! The batched evaluation (`evaluate_each`, `evaluate_many`) against `evaluate`, touchdown by
//! touchdown: every `f64` of every report bit for bit (signs of zeros included), and the same
//! error, with the same values in it, for every rejected touchdown.
//!
//! Random bodies and touchdowns over the model's range and well beyond it (angles up to 100
//! rad, velocities from 1e-3 to 1e3 times the usual, zero components, heel and toe strikes),
//! with every kind of rejected touchdown mixed into the chunks of four: NaN and infinite
//! coordinates, velocities and strike indices, strike indices outside `[0, 1]`, zero, vanishing
//! (`T` below the smallest normal number) and overflowing velocities. Every code path
//! (`CodePath::Detected`: eight AVX-512 lanes where the CPU has AVX-512F; `CodePath::Avx2`:
//! four AVX2 lanes; the portable one), every batch length from 0 to 9, and the order
//! in which the callbacks are called. The lanes must also do the work: almost every valid
//! touchdown's report comes from them, not from the scalar fallback.
//!
//! The same for `evaluate_each_with` and `evaluate_many_with` against `evaluate_with`, for
//! the options that run in the lanes (the paper's, and the paper's with a floor friction,
//! under which some touchdowns slide) and for those that go through `evaluate_with` one by one
//! (locked joints, restitution, the foot-shank leg, invalid options).
//!
//! And `evaluate_fours_with`, for the same options: each field of every `Handed::Four`
//! lane bit for bit `evaluate_with`'s (only touchdowns that stuck), every `Handed::One` its
//! outcome, every touchdown covered once and in order, and the chunks of valid touchdowns do
//! come in fours.
//!
//! And `evaluate_rows_with`, which reads the lanes straight from flat arrays
//! (`TouchdownRows`): the same checks as for `evaluate_fours_with`, for every layout (a row per
//! touchdown, or one row of `q`, `qdot` or the strike index for all), for the whole rows and
//! for a part starting inside a chunk; and the shapes it refuses.

use crate::util::Rng;
use footstrike_model::{
    Body, BodyParameters, CodePath, FourReports, Handed, ImpactOptions, ImpactReport, Joint,
    LegModel, Touchdown, TouchdownError, TouchdownRows, VariantReport, evaluate, evaluate_each,
    evaluate_each_via, evaluate_each_with_via, evaluate_fours_with_via, evaluate_many,
    evaluate_many_with, evaluate_rows_with_via, evaluate_with,
};

/// Table 1, or a random valid body (the test kit's ranges, centres of mass within 2-98 %).
fn body(rng: &mut Rng, k: usize) -> Body {
    if k == 0 {
        return Body::table_1();
    }
    let mut u = |lo: f64, hi: f64| rng.uniform(lo, hi);
    let (l_t, l_s, l_f) = (u(0.2, 0.6), u(0.2, 0.6), u(0.1, 0.35));
    let p = BodyParameters {
        m_b: u(20.0, 120.0),
        m_t: u(3.0, 20.0),
        m_s: u(1.0, 8.0),
        m_f: u(0.3, 3.0),
        j_t: u(1e-4, 0.4),
        j_s: u(1e-4, 0.2),
        j_f: u(1e-5, 0.02),
        l_t,
        l_s,
        l_f,
        d_t: u(0.02, 0.98) * l_t,
        d_s: u(0.02, 0.98) * l_s,
        d_f: u(0.02, 0.98) * l_f,
    };
    Body::new(p).expect("valid by construction")
}

/// A touchdown over the model's range and beyond; `bad` of them (a fraction) rejected in one
/// of the ways the model rejects touchdowns.
fn touchdown(rng: &mut Rng, bad: f64) -> Touchdown {
    let angle = |rng: &mut Rng| match rng.below(10) {
        0 => rng.uniform(-100.0, 100.0),
        1 => 0.0,
        2 | 3 => rng.uniform(-0.5, 0.5),
        _ => rng.uniform(-std::f64::consts::PI, std::f64::consts::PI),
    };
    let q = [
        rng.uniform(-1.0, 1.0),
        rng.uniform(-1.0, 1.0),
        angle(rng),
        angle(rng),
        angle(rng),
    ];
    let scale = if rng.chance(0.1) {
        10f64.powf(rng.uniform(-3.0, 3.0))
    } else {
        1.0
    };
    let mut qdot = [0.0; 5];
    for (j, v) in qdot.iter_mut().enumerate() {
        let max = if j < 2 { 6.0 } else { 20.0 };
        *v = match rng.below(12) {
            0 => 0.0,
            1 => -0.0,
            _ => scale * rng.uniform(-max, max),
        };
    }
    let strike_index = match rng.below(6) {
        0 => 0.0,
        1 => 1.0,
        _ => rng.unit(),
    };
    let mut td = Touchdown::new(q, qdot, strike_index);
    if rng.chance(bad) {
        let j = rng.below(5) as usize;
        let special = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY][rng.below(3) as usize];
        match rng.below(9) {
            0 => td.q[j] = special,
            1 => td.qdot[j] = special,
            2 => td.strike_index = special,
            3 => td.strike_index = [-0.1, 1.5, -1e-300, 1.0 + f64::EPSILON][rng.below(4) as usize],
            4 => td.qdot = [0.0; 5].into(),
            // T overflows, or T is finite and the result overflows.
            5 => td.qdot *= [1e200, 1e155, 1e154][rng.below(3) as usize],
            // T below f64::MIN_POSITIVE (subnormal or zero).
            6 => td.qdot *= [1e-160, 1e-170, 1e-300][rng.below(3) as usize],
            // Tiny but normal T: accepted, T+ may round to zero or below.
            7 => td.qdot *= 1e-150,
            _ => td.q[j] = special,
        }
    }
    td
}

/// Every f64 of a report, as bits, in a fixed order.
fn report_bits(r: &ImpactReport) -> Vec<u64> {
    let scalars = [
        r.kinetic_energy,
        r.kinetic_energy_after,
        r.cmske,
        r.cmske_ratio,
        r.effective_mass,
        r.critical_friction,
    ];
    r.qdot_plus
        .iter()
        .chain(&scalars)
        .chain(r.effective_mass_matrix.iter())
        .chain(r.impulse.iter())
        .chain(r.constrained_projection.iter())
        .map(|x| x.to_bits())
        .collect()
}

/// An error as its variant and fields (`Debug`), and the bits of the value it carries.
fn error_key(e: &TouchdownError) -> (String, Option<u64>) {
    let value = match e {
        TouchdownError::StrikeIndexNotFinite(v) | TouchdownError::StrikeIndexOutOfRange(v) => {
            Some(v.to_bits())
        }
        TouchdownError::NotFinite { value, .. } | TouchdownError::Overflow { value, .. } => {
            Some(value.to_bits())
        }
        _ => None,
    };
    (format!("{e:?}"), value)
}

type Outcome = Result<ImpactReport, TouchdownError>;

fn assert_same(i: usize, td: &Touchdown, want: &Outcome, got: &Outcome) {
    match (want, got) {
        (Ok(a), Ok(b)) => assert_eq!(
            report_bits(a),
            report_bits(b),
            "touchdown {i} {td:?}:\nevaluate {a:?}\nbatched  {b:?}"
        ),
        (Err(a), Err(b)) => assert_eq!(error_key(a), error_key(b), "touchdown {i} {td:?}"),
        _ => panic!("touchdown {i} {td:?}: evaluate {want:?}, batched {got:?}"),
    }
}

/// Runs one batch on `path`, checking the order of the callbacks; returns the results and
/// how many came from the lanes.
fn run(path: CodePath, body: &Body, tds: &[Touchdown]) -> (Vec<Outcome>, usize) {
    let n = tds.len();
    let mut asked = 0usize;
    let mut results: Vec<Outcome> = Vec::with_capacity(n);
    let in_lanes = evaluate_each_via(
        path,
        body,
        n,
        |i| {
            assert_eq!(i, asked, "touchdowns are asked for in order, once each");
            asked += 1;
            tds[i]
        },
        |i, r| {
            assert_eq!(i, results.len(), "results come in order, once each");
            results.push(r);
        },
    );
    assert_eq!((asked, results.len()), (n, n));
    (results, in_lanes)
}

fn check_batch(body: &Body, tds: &[Touchdown]) -> (usize, usize) {
    let want: Vec<Outcome> = tds.iter().map(|td| evaluate(body, td)).collect();
    let valid = want.iter().filter(|r| r.is_ok()).count();
    let mut in_lanes = usize::MAX;
    for path in [CodePath::Detected, CodePath::Avx2, CodePath::Portable] {
        let (got, lanes) = run(path, body, tds);
        for (i, td) in tds.iter().enumerate() {
            assert_same(i, td, &want[i], &got[i]);
        }
        assert!(lanes <= valid);
        in_lanes = in_lanes.min(lanes);
    }
    (valid, in_lanes)
}

#[test]
fn batched_reports_and_errors_are_evaluate_s_bit_for_bit() {
    let mut rng = Rng(0x2545_F491_4F6C_DD1D);
    let (mut total, mut valid, mut in_lanes) = (0, 0, 0);
    for k in 0..20 {
        let body = body(&mut rng, k);
        let tds: Vec<Touchdown> = (0..10_000).map(|_| touchdown(&mut rng, 0.05)).collect();
        let (v, l) = check_batch(&body, &tds);
        total += tds.len();
        valid += v;
        in_lanes += l;
    }
    assert_eq!(total, 200_000);
    // Some rejected, most accepted; of those, the lanes computed nearly all.
    assert!(
        valid > total * 9 / 10 && valid < total,
        "{valid} of {total} valid"
    );
    assert!(
        in_lanes * 100 > valid * 95,
        "{in_lanes} of {valid} from the lanes"
    );
}

#[test]
fn every_error_kind_in_every_lane_and_every_batch_length() {
    let mut rng = Rng(0xD1B5_4A32_D192_ED03);
    let body = Body::table_1();
    let mut kinds = std::collections::BTreeSet::new();
    for n in 0..=9 {
        for _ in 0..300 {
            // Half of the touchdowns rejected: every lane position meets every kind.
            let tds: Vec<Touchdown> = (0..n).map(|_| touchdown(&mut rng, 0.5)).collect();
            check_batch(&body, &tds);
            for td in &tds {
                if let Err(e) = evaluate(&body, td) {
                    kinds.insert(
                        format!("{e:?}")
                            .split([' ', '(', '{'])
                            .next()
                            .unwrap_or_default()
                            .to_owned(),
                    );
                }
            }
        }
    }
    // StrikeIndexNotFinite, StrikeIndexOutOfRange, NotFinite, ZeroKineticEnergy, Overflow.
    assert_eq!(kinds.len(), 5, "error kinds met: {kinds:?}");
}

#[test]
fn evaluate_many_fills_the_slice() {
    let mut rng = Rng(0x0123_4567_89AB_CDEF);
    let body = body(&mut rng, 1);
    for n in [0, 1, 4, 7, 1001] {
        let tds: Vec<Touchdown> = (0..n).map(|_| touchdown(&mut rng, 0.1)).collect();
        let mut out: Vec<Outcome> = vec![Err(TouchdownError::ZeroKineticEnergy); n];
        evaluate_many(&body, &tds, &mut out);
        for (i, td) in tds.iter().enumerate() {
            assert_same(i, td, &evaluate(&body, td), &out[i]);
        }
    }
    // The public entry point takes the same path as CodePath::Detected.
    let tds: Vec<Touchdown> = (0..64).map(|_| touchdown(&mut rng, 0.0)).collect();
    let mut each = Vec::new();
    evaluate_each(&body, tds.len(), |i| tds[i], |_, r| each.push(r));
    for (i, td) in tds.iter().enumerate() {
        assert_same(i, td, &evaluate(&body, td), &each[i]);
    }
}

#[test]
#[should_panic(expected = "one result per touchdown")]
fn evaluate_many_needs_one_slot_per_touchdown() {
    let tds = [Touchdown::new([0.0; 5], [0.0, -1.0, 0.0, 0.0, 0.0], 0.5); 3];
    let mut out = vec![Err(TouchdownError::ZeroKineticEnergy); 2];
    evaluate_many(&Body::table_1(), &tds, &mut out);
}

/// The paper's options with a floor friction run in the lanes; the other variants do not.
fn option_cases() -> Vec<(ImpactOptions, bool)> {
    let paper = ImpactOptions::PAPER;
    let friction = |mu: f64| ImpactOptions {
        friction: Some(mu),
        ..paper
    };
    vec![
        (paper, true),
        (friction(0.0), true),
        (friction(0.3), true),
        (friction(1e9), true),
        (
            ImpactOptions {
                ankle: Joint::Locked,
                ..paper
            },
            false,
        ),
        (
            ImpactOptions {
                knee: Joint::Locked,
                ..paper
            },
            false,
        ),
        (ImpactOptions::RIGID_LEG, false),
        (
            ImpactOptions {
                restitution: 0.5,
                ..paper
            },
            false,
        ),
        (
            ImpactOptions {
                leg: LegModel::FootShank,
                ..paper
            },
            false,
        ),
        (
            ImpactOptions {
                restitution: 2.0,
                ..paper
            },
            false,
        ),
        (friction(f64::NAN), false),
        (friction(-1.0), false),
    ]
}

/// Every f64 of a variant report, as bits, and its flags.
fn variant_bits(r: &VariantReport) -> (Vec<u64>, Option<u64>, bool) {
    let mut bits = report_bits(&r.report);
    bits.extend(r.joint_impulse.iter().map(|x| x.to_bits()));
    bits.push(r.slip_velocity.to_bits());
    (bits, r.friction_needed.map(f64::to_bits), r.slid)
}

type VariantOutcome = Result<VariantReport, TouchdownError>;

fn assert_same_variant(
    i: usize,
    td: &Touchdown,
    options: &ImpactOptions,
    want: &VariantOutcome,
    got: &VariantOutcome,
) {
    match (want, got) {
        (Ok(a), Ok(b)) => assert_eq!(
            variant_bits(a),
            variant_bits(b),
            "touchdown {i} {td:?} {options:?}:\nevaluate_with {a:?}\nbatched       {b:?}"
        ),
        (Err(a), Err(b)) => {
            assert_eq!(
                error_key(a),
                error_key(b),
                "touchdown {i} {td:?} {options:?}"
            )
        }
        _ => panic!("touchdown {i} {td:?} {options:?}: evaluate_with {want:?}, batched {got:?}"),
    }
}

#[test]
fn batched_variants_are_evaluate_with_s_bit_for_bit() {
    let mut rng = Rng(0x6A09_E667_F3BC_C908);
    let mut slid = 0;
    for (k, (options, in_lanes_expected)) in option_cases().into_iter().enumerate() {
        let body = body(&mut rng, k % 3);
        for n in [0, 1, 3, 4, 5, 9, 4001] {
            let tds: Vec<Touchdown> = (0..n).map(|_| touchdown(&mut rng, 0.05)).collect();
            let want: Vec<VariantOutcome> = tds
                .iter()
                .map(|td| evaluate_with(&body, td, &options))
                .collect();
            slid += want
                .iter()
                .filter(|r| r.as_ref().is_ok_and(|v| v.slid))
                .count();
            let valid = want.iter().filter(|r| r.is_ok()).count();
            for path in [CodePath::Detected, CodePath::Avx2, CodePath::Portable] {
                let mut got: Vec<VariantOutcome> = Vec::with_capacity(n);
                let mut asked = 0;
                let in_lanes = evaluate_each_with_via(
                    path,
                    &body,
                    &options,
                    n,
                    |i| {
                        assert_eq!(i, asked, "touchdowns are asked for in order, once each");
                        asked += 1;
                        tds[i]
                    },
                    |i, r| {
                        assert_eq!(i, got.len(), "results come in order, once each");
                        got.push(r);
                    },
                );
                assert_eq!((asked, got.len()), (n, n));
                for (i, td) in tds.iter().enumerate() {
                    assert_same_variant(i, td, &options, &want[i], &got[i]);
                }
                if in_lanes_expected {
                    assert!(in_lanes <= n);
                    if n > 1000 {
                        assert!(
                            in_lanes * 100 > valid * 80,
                            "{in_lanes} of {valid} in lanes, {options:?}"
                        );
                    }
                } else {
                    assert_eq!(in_lanes, 0, "{options:?}");
                }
            }
            let mut out: Vec<VariantOutcome> = vec![Err(TouchdownError::ZeroKineticEnergy); n];
            evaluate_many_with(&body, &options, &tds, &mut out);
            for (i, td) in tds.iter().enumerate() {
                assert_same_variant(i, td, &options, &want[i], &out[i]);
            }
        }
    }
    // The friction-limited cases did slide somewhere (the general map's part of the batch).
    assert!(slid > 100, "{slid} touchdowns slid");
}

/// Lane `l` of a [`FourReports`] against `evaluate_with`'s report of that touchdown, field
/// by field as bits; the touchdown must have stuck.
fn assert_four_lane(
    i: usize,
    td: &Touchdown,
    options: &ImpactOptions,
    want: &VariantOutcome,
    f: &FourReports,
    l: usize,
) {
    let want = match want {
        Ok(v) => v,
        Err(e) => panic!("touchdown {i} {td:?} {options:?}: evaluate_with {e:?}, handed in a four"),
    };
    let r = &want.report;
    assert!(
        !want.slid,
        "touchdown {i} {td:?} {options:?}: slid, handed in a four"
    );
    assert_eq!(want.joint_impulse.map(f64::to_bits).as_slice(), &[0, 0]);
    assert_eq!(want.slip_velocity.to_bits(), 0);
    let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<u64>>();
    let mut expected: Vec<f64> = r.qdot_plus.iter().copied().collect();
    expected.extend([
        r.kinetic_energy,
        r.kinetic_energy_after,
        r.cmske,
        r.cmske_ratio,
        r.effective_mass,
        r.critical_friction,
        r.impulse[0],
        r.impulse[1],
    ]);
    let mut got: Vec<f64> = f.qdot_plus.iter().map(|c| c[l]).collect();
    got.extend([
        f.kinetic_energy[l],
        f.kinetic_energy_after[l],
        f.cmske[l],
        f.cmske_ratio[l],
        f.effective_mass[l],
        f.critical_friction[l],
        f.impulse[0][l],
        f.impulse[1][l],
    ]);
    assert_eq!(
        bits(&expected),
        bits(&got),
        "touchdown {i} {td:?} {options:?}:\nevaluate_with {want:?}\nfour lane {l} {f:?}"
    );
    match want.friction_needed {
        Some(need) => assert_eq!(
            need.to_bits(),
            f.friction_needed[l].to_bits(),
            "touchdown {i}"
        ),
        None => assert!(
            f.friction_needed[l].is_nan(),
            "touchdown {i}: no need, {f:?}"
        ),
    }
}

/// What a fours callback was handed, checked as it comes: touchdowns `start .. start + len`
/// of `tds` (`want` their `evaluate_with` outcomes), each covered once and in order, every
/// `Handed::Four` lane and every `Handed::One` bit for bit `evaluate_with`'s.
struct Coverage<'a> {
    tds: &'a [Touchdown],
    want: &'a [VariantOutcome],
    options: &'a ImpactOptions,
    start: usize,
    len: usize,
    /// Touchdowns covered so far.
    covered: usize,
    /// Of which in fours.
    counted: usize,
}

impl<'a> Coverage<'a> {
    fn new(
        tds: &'a [Touchdown],
        want: &'a [VariantOutcome],
        options: &'a ImpactOptions,
        start: usize,
        len: usize,
    ) -> Self {
        Coverage {
            tds,
            want,
            options,
            start,
            len,
            covered: 0,
            counted: 0,
        }
    }

    fn take(&mut self, i: usize, handed: Handed<'_>) {
        assert_eq!(i, self.covered, "results come in order, once each");
        let (at, len, options) = (self.start + i, self.len, self.options);
        match handed {
            Handed::Four(f) => {
                assert!(i + 4 <= len, "a four at {i} of {len}");
                for l in 0..4 {
                    assert_four_lane(at + l, &self.tds[at + l], options, &self.want[at + l], f, l);
                }
                self.covered += 4;
                self.counted += 4;
            }
            Handed::One(r) => {
                assert_same_variant(at, &self.tds[at], options, &self.want[at], &r);
                self.covered += 1;
            }
        }
    }
}

#[test]
fn fours_are_evaluate_with_s_bit_for_bit() {
    let mut rng = Rng(0xBB67_AE85_84CA_A73B);
    let mut fours_seen = 0;
    for (k, (options, in_lanes_expected)) in option_cases().into_iter().enumerate() {
        let body = body(&mut rng, k % 3);
        for n in [0, 1, 3, 4, 5, 8, 9, 4001] {
            let tds: Vec<Touchdown> = (0..n).map(|_| touchdown(&mut rng, 0.05)).collect();
            let want: Vec<VariantOutcome> = tds
                .iter()
                .map(|td| evaluate_with(&body, td, &options))
                .collect();
            for path in [CodePath::Detected, CodePath::Avx2, CodePath::Portable] {
                let mut asked = 0;
                let mut seen = Coverage::new(&tds, &want, &options, 0, n);
                let fours = evaluate_fours_with_via(
                    path,
                    &body,
                    &options,
                    n,
                    |i| {
                        assert_eq!(i, asked, "touchdowns are asked for in order, once each");
                        asked += 1;
                        tds[i]
                    },
                    |i, handed| seen.take(i, handed),
                );
                let (covered, counted) = (seen.covered, seen.counted);
                assert_eq!((asked, covered, fours), (n, n, counted), "{options:?}");
                if !in_lanes_expected {
                    assert_eq!(fours, 0, "{options:?}");
                } else if options.friction.is_none() && n > 1000 {
                    // 5% of the touchdowns are rejected: about 0.95^4 of the chunks are whole.
                    assert!(fours * 100 > n * 70, "{fours} of {n} in fours, {options:?}");
                }
                fours_seen += fours;
            }
        }
    }
    assert!(fours_seen > 0);
}

/// Flat arrays of touchdowns: `q` and `qdot` row after row, five values each, and the strike
/// indices; an input listed in `shared` holds only the first touchdown's row.
fn flat(tds: &[Touchdown], shared: &[&str]) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let take = |name: &str| {
        if shared.contains(&name) {
            tds.len().min(1)
        } else {
            tds.len()
        }
    };
    let q = tds[..take("q")]
        .iter()
        .flat_map(|td| td.q.iter().copied())
        .collect();
    let qdot = tds[..take("qdot")]
        .iter()
        .flat_map(|td| td.qdot.iter().copied())
        .collect();
    let s = tds[..take("strike_index")]
        .iter()
        .map(|td| td.strike_index)
        .collect();
    (q, qdot, s)
}

/// The touchdowns the flat arrays of `flat(tds, shared)` describe: a shared input's row in
/// every touchdown.
fn described(tds: &[Touchdown], shared: &[&str]) -> Vec<Touchdown> {
    let first = tds.first().copied();
    tds.iter()
        .map(|td| {
            let mut td = *td;
            let first = first.expect("a touchdown");
            if shared.contains(&"q") {
                td.q = first.q;
            }
            if shared.contains(&"qdot") {
                td.qdot = first.qdot;
            }
            if shared.contains(&"strike_index") {
                td.strike_index = first.strike_index;
            }
            td
        })
        .collect()
}

fn touchdown_bits(td: &Touchdown) -> Vec<u64> {
    td.q.iter()
        .chain(td.qdot.iter())
        .chain([&td.strike_index])
        .map(|x| x.to_bits())
        .collect()
}

#[test]
fn rows_are_evaluate_with_s_bit_for_bit() {
    let mut rng = Rng(0x3C6E_F372_FE94_F82B);
    let layouts: [&[&str]; 5] = [
        &[],
        &["q"],
        &["qdot"],
        &["strike_index"],
        &["q", "qdot", "strike_index"],
    ];
    let mut fours_seen = 0;
    for (k, (options, in_lanes_expected)) in option_cases().into_iter().enumerate() {
        let body = body(&mut rng, k % 3);
        for n in [0, 1, 3, 4, 5, 8, 9, 13, 4001] {
            let drawn: Vec<Touchdown> = (0..n).map(|_| touchdown(&mut rng, 0.05)).collect();
            for shared in layouts {
                let (q, qdot, s) = flat(&drawn, shared);
                let tds = described(&drawn, shared);
                let rows = TouchdownRows::new(&q, &qdot, &s, n).expect("rows of the right shape");
                assert_eq!(rows.len(), n);
                for (i, td) in tds.iter().enumerate() {
                    assert_eq!(
                        touchdown_bits(&rows.touchdown(i)),
                        touchdown_bits(td),
                        "row {i}"
                    );
                }
                let want: Vec<VariantOutcome> = tds
                    .iter()
                    .map(|td| evaluate_with(&body, td, &options))
                    .collect();
                // The whole rows, and a part that starts inside a chunk.
                let start = n.min(3);
                for (start, len) in [(0, n), (start, n - start)] {
                    let part = rows.rows(start, len);
                    for path in [CodePath::Detected, CodePath::Avx2, CodePath::Portable] {
                        let mut seen = Coverage::new(&tds, &want, &options, start, len);
                        let fours =
                            evaluate_rows_with_via(path, &body, &options, &part, |i, handed| {
                                seen.take(i, handed)
                            });
                        let (covered, counted) = (seen.covered, seen.counted);
                        assert_eq!((covered, fours), (len, counted), "{options:?} {shared:?}");
                        if !in_lanes_expected {
                            assert_eq!(fours, 0, "{options:?}");
                        } else if options.friction.is_none() && len > 1000 && shared.is_empty() {
                            // 5% of the touchdowns are rejected: about 0.95^4 of the chunks
                            // are whole.
                            assert!(fours * 100 > len * 70, "{fours} of {len} in fours");
                        }
                        fours_seen += fours;
                    }
                }
            }
        }
    }
    assert!(fours_seen > 0);
}

#[test]
fn rows_of_the_wrong_shape_are_refused() {
    let five = [0.0, 0.0, 0.1, 0.2, 0.3];
    let ten = [five, five].concat();
    let ok = TouchdownRows::new(&ten, &five, &[0.5], 2).expect("2 rows, qdot and s shared");
    assert_eq!(ok.len(), 2);
    assert!(!ok.is_empty());
    assert!(
        TouchdownRows::new(&[], &[], &[], 0)
            .expect("no rows")
            .is_empty()
    );
    // (q, qdot, strike index, touchdowns asked for), and the input refused with its length.
    type Case<'a> = ((&'a [f64], &'a [f64], &'a [f64], usize), (&'a str, usize));
    let cases: [Case; 5] = [
        ((&ten, &five, &[0.5], 3), ("q", 10)),
        ((&five, &ten[..9], &[0.5], 2), ("qdot", 9)),
        ((&five, &five, &[0.5, 0.5, 0.5], 2), ("strike_index", 3)),
        ((&[], &five, &[0.5], 1), ("q", 0)),
        // 5 x len overflows: refused, not wrapped.
        ((&ten, &five, &[0.5], usize::MAX / 2), ("q", 10)),
    ];
    for ((q, qdot, s, len), (input, values)) in cases {
        let e = TouchdownRows::new(q, qdot, s, len).expect_err("a wrong shape");
        assert_eq!((e.input, e.values, e.rows), (input, values, len), "{e}");
        assert!(
            e.to_string()
                .starts_with(&format!("{input} holds {values} values")),
            "{e}"
        );
    }
}

#[test]
#[should_panic(expected = "rows 1..1+2 of 2")]
fn rows_past_the_end_panic() {
    let five = [0.0, 0.0, 0.1, 0.2, 0.3];
    let rows = TouchdownRows::new(&five, &five, &[0.5], 2).expect("two touchdowns, one row each");
    let _ = rows.rows(1, 2);
}
