//! Sine and cosine of one angle together: the only trigonometry of the mass matrix (eq. 2) and
//! the contact Jacobian (eq. 4).
//!
//! [`sin_cos`] on one `f64` and its lane form for [`crate::batch`] are generic functions
//! (`kernel`, and `short` for the angles of a leg), instantiated for `f64` and for the batch's
//! lanes (four, `F64x4` and `F64x4Avx`, and eight in AVX-512 registers, `F64x8`): the same
//! IEEE 754 operations (plain `+ - *`, no fused multiply-add, no reassociation) in the same
//! order, so a lane's result is the scalar one bit for bit by construction (`short` is the
//! kernel's result bit for bit where it applies, so a lane that takes the kernel because
//! another lane of its chunk is out of `short`'s range still has the scalar value).
//! `model/tests/model/trig.rs` checks it anyway, and the batch tests check the whole model
//! through both paths.
//!
//! ## The maths
//!
//! For `2^-27 <= |x| <= 2^17` (the model's angles lie within `|x| <= 2 pi`):
//!
//! * **Reduction** (Cody & Waite). `k = round(x 2/pi)` (by adding and subtracting
//!   `1.5 * 2^52`, which also leaves `k mod 4` in the low bits of the significand), then
//!   `r = x - k pi/2` with `pi/2 = P1 + P2 + P3`: `P1` and `P2` have 36 significant bits, so
//!   that `k P1` and `k P2` are exact for `|k| < 2^17`, and `P3` is the rest rounded to 53 bits
//!   (`|pi/2 - P1 - P2 - P3| < 5.3e-40`). `x - k P1` is exact (Sterbenz: `x` and `k P1` are
//!   within a factor 2 of each other, or `k = 0`); its difference with `k P2` is computed
//!   exactly as a sum of two doubles (Knuth's two-sum), and `k P3` is subtracted from the low
//!   part. The reduced angle is the double-double `r = hi + lo`, `|lo| <= ulp(hi)/2`,
//!   `|hi| <= pi/4` (plus a few ulps where `x 2/pi` rounds across a half-integer). Its relative
//!   error is below `2^-60` over every double in the range: the doubles nearest to `k pi/2`
//!   come within `6.2e-19` of it (`x = 45.553093477052`, `k = 29`); the error's main terms,
//!   `|k| 5.3e-40` (the truncated `pi/2`) and `2^-53 |k P3|` (the rounding of `k P3`), add up
//!   to at most `2^-60.9 |r|` for the double nearest to `k pi/2`, for every `k` of the range
//!   (computed for each `k` with 80-digit arithmetic), and the other roundings of the low part
//!   are of order `2^-53 |lo| <= 2^-106 |hi|`.
//! * **Polynomials** on `|r| <= pi/4`, in `z = hi^2`: `sin r = hi + hi^3 S(z) + lo (1 - z/2)`
//!   and `cos r = 1 - z/2 + z^2 C(z) - hi lo`, with `S` and `C` of degree 5, minimax (Remez
//!   exchange, relative error, each coefficient refitted after rounding the previous ones to
//!   `f64`): `|hi + hi^3 S(z) - sin hi| <= 2^-57.9 |sin hi|` and
//!   `|1 - z/2 + z^2 C(z) - cos hi| <= 2^-63.9 cos hi`. `1 - z/2` is summed with its rounding
//!   error (`(1 - w) - z/2` is exact for `w = 1 - z/2 >= 1/2`).
//! * **Quadrant**: with `n = k mod 4`, `(sin x, cos x)` is `(s, c)`, `(c, -s)`, `(-s, -c)` or
//!   `(-c, s)` for `n = 0, 1, 2, 3`, chosen per lane by masks.
//! * **Short form** for `2^-27 <= |x| <= 0.785` (every angle of the recorded touchdowns in
//!   `data/gait/`, within `|x| <= 0.72`): there `|x| 2/pi < 1/2`, so `k = +0`, and the reduction
//!   gives `hi = x` and `lo = +0` exactly with quadrant 0. The terms in `lo` then add a signed
//!   zero to a nonzero value, which changes nothing, so `sin x = x + x^3 S(z)` and `cos x =
//!   (1 - z/2) + z^2 C(z)` (with the rounding error of `1 - z/2`) give the full kernel's values
//!   bit for bit with about 40 fewer operations; the lanes take it when all their angles are in
//!   its range. `the_short_form_is_the_kernel_bit_for_bit_on_its_range` (a unit test of this
//!   module) checks this on about five million angles of the range, both signs.
//! * `|x| < 2^-27`: `(x, 1)`, the correctly rounded values (`|x|^3/6 < ulp(x)/2`,
//!   `x^2/2 < 2^-54`); this keeps the sign of `-0.0`.
//! * Everything else (`|x| > 2^17`, the infinities, NaN) goes to the C library: glibc's `sincos`
//!   on Linux with glibc, [`f64::sin_cos`] elsewhere; the lanes hand such a lane to the scalar
//!   function.
//!
//! ## What holds
//!
//! Measured against glibc's `sin` and `cos` over about fifteen million angles by
//! `model/tests/model/trig.rs` (`cargo test --release -p footstrike-model --test model trig --
//! --nocapture` prints the largest distance and the counts): the model's range `|x| <= 2 pi`
//! densely, `|x| <= 2^17` uniformly, the 24 doubles either side of every multiple of `pi/2` up
//! to `2^17` (where the reduction cancels most), tiny and subnormal angles, the bounds `2^-27`
//! and `2^17`, `+-0`, the infinities and NaN. Every sine and cosine is within 1 ulp of glibc's
//! (distance of the bit patterns as ordered integers; about 1.3% of the sines and of the
//! cosines differ from glibc's, by that 1 ulp), and the lane form, on the portable code path,
//! on AVX2 and on AVX-512 (where the CPU has them), equals [`sin_cos`] bit for bit on all of
//! them. `sin(-0.0)` is `-0.0`.
//!
//! The coefficients, the per-`k` reduction bound and a comparison with exact values (at most
//! 0.76 ulp from the exact sine and cosine on 184 000 angles; glibc's at most 0.51) come from
//! `model/tools/trig_remez.py`, `trig_reduction_bound.py` and `trig_exact_error.py` (Python
//! with mpmath; not part of the tests).

use std::ops::{Add, BitXor, Mul, Neg, Sub};

use crate::batch::CodePath;
use crate::lanes::{F64x4, LaneMask, Lanes};
#[cfg(target_arch = "x86_64")]
use crate::lanes::{F64x4Avx, F64x8};

/// `(sin x, cos x)`, within 1 ulp of glibc's `sin` and `cos` (see the module documentation);
/// `(x, 1.0)` for `|x| < 2^-27`, the C library's values for `|x| > 2^17`, infinities and NaN.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    let a = x.abs();
    if (TINY..=SMALL).contains(&a) {
        short(x)
    } else if a <= BOUND {
        kernel(x)
    } else {
        libm(x)
    }
}

/// [`sin_cos`] of the lanes' angles, lane by lane bit for bit [`sin_cos`].
#[inline(always)]
pub(crate) fn sin_cos_lanes<V: Lanes>(x: V) -> (V, V) {
    let a = x.abs();
    if (a.ge(V::splat(TINY)) & a.le(V::splat(SMALL))).all() {
        return short(x);
    }
    let (s, c) = kernel(x);
    if a.le(V::splat(BOUND)).all() {
        (s, c)
    } else {
        out_of_range(x, s, c)
    }
}

/// The lanes whose angle is outside the kernel's range, from the C library as in [`sin_cos`].
#[cold]
#[inline(never)]
fn out_of_range<V: Lanes>(x: V, s: V, c: V) -> (V, V) {
    let pairs = V::array(|l| {
        let xl = x.lane(l);
        if xl.abs() <= BOUND {
            (s.lane(l), c.lane(l))
        } else {
            libm(xl)
        }
    });
    let pairs = pairs.as_ref();
    (V::from_fn(|l| pairs[l].0), V::from_fn(|l| pairs[l].1))
}

/// The four-lane form on a chosen code path, for the tests: `[(sin, cos); 4]`.
/// [`CodePath::Detected`] takes the eight AVX-512 lanes (the four angles twice) where the CPU
/// has AVX-512F, as the batch does.
#[doc(hidden)]
pub fn sin_cos_lanes_via(path: CodePath, x: [f64; 4]) -> [(f64, f64); 4] {
    #[cfg(target_arch = "x86_64")]
    {
        if path == CodePath::Detected && std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU has AVX-512F (just checked).
            let both = unsafe { lanes_avx512(x) };
            return [0, 1, 2, 3].map(|l| {
                let bits = |(s, c): (f64, f64)| (s.to_bits(), c.to_bits());
                assert_eq!(
                    bits(both[l]),
                    bits(both[l + 4]),
                    "a lane depends on another"
                );
                both[l]
            });
        }
        if path != CodePath::Portable && std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (just checked).
            return unsafe { lanes_avx2(x) };
        }
    }
    let _ = path;
    lanes(x)
}

#[inline(always)]
fn lanes(x: [f64; 4]) -> [(f64, f64); 4] {
    let (s, c) = sin_cos_lanes(F64x4::from_fn(|l| x[l]));
    [0, 1, 2, 3].map(|l| (s.lane(l), c.lane(l)))
}

/// # Safety
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn lanes_avx2(x: [f64; 4]) -> [(f64, f64); 4] {
    let (s, c) = sin_cos_lanes(F64x4Avx::from_fn(|l| x[l]));
    [0, 1, 2, 3].map(|l| (s.lane(l), c.lane(l)))
}

/// `x` twice in eight lanes.
///
/// # Safety
/// The CPU must support AVX-512F.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn lanes_avx512(x: [f64; 4]) -> [(f64, f64); 8] {
    let (s, c) = sin_cos_lanes(F64x8::from_fn(|l| x[l % 4]));
    [0, 1, 2, 3, 4, 5, 6, 7].map(|l| (s.lane(l), c.lane(l)))
}

/// Largest `|x|` of the kernel: `|k| <= 2^17 2/pi + 1 < 2^17` keeps `k P1`, `k P2` exact.
const BOUND: f64 = 131_072.0;
/// Largest `|x|` of [`short`]: `|x| 2/pi <= 0.49976 < 1/2`, so `k = 0`.
const SMALL: f64 = 0.785;
/// Below this, `(x, 1.0)`.
const TINY: f64 = 7.450_580_596_923_828e-9; // 2^-27
/// `1.5 * 2^52`: `(y + SHIFT) - SHIFT` is `y` rounded to the nearest integer for `|y| < 2^51`.
const SHIFT: f64 = 6_755_399_441_055_744.0;
/// `2/pi` rounded to `f64`.
const TWO_OVER_PI: f64 = f64::from_bits(0x3fe4_5f30_6dc9_c883);
/// `pi/2` truncated to 36 significant bits, `1.5707963267923333`.
const P1: f64 = f64::from_bits(0x3ff9_21fb_5444_0000);
/// `pi/2 - P1` truncated to 36 significant bits, `2.5633441515839558e-12`.
const P2: f64 = f64::from_bits(0x3d86_8c23_4c4c_0000);
/// `pi/2 - P1 - P2` rounded to `f64`, `1.0562999066987428e-23`.
const P3: f64 = f64::from_bits(0x3b29_8a2e_0370_7345);
/// `S(z) = S0 + S1 z + ... + S5 z^5`, `sin r ~ r + r^3 S(r^2)` on `|r| <= pi/4`.
const S: [f64; 6] = [
    f64::from_bits(0xbfc5_5555_5555_5548), // -0.1666666666666663
    f64::from_bits(0x3f81_1111_1110_f730), // 0.00833333333332184
    f64::from_bits(0xbf2a_01a0_19be_9217), // -0.00019841269829358528
    f64::from_bits(0x3ec7_1de3_5552_b526), // 2.755731353851421e-06
    f64::from_bits(0xbe5a_e5e4_b83e_3879), // -2.5050734389245277e-08
    f64::from_bits(0x3de5_d8b5_5940_e6c9), // 1.589543328791097e-10
];
/// `C(z) = C0 + C1 z + ... + C5 z^5`, `cos r ~ 1 - r^2/2 + r^4 C(r^2)` on `|r| <= pi/4`.
const C: [f64; 6] = [
    f64::from_bits(0x3fa5_5555_5555_554b), // 0.041666666666666595
    f64::from_bits(0xbf56_c16c_16c1_5013), // -0.0013888888888873338
    f64::from_bits(0x3efa_01a0_19c8_ed07), // 2.480158728899748e-05
    f64::from_bits(0xbe92_7e4f_7f14_10db), // -2.755731421529914e-07
    f64::from_bits(0x3e21_ee9d_b8e2_ef60), // 2.0875705115002216e-09
    f64::from_bits(0xbda8_fa65_e911_bece), // -1.1358732776766011e-11
];

/// What [`kernel`] needs of a number type: `f64`, or [`F64x4`] lane by lane with the same
/// operations.
trait Real:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Neg<Output = Self>
{
    type Mask: Copy + BitXor<Output = Self::Mask>;
    fn splat(x: f64) -> Self;
    fn abs(self) -> Self;
    fn lt(self, other: Self) -> Self::Mask;
    fn bit_set(self, bit: u64) -> Self::Mask;
    fn select(mask: Self::Mask, a: Self, b: Self) -> Self;
}

impl Real for f64 {
    type Mask = bool;
    #[inline(always)]
    fn splat(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn lt(self, other: Self) -> bool {
        self < other
    }
    #[inline(always)]
    fn bit_set(self, bit: u64) -> bool {
        self.to_bits() & bit != 0
    }
    #[inline(always)]
    fn select(mask: bool, a: Self, b: Self) -> Self {
        if mask { a } else { b }
    }
}

/// The lanes, each with its own operations (the same as on `f64`, [`crate::lanes`]).
impl<V: Lanes> Real for V {
    type Mask = V::Mask;
    #[inline(always)]
    fn splat(x: f64) -> Self {
        <V as Lanes>::splat(x)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        <V as Lanes>::abs(self)
    }
    #[inline(always)]
    fn lt(self, other: Self) -> V::Mask {
        <V as Lanes>::lt(self, other)
    }
    #[inline(always)]
    fn bit_set(self, bit: u64) -> V::Mask {
        <V as Lanes>::bit_set(self, bit)
    }
    #[inline(always)]
    fn select(mask: V::Mask, a: Self, b: Self) -> Self {
        <V as Lanes>::select(mask, a, b)
    }
}

/// `(sin x, cos x)` for `|x| <= BOUND` (meaningless values beyond, NaN included; the callers
/// replace them): the reduction, the polynomials and the quadrant of the module documentation.
#[inline(always)]
fn kernel<V: Real>(x: V) -> (V, V) {
    let c = V::splat;
    // k = round(x 2/pi); t keeps k mod 4 in its lowest significand bits.
    let t = x * c(TWO_OVER_PI) + c(SHIFT);
    let k = t - c(SHIFT);
    // x - k pi/2 = hi + lo.
    let r = x - k * c(P1);
    let w = k * c(P2);
    let a = r - w;
    let b = a - r;
    let a_err = (r - (a - b)) - (w + b);
    let tail = a_err - k * c(P3);
    let hi = a + tail;
    let lo = (a - hi) + tail;

    let z = hi * hi;
    let half_z = c(0.5) * z;
    // sin: hi + hi^3 S(z) + lo (1 - z/2).
    let ps = c(S[0]) + z * (c(S[1]) + z * (c(S[2]) + z * (c(S[3]) + z * (c(S[4]) + z * c(S[5])))));
    let sin_r = hi + (lo + (z * hi * ps - half_z * lo));
    // cos: (1 - z/2) + z^2 C(z) - hi lo, 1 - z/2 with its rounding error.
    let pc = c(C[0]) + z * (c(C[1]) + z * (c(C[2]) + z * (c(C[3]) + z * (c(C[4]) + z * c(C[5])))));
    let one_minus = c(1.0) - half_z;
    let cos_r = one_minus + (((c(1.0) - one_minus) - half_z) + (z * z * pc - hi * lo));

    // Quadrant n = k mod 4: (s, c), (c, -s), (-s, -c), (-c, s).
    let odd = t.bit_set(1);
    let second = t.bit_set(2);
    let s1 = V::select(odd, cos_r, sin_r);
    let c1 = V::select(odd, sin_r, cos_r);
    let sin = V::select(second, -s1, s1);
    let cos = V::select(odd ^ second, -c1, c1);

    let tiny = x.abs().lt(c(TINY));
    (V::select(tiny, x, sin), V::select(tiny, c(1.0), cos))
}

/// [`kernel`] for `TINY <= |x| <= SMALL`, bit for bit: there `k = +0`, so the reduction gives
/// `hi = x` and `lo = +0` exactly and the quadrant is 0; what is left of the kernel's
/// expressions are the polynomials, without the terms in `lo`, which add a signed zero to a
/// nonzero value (see the module documentation).
#[inline(always)]
fn short<V: Real>(x: V) -> (V, V) {
    let c = V::splat;
    let z = x * x;
    let half_z = c(0.5) * z;
    let ps = c(S[0]) + z * (c(S[1]) + z * (c(S[2]) + z * (c(S[3]) + z * (c(S[4]) + z * c(S[5])))));
    let sin = x + z * x * ps;
    let pc = c(C[0]) + z * (c(C[1]) + z * (c(C[2]) + z * (c(C[3]) + z * (c(C[4]) + z * c(C[5])))));
    let one_minus = c(1.0) - half_z;
    let cos = one_minus + (((c(1.0) - one_minus) - half_z) + z * z * pc);
    (sin, cos)
}

/// The C library's sine and cosine, for the angles outside the kernel's range.
#[inline(never)]
fn libm(x: f64) -> (f64, f64) {
    imp::sin_cos(x)
}

#[cfg(all(target_os = "linux", target_env = "gnu"))]
mod imp {
    unsafe extern "C" {
        /// glibc's `void sincos(double x, double *sin, double *cos)` (libm, which the Rust
        /// standard library links on this target).
        fn sincos(x: f64, sin: *mut f64, cos: *mut f64);
    }

    #[inline]
    pub fn sin_cos(x: f64) -> (f64, f64) {
        let (mut s, mut c) = (0.0, 0.0);
        // SAFETY: `sincos` writes one f64 through each pointer, both valid and distinct; it
        // has no other effect (it may set errno for an infinite argument, as `sin` does).
        unsafe { sincos(x, &mut s, &mut c) };
        (s, c)
    }
}

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
mod imp {
    #[inline]
    pub fn sin_cos(x: f64) -> (f64, f64) {
        x.sin_cos()
    }
}

#[cfg(test)]
mod tests {
    use super::{SMALL, TINY, kernel, short};

    /// The angles of the short form's range: its bounds and their neighbours, a dense even
    /// sweep, and every binade from `TINY` up, each with random significands (both signs).
    fn short_range() -> Vec<f64> {
        let mut xs = Vec::new();
        for bound in [TINY, SMALL] {
            let b = bound.to_bits();
            xs.extend((b - 64..=b + 64).map(f64::from_bits));
        }
        let n = 2_000_000;
        xs.extend((0..=n).map(|i| TINY + (SMALL - TINY) * (i as f64 / n as f64)));
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let (lo, hi) = (TINY.to_bits() >> 52, SMALL.to_bits() >> 52);
        for exponent in lo..=hi {
            for _ in 0..20_000 {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                xs.push(f64::from_bits(exponent << 52 | state >> 12));
            }
        }
        let negatives: Vec<f64> = xs.iter().map(|x| -x).collect();
        xs.extend(negatives);
        xs
    }

    #[test]
    fn the_short_form_is_the_kernel_bit_for_bit_on_its_range() {
        let mut checked = 0;
        for x in short_range() {
            if !(TINY..=SMALL).contains(&x.abs()) {
                continue;
            }
            let bits = |(s, c): (f64, f64)| (s.to_bits(), c.to_bits());
            assert_eq!(bits(short(x)), bits(kernel(x)), "x = {x:e}");
            checked += 1;
        }
        assert!(checked > 4_000_000, "{checked} angles");
    }
}
