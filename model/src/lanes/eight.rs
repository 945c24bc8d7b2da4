//! Eight `f64` lanes in one AVX-512 register (`__m512d`), each operation one AVX-512F
//! instruction (`vaddpd`, `vmulpd`, `vdivpd`, `vcmppd` into a mask register, `vblendmpd`,
//! ...), the per-lane truth values in a mask register (`__mmask8`).
//!
//! LLVM does not make this code from an array of eight `f64` (it turns the array's
//! hand-overs into gathers, scatters and mask moves), so the operations are the intrinsics
//! themselves.
//!
//! # Safety
//!
//! Every operation executes AVX-512F instructions: a value of [`F64x8`] may only be made and
//! used on a CPU that has AVX-512F, that is from code that [`crate::batch`] runs after
//! `is_x86_feature_detected!("avx512f")` (and which is compiled with the feature, so that the
//! intrinsics are inlined). The type is private to the crate for that reason.

use std::arch::x86_64::{
    __m512d, __mmask8, _CMP_GE_OQ, _CMP_GT_OQ, _CMP_LE_OQ, _CMP_LT_OQ, _mm512_abs_pd,
    _mm512_add_pd, _mm512_castpd_si512, _mm512_castsi512_pd, _mm512_cmp_pd_mask, _mm512_div_pd,
    _mm512_loadu_pd, _mm512_mask_blend_pd, _mm512_mul_pd, _mm512_set1_epi64, _mm512_set1_pd,
    _mm512_sub_pd, _mm512_test_epi64_mask, _mm512_xor_si512,
};
use std::ops::{Add, BitAnd, BitOr, BitXor, Div, Mul, Neg, Sub};

use super::{LaneMask, Lanes};

const LANES: usize = 8;

/// Eight `f64`, one per touchdown of a chunk.
#[derive(Clone, Copy)]
pub struct F64x8(__m512d);

/// A per-lane truth value: bit `l` for lane `l`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Mask8(__mmask8);

impl F64x8 {
    /// The lanes as an array: a read of the value's bytes, no instruction of its own, so that
    /// code not compiled for AVX-512 (a caller's callback, say) can take lanes out too.
    #[inline(always)]
    fn as_array(&self) -> &[f64; LANES] {
        // SAFETY: `__m512d` is 64 bytes holding eight f64, aligned at least as `[f64; 8]`.
        unsafe { &*(&self.0 as *const __m512d).cast::<[f64; LANES]>() }
    }

    #[inline(always)]
    fn from_array(a: [f64; LANES]) -> Self {
        // SAFETY: AVX-512F (module documentation); `a` holds eight f64.
        F64x8(unsafe { _mm512_loadu_pd(a.as_ptr()) })
    }
}

/// One AVX-512F intrinsic on the lanes (module documentation: the CPU has AVX-512F).
macro_rules! avx512 {
    ($e:expr) => {
        // SAFETY: AVX-512F (module documentation).
        unsafe { $e }
    };
}

impl Lanes for F64x8 {
    const N: usize = LANES;
    type Mask = Mask8;
    type Array<T: Copy> = [T; LANES];

    #[inline(always)]
    fn array<T: Copy>(mut f: impl FnMut(usize) -> T) -> [T; LANES] {
        [f(0), f(1), f(2), f(3), f(4), f(5), f(6), f(7)]
    }

    #[inline(always)]
    fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
        F64x8::from_array([f(0), f(1), f(2), f(3), f(4), f(5), f(6), f(7)])
    }

    #[inline(always)]
    fn load(v: &[f64]) -> Self {
        let v: &[f64; LANES] = v[..LANES].try_into().expect("eight values");
        // SAFETY: AVX-512F (module documentation); `v` holds eight f64.
        F64x8(unsafe { _mm512_loadu_pd(v.as_ptr()) })
    }

    #[inline(always)]
    fn splat(x: f64) -> Self {
        F64x8(avx512!(_mm512_set1_pd(x)))
    }

    #[inline(always)]
    fn lane(self, l: usize) -> f64 {
        self.as_array()[l]
    }

    #[inline(always)]
    fn quarter(self, q: usize) -> [f64; 4] {
        let a = self.as_array();
        [a[4 * q], a[4 * q + 1], a[4 * q + 2], a[4 * q + 3]]
    }

    #[inline(always)]
    fn abs(self) -> Self {
        F64x8(avx512!(_mm512_abs_pd(self.0)))
    }

    #[inline(always)]
    fn gt(self, other: Self) -> Mask8 {
        Mask8(avx512!(_mm512_cmp_pd_mask::<_CMP_GT_OQ>(self.0, other.0)))
    }

    #[inline(always)]
    fn lt(self, other: Self) -> Mask8 {
        Mask8(avx512!(_mm512_cmp_pd_mask::<_CMP_LT_OQ>(self.0, other.0)))
    }

    #[inline(always)]
    fn ge(self, other: Self) -> Mask8 {
        Mask8(avx512!(_mm512_cmp_pd_mask::<_CMP_GE_OQ>(self.0, other.0)))
    }

    #[inline(always)]
    fn le(self, other: Self) -> Mask8 {
        Mask8(avx512!(_mm512_cmp_pd_mask::<_CMP_LE_OQ>(self.0, other.0)))
    }

    #[inline(always)]
    fn bit_set(self, bit: u64) -> Mask8 {
        let bits = avx512!(_mm512_castpd_si512(self.0));
        Mask8(avx512!(_mm512_test_epi64_mask(
            bits,
            _mm512_set1_epi64(bit as i64)
        )))
    }

    #[inline(always)]
    fn select(mask: Mask8, a: Self, b: Self) -> Self {
        // vblendmpd takes the second operand where the mask bit is set.
        F64x8(avx512!(_mm512_mask_blend_pd(mask.0, b.0, a.0)))
    }
}

impl LaneMask for Mask8 {
    #[inline(always)]
    fn lane(self, l: usize) -> bool {
        self.0 & (1 << l) != 0
    }

    #[inline(always)]
    fn all(self) -> bool {
        self.0 == 0xff
    }

    #[inline(always)]
    fn quarter_all(self, q: usize) -> bool {
        (self.0 >> (4 * q)) & 0xf == 0xf
    }
}

impl BitAnd for Mask8 {
    type Output = Mask8;
    #[inline(always)]
    fn bitand(self, other: Mask8) -> Mask8 {
        Mask8(self.0 & other.0)
    }
}

impl BitOr for Mask8 {
    type Output = Mask8;
    #[inline(always)]
    fn bitor(self, other: Mask8) -> Mask8 {
        Mask8(self.0 | other.0)
    }
}

impl BitXor for Mask8 {
    type Output = Mask8;
    #[inline(always)]
    fn bitxor(self, other: Mask8) -> Mask8 {
        Mask8(self.0 ^ other.0)
    }
}

macro_rules! binary {
    ($trait:ident, $method:ident, $intrinsic:ident) => {
        impl $trait for F64x8 {
            type Output = F64x8;
            #[inline(always)]
            fn $method(self, other: F64x8) -> F64x8 {
                F64x8(avx512!($intrinsic(self.0, other.0)))
            }
        }
        impl $trait<f64> for F64x8 {
            type Output = F64x8;
            #[inline(always)]
            fn $method(self, other: f64) -> F64x8 {
                self.$method(F64x8::splat(other))
            }
        }
    };
}

binary!(Add, add, _mm512_add_pd);
binary!(Sub, sub, _mm512_sub_pd);
binary!(Mul, mul, _mm512_mul_pd);
binary!(Div, div, _mm512_div_pd);

impl Neg for F64x8 {
    type Output = F64x8;
    /// Flips the sign bit, as `-x` on `f64` does.
    #[inline(always)]
    fn neg(self) -> F64x8 {
        let bits = avx512!(_mm512_castpd_si512(self.0));
        let sign = avx512!(_mm512_set1_epi64(i64::MIN));
        F64x8(avx512!(_mm512_castsi512_pd(_mm512_xor_si512(bits, sign))))
    }
}
