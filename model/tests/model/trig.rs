//! `trig::sin_cos` against glibc's `f64::sin` and `f64::cos`: within 1 ulp on every angle; and
//! its four-lane form (the batch's), on the portable code path and on AVX2, against
//! `trig::sin_cos` bit for bit.
//!
//! The reference calls `sin` and `cos` through opaque function pointers, so the optimiser
//! cannot replace them by anything else. About fifteen million angles: the model's range
//! (`|x| <= 2 pi`) densely, `|x|` up to the kernel's bound `2^17` and beyond, the 24 doubles
//! either side of every multiple of `pi/2` up to `2^17` (where argument reduction cancels the
//! most) and of odd multiples of `pi/4` (where the quadrant changes), tiny and subnormal
//! magnitudes, the bounds of the kernel (`2^-27`, `2^17`), random bit patterns (every
//! exponent, NaN payloads), and `+-0`, the smallest subnormal, `f64::MAX`, the infinities and
//! NaN. `cargo test --release -p footstrike-model --test model trig -- --nocapture` prints the
//! largest distance and how many values differ from glibc's.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};
use std::hint::black_box;

use crate::util::Rng;
use footstrike_model::CodePath;
use footstrike_model::trig::{sin_cos, sin_cos_lanes_via};

/// `(x.sin(), x.cos())` as two separate calls of the C library.
fn reference(x: f64) -> (f64, f64) {
    let sin: fn(f64) -> f64 = black_box(f64::sin);
    let cos: fn(f64) -> f64 = black_box(f64::cos);
    (sin(x), cos(x))
}

/// `x` and its `k` neighbours on either side (in units of the last place).
fn neighbours(x: f64, k: u64) -> impl Iterator<Item = f64> {
    let b = x.to_bits();
    (0..=2 * k).map(move |i| f64::from_bits(b.wrapping_add(i).wrapping_sub(k)))
}

/// How many doubles apart `a` and `b` are (0 for `+0` and `-0`, and for two NaNs; `u64::MAX`
/// for a NaN and a number).
fn ulps(a: f64, b: f64) -> u64 {
    if a.is_nan() || b.is_nan() {
        return if a.is_nan() && b.is_nan() {
            0
        } else {
            u64::MAX
        };
    }
    // The bit patterns as integers in the order of the values.
    let key = |x: f64| {
        let i = x.to_bits() as i64;
        if i < 0 {
            i64::MIN as i128 - i as i128
        } else {
            i as i128
        }
    };
    (key(a) - key(b)).unsigned_abs() as u64
}

/// An angle whose lane differs from `sin_cos`: x, the code path, the lane's and `sin_cos`'s
/// `(sin, cos)`.
type LaneMismatch = (f64, CodePath, (f64, f64), (f64, f64));

#[derive(Default)]
struct Tally {
    checked: u64,
    /// Largest distance from glibc's sine, cosine, and where.
    worst: [(u64, f64); 2],
    /// Values that differ from glibc's at all: sines, cosines.
    differing: [u64; 2],
    lane_mismatches: Vec<LaneMismatch>,
    pending: Vec<f64>,
}

impl Tally {
    fn check(&mut self, x: f64) {
        self.checked += 1;
        let got = sin_cos(x);
        let want = reference(x);
        for (i, (g, w)) in [(got.0, want.0), (got.1, want.1)].into_iter().enumerate() {
            let d = ulps(g, w);
            if d > 0 {
                self.differing[i] += 1;
            }
            if d > self.worst[i].0 {
                self.worst[i] = (d, x);
            }
        }
        self.pending.push(x);
        if self.pending.len() == 4 {
            self.flush();
        }
    }

    /// The pending angles through the lanes (padded with the model's range).
    fn flush(&mut self) {
        if self.pending.is_empty() {
            return;
        }
        let mut x = [0.3, -1.2, 2.5, -3.0];
        x[..self.pending.len()].copy_from_slice(&self.pending);
        self.pending.clear();
        for path in [CodePath::Portable, CodePath::Avx2, CodePath::Detected] {
            let lanes = sin_cos_lanes_via(path, x);
            for (&x, lane) in x.iter().zip(lanes) {
                let scalar = sin_cos(x);
                let same = lane.0.to_bits() == scalar.0.to_bits()
                    && lane.1.to_bits() == scalar.1.to_bits();
                if !same && self.lane_mismatches.len() < 10 {
                    self.lane_mismatches.push((x, path, lane, scalar));
                }
            }
        }
    }
}

#[test]
fn sin_cos_is_within_one_ulp_of_glibc_and_the_lanes_are_sin_cos_bit_for_bit() {
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let mut t = Tally::default();
    for _ in 0..4_000_000 {
        t.check(rng.uniform(-2.0 * PI, 2.0 * PI));
    }
    for _ in 0..1_500_000 {
        t.check(rng.uniform(-131_072.0, 131_072.0));
    }
    for _ in 0..200_000 {
        t.check(rng.uniform(-1e7, 1e7));
    }
    // Small magnitudes down to the subnormals.
    for _ in 0..500_000 {
        let e = rng.uniform(-1074.0, 2.0);
        t.check(rng.uniform(-1.0, 1.0) * e.exp2());
    }
    // Any bit pattern: every exponent, NaN payloads, infinities; in chunks with the others.
    for _ in 0..500_000 {
        t.check(f64::from_bits(rng.bits()));
    }
    // Near every multiple of pi/2 up to 2^17 (|k| <= 83443), and odd multiples of pi/4.
    for k in -83_444i32..=83_444 {
        for x in neighbours(f64::from(k) * FRAC_PI_2, 24) {
            t.check(x);
        }
    }
    for k in -5_000i32..5_000 {
        for x in neighbours(f64::from(2 * k + 1) * FRAC_PI_4, 8) {
            t.check(x);
        }
    }
    // The kernel's bounds (2^-27, 2^17) and glibc's (2^-26, 0.855469, 2.426265), f64::MAX.
    for edge in [
        2f64.powi(-27),
        2f64.powi(-26),
        0.855469,
        2.426265,
        131_072.0,
        f64::MAX,
    ] {
        for x in neighbours(edge, 5000) {
            t.check(x);
            t.check(-x);
        }
    }
    for x in [
        0.0,
        -0.0,
        f64::from_bits(1),
        -f64::from_bits(1),
        f64::MIN_POSITIVE,
        -f64::MIN_POSITIVE,
        f64::MAX,
        f64::MIN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
        -f64::NAN,
    ] {
        t.check(x);
    }
    t.flush();
    eprintln!(
        "{} angles; largest distance from glibc: sin {} ulp (x = {:e}), cos {} ulp (x = {:e}); \
         values differing from glibc: {} sines, {} cosines",
        t.checked,
        t.worst[0].0,
        t.worst[0].1,
        t.worst[1].0,
        t.worst[1].1,
        t.differing[0],
        t.differing[1]
    );
    assert!(t.checked > 10_000_000, "{} angles", t.checked);
    assert!(
        t.worst[0].0 <= 1 && t.worst[1].0 <= 1,
        "more than 1 ulp from glibc: (ulps, x) of sin, cos: {:?}",
        t.worst
    );
    assert!(
        t.lane_mismatches.is_empty(),
        "the lanes differ from sin_cos at (x, path, lanes, sin_cos): {:?}",
        t.lane_mismatches
    );
}

#[test]
fn sin_cos_keeps_the_sign_of_zero_and_tiny_angles() {
    assert_eq!(sin_cos(0.0).0.to_bits(), 0.0f64.to_bits());
    assert_eq!(sin_cos(-0.0).0.to_bits(), (-0.0f64).to_bits());
    assert_eq!(sin_cos(0.0).1, 1.0);
    assert_eq!(sin_cos(-0.0).1, 1.0);
    for x in [1e-300, -1e-300, f64::from_bits(1), -1e-9, 7e-9] {
        assert_eq!(sin_cos(x), (x, 1.0), "x = {x:e}");
    }
    let lanes = sin_cos_lanes_via(CodePath::Detected, [-0.0, 0.0, -1e-310, 1e-10]);
    assert_eq!(lanes[0].0.to_bits(), (-0.0f64).to_bits());
    assert_eq!(lanes[1].0.to_bits(), 0.0f64.to_bits());
    assert_eq!(lanes[2], (-1e-310, 1.0));
    let (s, c) = sin_cos(0.7);
    assert!((s * s + c * c - 1.0).abs() < 1e-15);
    assert!(sin_cos(f64::INFINITY).0.is_nan() && sin_cos(f64::NAN).1.is_nan());
}

#[test]
fn sin_cos_has_the_symmetries_of_sine_and_cosine() {
    // Odd sine, even cosine: the reduction rounds k to nearest (ties to even) and the
    // polynomials are odd and even, so negating x negates sin and keeps cos, bit for bit.
    let mut rng = Rng(0x1234_5678_9ABC_DEF1);
    for _ in 0..200_000 {
        let x = rng.uniform(0.0, 131_072.0);
        let (s, c) = sin_cos(x);
        let (sn, cn) = sin_cos(-x);
        assert_eq!(
            (sn.to_bits(), cn.to_bits()),
            ((-s).to_bits(), c.to_bits()),
            "x = {x:e}"
        );
    }
}
