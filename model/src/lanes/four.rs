//! Four `f64` lanes as a plain array: the portable lanes, which LLVM compiles to SSE2 pairs
//! on x86-64 (the AVX2 path has lanes of its own, [`super::avx2`]).

use std::ops::{Add, BitAnd, BitOr, BitXor, Div, Mul, Neg, Sub};

use super::{LaneMask, Lanes};

const LANES: usize = 4;

/// Four `f64`, one per touchdown of a chunk.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(32))]
pub struct F64x4(pub [f64; LANES]);

/// A per-lane truth value: all bits set where true, none where false (the form of a vector
/// comparison's result).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Mask4([u64; LANES]);

impl F64x4 {
    #[inline(always)]
    fn zip(self, other: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        let (a, b) = (self.0, other.0);
        F64x4([f(a[0], b[0]), f(a[1], b[1]), f(a[2], b[2]), f(a[3], b[3])])
    }

    #[inline(always)]
    fn test(self, other: Self, f: impl Fn(f64, f64) -> bool) -> Mask4 {
        let (a, b) = (self.0, other.0);
        let bits = |t: bool| if t { u64::MAX } else { 0 };
        Mask4([
            bits(f(a[0], b[0])),
            bits(f(a[1], b[1])),
            bits(f(a[2], b[2])),
            bits(f(a[3], b[3])),
        ])
    }
}

impl Lanes for F64x4 {
    const N: usize = LANES;
    type Mask = Mask4;
    type Array<T: Copy> = [T; LANES];

    #[inline(always)]
    fn array<T: Copy>(mut f: impl FnMut(usize) -> T) -> [T; LANES] {
        [f(0), f(1), f(2), f(3)]
    }

    #[inline(always)]
    fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
        F64x4([f(0), f(1), f(2), f(3)])
    }

    #[inline(always)]
    fn splat(x: f64) -> Self {
        F64x4([x; LANES])
    }

    #[inline(always)]
    fn lane(self, l: usize) -> f64 {
        self.0[l]
    }

    #[inline(always)]
    fn quarter(self, q: usize) -> [f64; 4] {
        debug_assert_eq!(q, 0);
        self.0
    }

    #[inline(always)]
    fn abs(self) -> Self {
        let a = self.0;
        F64x4([a[0].abs(), a[1].abs(), a[2].abs(), a[3].abs()])
    }

    #[inline(always)]
    fn gt(self, other: Self) -> Mask4 {
        self.test(other, |a, b| a > b)
    }

    #[inline(always)]
    fn lt(self, other: Self) -> Mask4 {
        self.test(other, |a, b| a < b)
    }

    #[inline(always)]
    fn ge(self, other: Self) -> Mask4 {
        self.test(other, |a, b| a >= b)
    }

    #[inline(always)]
    fn le(self, other: Self) -> Mask4 {
        self.test(other, |a, b| a <= b)
    }

    #[inline(always)]
    fn bit_set(self, bit: u64) -> Mask4 {
        let a = self.0;
        let test = |x: f64| if x.to_bits() & bit != 0 { u64::MAX } else { 0 };
        Mask4([test(a[0]), test(a[1]), test(a[2]), test(a[3])])
    }

    #[inline(always)]
    fn select(mask: Mask4, a: Self, b: Self) -> Self {
        let (m, a, b) = (mask.0, a.0, b.0);
        let pick = |m: u64, a: f64, b: f64| f64::from_bits((a.to_bits() & m) | (b.to_bits() & !m));
        F64x4([
            pick(m[0], a[0], b[0]),
            pick(m[1], a[1], b[1]),
            pick(m[2], a[2], b[2]),
            pick(m[3], a[3], b[3]),
        ])
    }
}

impl LaneMask for Mask4 {
    #[inline(always)]
    fn lane(self, l: usize) -> bool {
        self.0[l] != 0
    }

    #[inline(always)]
    fn all(self) -> bool {
        let m = self.0;
        (m[0] & m[1] & m[2] & m[3]) != 0
    }

    #[inline(always)]
    fn quarter_all(self, q: usize) -> bool {
        debug_assert_eq!(q, 0);
        self.all()
    }
}

impl BitAnd for Mask4 {
    type Output = Mask4;
    #[inline(always)]
    fn bitand(self, other: Mask4) -> Mask4 {
        let (a, b) = (self.0, other.0);
        Mask4([a[0] & b[0], a[1] & b[1], a[2] & b[2], a[3] & b[3]])
    }
}

impl BitOr for Mask4 {
    type Output = Mask4;
    #[inline(always)]
    fn bitor(self, other: Mask4) -> Mask4 {
        let (a, b) = (self.0, other.0);
        Mask4([a[0] | b[0], a[1] | b[1], a[2] | b[2], a[3] | b[3]])
    }
}

impl BitXor for Mask4 {
    type Output = Mask4;
    #[inline(always)]
    fn bitxor(self, other: Mask4) -> Mask4 {
        let (a, b) = (self.0, other.0);
        Mask4([a[0] ^ b[0], a[1] ^ b[1], a[2] ^ b[2], a[3] ^ b[3]])
    }
}

macro_rules! binary {
    ($trait:ident, $method:ident, $op:tt) => {
        impl $trait for F64x4 {
            type Output = F64x4;
            #[inline(always)]
            fn $method(self, other: F64x4) -> F64x4 {
                self.zip(other, |a, b| a $op b)
            }
        }
        impl $trait<f64> for F64x4 {
            type Output = F64x4;
            #[inline(always)]
            fn $method(self, other: f64) -> F64x4 {
                self.zip(F64x4::splat(other), |a, b| a $op b)
            }
        }
    };
}

binary!(Add, add, +);
binary!(Sub, sub, -);
binary!(Mul, mul, *);
binary!(Div, div, /);

impl Neg for F64x4 {
    type Output = F64x4;
    #[inline(always)]
    fn neg(self) -> F64x4 {
        let a = self.0;
        F64x4([-a[0], -a[1], -a[2], -a[3]])
    }
}
