//! `trig::sin_cos` (glibc's `sincos` on Linux) against `f64::sin` and `f64::cos`, bit for bit:
//! the model's numbers do not depend on which of the two computes them.
//!
//! The reference calls `sin` and `cos` through opaque function pointers, so the optimiser
//! cannot merge them into the very `sincos` under test. About ten million angles: the model's
//! range (`|x| <= pi`) densely, `|x|` up to 1e6, the neighbourhoods of multiples of `pi/2` up to
//! `|x| = 3e4` (where argument reduction is hardest), the boundaries between glibc's
//! algorithms, random bit patterns (every exponent: subnormals, huge values, NaNs), and
//! `+-0`, the smallest subnormal, `f64::MAX`, the infinities and NaN.

use std::f64::consts::{FRAC_PI_2, PI};
use std::hint::black_box;

use footstrike_model::trig::sin_cos;

/// `(x.sin(), x.cos())` as two separate calls.
fn reference(x: f64) -> (f64, f64) {
    let sin: fn(f64) -> f64 = black_box(f64::sin);
    let cos: fn(f64) -> f64 = black_box(f64::cos);
    (sin(x), cos(x))
}

/// xorshift64: deterministic, no dependency.
struct Rng(u64);

impl Rng {
    fn bits(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.bits() >> 11) as f64 / (1u64 << 53) as f64)
    }
}

/// `x` and its `k` neighbours on either side (in units of the last place).
fn neighbours(x: f64, k: u64) -> impl Iterator<Item = f64> {
    let b = x.to_bits();
    (0..=2 * k).map(move |i| f64::from_bits(b.wrapping_add(i).wrapping_sub(k)))
}

/// An angle, `sin_cos` of it and the reference `(sin, cos)`.
type Mismatch = (f64, (f64, f64), (f64, f64));

#[derive(Default)]
struct Tally {
    checked: u64,
    mismatches: Vec<Mismatch>,
}

impl Tally {
    fn check(&mut self, x: f64) {
        self.checked += 1;
        let got = sin_cos(x);
        let want = reference(x);
        let same = |a: f64, b: f64| a.to_bits() == b.to_bits();
        if !(same(got.0, want.0) && same(got.1, want.1)) && self.mismatches.len() < 10 {
            self.mismatches.push((x, got, want));
        }
    }
}

#[test]
fn sin_cos_is_sin_and_cos_bit_for_bit() {
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let mut t = Tally::default();
    for _ in 0..4_000_000 {
        t.check(rng.uniform(-PI, PI));
    }
    for _ in 0..2_000_000 {
        t.check(rng.uniform(-1e6, 1e6));
    }
    // Small magnitudes down to the subnormals.
    for _ in 0..1_000_000 {
        let e = rng.uniform(-1074.0, 2.0);
        t.check(rng.uniform(-1.0, 1.0) * e.exp2());
    }
    // Any bit pattern: every exponent, NaN payloads, infinities.
    for _ in 0..1_000_000 {
        t.check(f64::from_bits(rng.bits()));
    }
    // Near multiples of pi/2.
    for k in -20_000i32..=20_000 {
        for x in neighbours(f64::from(k) * FRAC_PI_2, 24) {
            t.check(x);
        }
    }
    // Where glibc switches algorithms (2^-26, 0.855469, 2.426265, 105414350, 2^1024), and
    // the special values.
    for edge in [2f64.powi(-26), 0.855469, 2.426265, 105414350.0, f64::MAX] {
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
    assert!(t.checked > 10_000_000, "{} angles", t.checked);
    assert!(
        t.mismatches.is_empty(),
        "sin_cos differs from (sin, cos) at (x, sin_cos, (sin, cos)): {:?}",
        t.mismatches
    );
}

#[test]
fn sin_cos_keeps_the_sign_of_zero_and_the_identity() {
    assert_eq!(sin_cos(0.0).0.to_bits(), 0.0f64.to_bits());
    assert_eq!(sin_cos(-0.0).0.to_bits(), (-0.0f64).to_bits());
    assert_eq!(sin_cos(0.0).1, 1.0);
    let (s, c) = sin_cos(0.7);
    assert!((s * s + c * c - 1.0).abs() < 1e-15);
    assert!(sin_cos(f64::INFINITY).0.is_nan() && sin_cos(f64::NAN).1.is_nan());
}
