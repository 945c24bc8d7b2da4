//! Lanes: the arithmetic of several touchdowns at once for [`crate::batch`] and
//! [`crate::trig`].
//!
//! [`Lanes`] is what the batched kernel needs of a vector of `f64`: every operation acts on
//! each lane on its own with the IEEE 754 operation of the scalar code (`+ - * /`, negation,
//! `abs`, comparisons, bit tests, selection), so that a lane's result is bit for bit what the
//! same expression gives on `f64`. Nothing is fused (Rust never contracts `a * b + c` into a
//! fused multiply-add, and no operation here asks for one) or reassociated. Three kinds:
//!
//! * [`F64x4`] ([`four`]): four lanes as a plain array, the portable code (SSE2 pairs on
//!   x86-64).
//! * [`F64x4Avx`] ([`avx2`], x86-64 only): four lanes in one AVX register, each operation one
//!   AVX or AVX2 instruction.
//! * [`F64x8`] ([`eight`], x86-64 only): eight lanes in one AVX-512 register, each operation
//!   one AVX-512F instruction.
//!
//! Both register types are the intrinsics themselves rather than arrays that LLVM vectorises:
//! from arrays, LLVM made slower code (for AVX-512 gathers, scatters and mask moves; for AVX2
//! parts of the kernel in 128-bit halves and scalars).

use std::ops::{Add, BitAnd, BitOr, BitXor, Div, Mul, Neg, Sub};

#[cfg(target_arch = "x86_64")]
pub(crate) mod avx2;
#[cfg(target_arch = "x86_64")]
pub(crate) mod eight;
pub(crate) mod four;

#[cfg(target_arch = "x86_64")]
pub(crate) use avx2::F64x4Avx;
#[cfg(target_arch = "x86_64")]
pub(crate) use eight::F64x8;
pub(crate) use four::F64x4;

/// A vector of [`Lanes::N`] `f64`, one per touchdown of a chunk, with the scalar operations
/// lane by lane (see the module documentation).
pub(crate) trait Lanes:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
{
    /// Number of lanes, a multiple of 4.
    const N: usize;
    /// A per-lane truth value.
    type Mask: LaneMask;
    /// `N` values of `T`, one per lane.
    type Array<T: Copy>: Copy + AsRef<[T]>;

    /// `[f(0), f(1), .., f(N - 1)]`, called in that order.
    fn array<T: Copy>(f: impl FnMut(usize) -> T) -> Self::Array<T>;
    /// `f(l)` in lane `l`, called for `l = 0, 1, ..` in order.
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self;

    /// `v[l]` in lane `l`: the first `N` values of `v`.
    ///
    /// # Panics
    /// If `v` has fewer than `N` values.
    #[inline(always)]
    fn load(v: &[f64]) -> Self {
        let v = &v[..Self::N];
        Self::from_fn(|l| v[l])
    }

    /// The five columns of `N` rows of five values laid out row after row: lane `l` of column
    /// `j` is `rows[5 l + j]`.
    ///
    /// # Panics
    /// If `rows` has fewer than `5 N` values.
    #[inline(always)]
    fn columns_of_five(rows: &[f64]) -> [Self; 5] {
        let rows = &rows[..5 * Self::N];
        [
            Self::from_fn(|l| rows[5 * l]),
            Self::from_fn(|l| rows[5 * l + 1]),
            Self::from_fn(|l| rows[5 * l + 2]),
            Self::from_fn(|l| rows[5 * l + 3]),
            Self::from_fn(|l| rows[5 * l + 4]),
        ]
    }
    /// The same value in every lane.
    fn splat(x: f64) -> Self;
    /// Lane `l`.
    fn lane(self, l: usize) -> f64;
    /// Lanes `4 q .. 4 q + 4`.
    fn quarter(self, q: usize) -> [f64; 4];
    /// `|x|` per lane ([`f64::abs`]: clears the sign bit).
    fn abs(self) -> Self;
    /// `x > y` per lane (false where either is NaN).
    fn gt(self, other: Self) -> Self::Mask;
    /// `x < y` per lane (false where either is NaN).
    fn lt(self, other: Self) -> Self::Mask;
    /// `x >= y` per lane (false where either is NaN).
    fn ge(self, other: Self) -> Self::Mask;
    /// `x <= y` per lane (false where either is NaN).
    fn le(self, other: Self) -> Self::Mask;
    /// Per lane: whether `x.to_bits() & bit` is nonzero (for a bit of an integer held in the
    /// significand, as [`crate::trig`] holds the quadrant).
    fn bit_set(self, bit: u64) -> Self::Mask;
    /// `if mask { a } else { b }` per lane.
    fn select(mask: Self::Mask, a: Self, b: Self) -> Self;

    /// [`f64::is_finite`] per lane: `|x| < inf`.
    #[inline(always)]
    fn is_finite(self) -> Self::Mask {
        self.abs().lt(Self::splat(f64::INFINITY))
    }
}

/// A per-lane truth value of [`Lanes`].
pub(crate) trait LaneMask:
    Copy + BitAnd<Output = Self> + BitOr<Output = Self> + BitXor<Output = Self>
{
    /// Lane `l`.
    fn lane(self, l: usize) -> bool;
    /// Whether every lane is true.
    fn all(self) -> bool;
    /// Whether lanes `4 q .. 4 q + 4` are all true.
    fn quarter_all(self, q: usize) -> bool;
}
