//! Four `f64` lanes in one AVX register (`__m256d`), each operation one AVX instruction
//! (`vaddpd`, `vmulpd`, `vdivpd`, `vcmppd`, `vblendvpd`, ...), the per-lane truth values as
//! all-ones or all-zero lanes of a register (the form of a vector comparison's result).
//!
//! The same operations as [`super::four`]'s array, which LLVM compiles to AVX2 code where the
//! caller is compiled for it; but LLVM's vectoriser does not always keep the array's lanes in
//! one register (it split parts of the kernel into 128-bit halves and scalars), so the AVX2
//! path uses the intrinsics themselves.
//!
//! # Safety
//!
//! Every operation executes AVX (and for the bit test AVX2) instructions: a value of
//! [`F64x4Avx`] may only be made and used on a CPU that has AVX2, that is from code that
//! [`crate::batch`] runs after `is_x86_feature_detected!("avx2")` (and which is compiled with
//! the feature, so that the intrinsics are inlined). The type is private to the crate for
//! that reason.

use std::arch::x86_64::{
    __m256d, _CMP_GE_OQ, _CMP_GT_OQ, _CMP_LE_OQ, _CMP_LT_OQ, _mm256_add_pd, _mm256_and_pd,
    _mm256_andnot_pd, _mm256_blendv_pd, _mm256_castpd_si256, _mm256_castsi256_pd, _mm256_cmp_pd,
    _mm256_cmpeq_epi64, _mm256_div_pd, _mm256_loadu_pd, _mm256_movemask_pd, _mm256_mul_pd,
    _mm256_or_pd, _mm256_permute2f128_pd, _mm256_set_pd, _mm256_set1_epi64x, _mm256_set1_pd,
    _mm256_setzero_si256, _mm256_sub_pd, _mm256_unpackhi_pd, _mm256_unpacklo_pd, _mm256_xor_pd,
};
use std::ops::{Add, BitAnd, BitOr, BitXor, Div, Mul, Neg, Sub};

use super::{LaneMask, Lanes};

const LANES: usize = 4;

/// Four `f64`, one per touchdown of a chunk.
#[derive(Clone, Copy)]
pub struct F64x4Avx(__m256d);

/// A per-lane truth value: all bits of a lane set where true, none where false.
#[derive(Clone, Copy)]
pub struct Mask4Avx(__m256d);

/// AVX or AVX2 intrinsics on the lanes (module documentation: the CPU has AVX2).
macro_rules! avx {
    ($e:expr) => {
        // SAFETY: AVX2 (module documentation).
        unsafe { $e }
    };
}

impl F64x4Avx {
    /// The lanes as an array: a read of the value's bytes, no instruction of its own, so that
    /// code not compiled for AVX2 (a caller's callback, say) can take lanes out too.
    #[inline(always)]
    fn as_array(&self) -> &[f64; LANES] {
        // SAFETY: `__m256d` is 32 bytes holding four f64, aligned at least as `[f64; 4]`.
        unsafe { &*(&self.0 as *const __m256d).cast::<[f64; LANES]>() }
    }

    #[inline(always)]
    fn from_array(a: [f64; LANES]) -> Self {
        F64x4Avx(avx!(_mm256_loadu_pd(a.as_ptr())))
    }
}

impl Lanes for F64x4Avx {
    const N: usize = LANES;
    type Mask = Mask4Avx;
    type Array<T: Copy> = [T; LANES];

    #[inline(always)]
    fn array<T: Copy>(mut f: impl FnMut(usize) -> T) -> [T; LANES] {
        [f(0), f(1), f(2), f(3)]
    }

    #[inline(always)]
    fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
        F64x4Avx::from_array([f(0), f(1), f(2), f(3)])
    }

    #[inline(always)]
    fn load(v: &[f64]) -> Self {
        let v: &[f64; LANES] = v[..LANES].try_into().expect("four values");
        F64x4Avx(avx!(_mm256_loadu_pd(v.as_ptr())))
    }

    /// Four rows of the first four columns in four loads, turned into columns by a 4 x 4
    /// transpose (unpack the pairs of rows, then swap 128-bit halves); the fifth column
    /// from one value of each row.
    #[inline(always)]
    fn columns_of_five(rows: &[f64]) -> [Self; 5] {
        let rows: &[f64; 5 * LANES] = rows[..5 * LANES].try_into().expect("twenty values");
        // Rows 0 to 3: `[a0 a1 a2 a3]`, `[b0 ..]`, `[c0 ..]`, `[d0 ..]`; each load reads four
        // of the twenty values. (No `array::map`: its closure is not inlined into AVX2 code.)
        let a = avx!(_mm256_loadu_pd(rows[0..4].as_ptr()));
        let b = avx!(_mm256_loadu_pd(rows[5..9].as_ptr()));
        let c = avx!(_mm256_loadu_pd(rows[10..14].as_ptr()));
        let d = avx!(_mm256_loadu_pd(rows[15..19].as_ptr()));
        let ab_even = avx!(_mm256_unpacklo_pd(a, b)); // a0 b0 a2 b2
        let ab_odd = avx!(_mm256_unpackhi_pd(a, b)); // a1 b1 a3 b3
        let cd_even = avx!(_mm256_unpacklo_pd(c, d)); // c0 d0 c2 d2
        let cd_odd = avx!(_mm256_unpackhi_pd(c, d)); // c1 d1 c3 d3
        [
            F64x4Avx(avx!(_mm256_permute2f128_pd::<0x20>(ab_even, cd_even))),
            F64x4Avx(avx!(_mm256_permute2f128_pd::<0x20>(ab_odd, cd_odd))),
            F64x4Avx(avx!(_mm256_permute2f128_pd::<0x31>(ab_even, cd_even))),
            F64x4Avx(avx!(_mm256_permute2f128_pd::<0x31>(ab_odd, cd_odd))),
            F64x4Avx(avx!(_mm256_set_pd(rows[19], rows[14], rows[9], rows[4]))),
        ]
    }

    #[inline(always)]
    fn splat(x: f64) -> Self {
        F64x4Avx(avx!(_mm256_set1_pd(x)))
    }

    #[inline(always)]
    fn lane(self, l: usize) -> f64 {
        self.as_array()[l]
    }

    #[inline(always)]
    fn quarter(self, q: usize) -> [f64; 4] {
        debug_assert_eq!(q, 0);
        *self.as_array()
    }

    #[inline(always)]
    fn abs(self) -> Self {
        // Clears the sign bit, as f64::abs does.
        F64x4Avx(avx!(_mm256_andnot_pd(_mm256_set1_pd(-0.0), self.0)))
    }

    #[inline(always)]
    fn gt(self, other: Self) -> Mask4Avx {
        Mask4Avx(avx!(_mm256_cmp_pd::<_CMP_GT_OQ>(self.0, other.0)))
    }

    #[inline(always)]
    fn lt(self, other: Self) -> Mask4Avx {
        Mask4Avx(avx!(_mm256_cmp_pd::<_CMP_LT_OQ>(self.0, other.0)))
    }

    #[inline(always)]
    fn ge(self, other: Self) -> Mask4Avx {
        Mask4Avx(avx!(_mm256_cmp_pd::<_CMP_GE_OQ>(self.0, other.0)))
    }

    #[inline(always)]
    fn le(self, other: Self) -> Mask4Avx {
        Mask4Avx(avx!(_mm256_cmp_pd::<_CMP_LE_OQ>(self.0, other.0)))
    }

    #[inline(always)]
    fn bit_set(self, bit: u64) -> Mask4Avx {
        // (x & bit) == 0 per lane, then its complement.
        let masked = avx!(_mm256_and_pd(
            self.0,
            _mm256_castsi256_pd(_mm256_set1_epi64x(bit as i64))
        ));
        let clear = avx!(_mm256_cmpeq_epi64(
            _mm256_castpd_si256(masked),
            _mm256_setzero_si256()
        ));
        let all = avx!(_mm256_castsi256_pd(_mm256_set1_epi64x(-1)));
        Mask4Avx(avx!(_mm256_xor_pd(_mm256_castsi256_pd(clear), all)))
    }

    #[inline(always)]
    fn select(mask: Mask4Avx, a: Self, b: Self) -> Self {
        // vblendvpd takes the second operand where the lane's sign bit is set.
        F64x4Avx(avx!(_mm256_blendv_pd(b.0, a.0, mask.0)))
    }
}

impl LaneMask for Mask4Avx {
    #[inline(always)]
    fn lane(self, l: usize) -> bool {
        // SAFETY: `__m256d` is 32 bytes, four lanes of all-ones or all-zero bits.
        let bits = unsafe { &*(&self.0 as *const __m256d).cast::<[u64; LANES]>() };
        bits[l] != 0
    }

    #[inline(always)]
    fn all(self) -> bool {
        avx!(_mm256_movemask_pd(self.0)) == 0xf
    }

    #[inline(always)]
    fn quarter_all(self, q: usize) -> bool {
        debug_assert_eq!(q, 0);
        self.all()
    }
}

impl BitAnd for Mask4Avx {
    type Output = Mask4Avx;
    #[inline(always)]
    fn bitand(self, other: Mask4Avx) -> Mask4Avx {
        Mask4Avx(avx!(_mm256_and_pd(self.0, other.0)))
    }
}

impl BitOr for Mask4Avx {
    type Output = Mask4Avx;
    #[inline(always)]
    fn bitor(self, other: Mask4Avx) -> Mask4Avx {
        Mask4Avx(avx!(_mm256_or_pd(self.0, other.0)))
    }
}

impl BitXor for Mask4Avx {
    type Output = Mask4Avx;
    #[inline(always)]
    fn bitxor(self, other: Mask4Avx) -> Mask4Avx {
        Mask4Avx(avx!(_mm256_xor_pd(self.0, other.0)))
    }
}

macro_rules! binary {
    ($trait:ident, $method:ident, $intrinsic:ident) => {
        impl $trait for F64x4Avx {
            type Output = F64x4Avx;
            #[inline(always)]
            fn $method(self, other: F64x4Avx) -> F64x4Avx {
                F64x4Avx(avx!($intrinsic(self.0, other.0)))
            }
        }
        impl $trait<f64> for F64x4Avx {
            type Output = F64x4Avx;
            #[inline(always)]
            fn $method(self, other: f64) -> F64x4Avx {
                self.$method(F64x4Avx::splat(other))
            }
        }
    };
}

binary!(Add, add, _mm256_add_pd);
binary!(Sub, sub, _mm256_sub_pd);
binary!(Mul, mul, _mm256_mul_pd);
binary!(Div, div, _mm256_div_pd);

impl Neg for F64x4Avx {
    type Output = F64x4Avx;
    /// Flips the sign bit, as `-x` on `f64` does.
    #[inline(always)]
    fn neg(self) -> F64x4Avx {
        F64x4Avx(avx!(_mm256_xor_pd(self.0, _mm256_set1_pd(-0.0))))
    }
}
