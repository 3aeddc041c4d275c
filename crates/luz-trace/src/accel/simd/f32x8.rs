//! [`F32x8`]: eight `f32` lanes in one AVX2 register, with the few operations the shading
//! kernels use, each one instruction (so a kernel written with them computes what the
//! same intrinsics would, bit for bit).

use std::arch::x86_64::*;
use std::ops::{Add, BitAnd, BitOr, BitXor, Div, Mul, Sub};

/// Eight `f32` lanes in an AVX2 register; comparisons give masks of the same type (all
/// ones in the lanes where they hold).
///
/// A value exists only where AVX2 is available: every constructor is compiled for AVX2
/// (calling one elsewhere is `unsafe`), so the operations on a value may use AVX2.
#[derive(Clone, Copy, Debug)]
#[repr(transparent)]
pub(crate) struct F32x8(__m256);

impl F32x8 {
    /// `v` in every lane.
    #[inline]
    #[target_feature(enable = "avx2")]
    pub(crate) fn splat(v: f32) -> Self {
        F32x8(_mm256_set1_ps(v))
    }

    /// The lanes whose bits are `bits` in every lane (a mask, or an integer carried in
    /// float lanes).
    #[inline]
    #[target_feature(enable = "avx2")]
    pub(crate) fn splat_bits(bits: u32) -> Self {
        F32x8(_mm256_castsi256_ps(_mm256_set1_epi32(bits as i32)))
    }

    /// Zero in every lane.
    #[inline]
    #[target_feature(enable = "avx2")]
    pub(crate) fn zero() -> Self {
        F32x8(_mm256_setzero_ps())
    }

    /// The lanes of `a`.
    #[inline]
    #[target_feature(enable = "avx2")]
    pub(crate) fn load(a: &[f32; 8]) -> Self {
        // SAFETY: an unaligned load of eight floats from an array of eight.
        F32x8(unsafe { _mm256_loadu_ps(a.as_ptr()) })
    }

    /// Lane `k` of the result is 1 if byte `k` of `bytes` is not zero, else 0, as a mask
    /// (all ones or zero).
    #[inline]
    #[target_feature(enable = "avx2")]
    pub(crate) fn bytes_nonzero(bytes: &[u8; 8]) -> Self {
        // SAFETY: an unaligned load of eight bytes from an array of eight.
        let b = unsafe { _mm_loadl_epi64(bytes.as_ptr().cast()) };
        F32x8(_mm256_castsi256_ps(_mm256_cmpgt_epi32(
            _mm256_cvtepu8_epi32(b),
            _mm256_setzero_si256(),
        )))
    }

    /// Writes the lanes to `out`.
    #[inline(always)]
    pub(crate) fn store(self, out: &mut [f32; 8]) {
        // SAFETY: an unaligned store of eight floats into an array of eight; AVX2 is
        // available (a value exists).
        unsafe { _mm256_storeu_ps(out.as_mut_ptr(), self.0) }
    }

    /// The lanes as an array.
    #[inline(always)]
    pub(crate) fn to_array(self) -> [f32; 8] {
        let mut out = [0.0f32; 8];
        self.store(&mut out);
        out
    }

    /// The square root of each lane.
    #[inline(always)]
    pub(crate) fn sqrt(self) -> Self {
        // SAFETY: AVX2 is available (a value exists).
        F32x8(unsafe { _mm256_sqrt_ps(self.0) })
    }

    /// `maxps`: the larger lane, or `other`'s where either is NaN (so `x.max(0)` is 0 for
    /// a NaN `x`, as `f32::max(x, 0.0)`).
    #[inline(always)]
    pub(crate) fn max(self, other: Self) -> Self {
        // SAFETY: AVX2 is available (a value exists).
        F32x8(unsafe { _mm256_max_ps(self.0, other.0) })
    }

    /// The mask of the lanes where `self < other` (false for NaN).
    #[inline(always)]
    pub(crate) fn lt(self, other: Self) -> Self {
        // SAFETY: AVX2 is available (a value exists).
        F32x8(unsafe { _mm256_cmp_ps::<_CMP_LT_OQ>(self.0, other.0) })
    }

    /// The mask of the lanes where `self > other` (false for NaN).
    #[inline(always)]
    pub(crate) fn gt(self, other: Self) -> Self {
        // SAFETY: AVX2 is available (a value exists).
        F32x8(unsafe { _mm256_cmp_ps::<_CMP_GT_OQ>(self.0, other.0) })
    }

    /// The mask of the lanes where `self <= other` (false for NaN).
    #[inline(always)]
    pub(crate) fn le(self, other: Self) -> Self {
        // SAFETY: AVX2 is available (a value exists).
        F32x8(unsafe { _mm256_cmp_ps::<_CMP_LE_OQ>(self.0, other.0) })
    }

    /// The mask of the lanes where `self == other` (false for NaN).
    #[inline(always)]
    pub(crate) fn eq(self, other: Self) -> Self {
        // SAFETY: AVX2 is available (a value exists).
        F32x8(unsafe { _mm256_cmp_ps::<_CMP_EQ_OQ>(self.0, other.0) })
    }

    /// `!self & other`, bitwise.
    #[inline(always)]
    pub(crate) fn and_not(self, other: Self) -> Self {
        // SAFETY: AVX2 is available (a value exists).
        F32x8(unsafe { _mm256_andnot_ps(self.0, other.0) })
    }

    /// Lane by lane, `yes` where the mask `self` has its sign bit set, else `no`.
    #[inline(always)]
    pub(crate) fn select(self, yes: Self, no: Self) -> Self {
        // SAFETY: AVX2 is available (a value exists).
        F32x8(unsafe { _mm256_blendv_ps(no.0, yes.0, self.0) })
    }

    /// The lanes' sign bits, lane `k` in bit `k`.
    #[inline(always)]
    pub(crate) fn bitmask(self) -> u32 {
        // SAFETY: AVX2 is available (a value exists).
        unsafe { _mm256_movemask_ps(self.0) as u32 }
    }

    /// Writes the four rows `rows[r]` as eight columns of four: `out[k] = [rows[0][k],
    /// rows[1][k], rows[2][k], rows[3][k]]` (a 4 × 8 → 8 × 4 transpose).
    #[inline(always)]
    pub(crate) fn store_columns(rows: [Self; 4], out: &mut [[f32; 4]; 8]) {
        let [x, y, z, w] = rows.map(|r| r.0);
        // SAFETY: AVX2 is available (values exist); four unaligned 8-float stores fill the
        // 32 floats of `out`.
        unsafe {
            // Rows (x, y, z, w) of lanes 0..3 in the low halves, 4..7 in the high ones.
            let (xy_lo, xy_hi) = (_mm256_unpacklo_ps(x, y), _mm256_unpackhi_ps(x, y));
            let (zw_lo, zw_hi) = (_mm256_unpacklo_ps(z, w), _mm256_unpackhi_ps(z, w));
            let r0 = _mm256_shuffle_ps::<0x44>(xy_lo, zw_lo);
            let r1 = _mm256_shuffle_ps::<0xee>(xy_lo, zw_lo);
            let r2 = _mm256_shuffle_ps::<0x44>(xy_hi, zw_hi);
            let r3 = _mm256_shuffle_ps::<0xee>(xy_hi, zw_hi);
            let p = out.as_mut_ptr() as *mut f32;
            _mm256_storeu_ps(p, _mm256_permute2f128_ps::<0x20>(r0, r1));
            _mm256_storeu_ps(p.add(8), _mm256_permute2f128_ps::<0x20>(r2, r3));
            _mm256_storeu_ps(p.add(16), _mm256_permute2f128_ps::<0x31>(r0, r1));
            _mm256_storeu_ps(p.add(24), _mm256_permute2f128_ps::<0x31>(r2, r3));
        }
    }
}

macro_rules! lane_op {
    ($trait:ident, $method:ident, $intrinsic:ident) => {
        impl $trait for F32x8 {
            type Output = F32x8;
            #[inline(always)]
            fn $method(self, other: F32x8) -> F32x8 {
                // SAFETY: AVX2 is available (a value exists).
                F32x8(unsafe { $intrinsic(self.0, other.0) })
            }
        }
    };
}

lane_op!(Add, add, _mm256_add_ps);
lane_op!(Sub, sub, _mm256_sub_ps);
lane_op!(Mul, mul, _mm256_mul_ps);
lane_op!(Div, div, _mm256_div_ps);
lane_op!(BitAnd, bitand, _mm256_and_ps);
lane_op!(BitOr, bitor, _mm256_or_ps);
lane_op!(BitXor, bitxor, _mm256_xor_ps);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lanes_are_the_scalar_operations() {
        if !super::super::avx2_detected() {
            return;
        }
        let a = [1.0, -2.0, 3.5, f32::NAN, 0.0, -0.0, 7.25, 1e-3];
        let b = [2.0, -2.0, 0.5, 1.0, -1.0, 0.0, f32::INFINITY, 3.0];
        // SAFETY: the CPU has AVX2.
        let (x, y) = unsafe { (F32x8::load(&a), F32x8::load(&b)) };
        let sum = (x + y).to_array();
        let quot = (x / y).to_array();
        let max = x.max(y).to_array();
        // Equal bits, or both NaN (a NaN's payload is not specified).
        let same = |x: f32, y: f32| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan());
        for k in 0..8 {
            assert!(same(sum[k], a[k] + b[k]), "lane {k}");
            assert!(same(quot[k], a[k] / b[k]), "lane {k}");
            let m = if a[k] > b[k] { a[k] } else { b[k] };
            assert_eq!(max[k].to_bits(), m.to_bits());
            assert_eq!(x.lt(y).bitmask() >> k & 1 == 1, a[k] < b[k]);
            assert_eq!(x.le(y).bitmask() >> k & 1 == 1, a[k] <= b[k]);
        }
        let mut cols = [[0.0f32; 4]; 8];
        // SAFETY: the CPU has AVX2.
        let w = unsafe { F32x8::splat(9.0) };
        F32x8::store_columns([x, y, x + y, w], &mut cols);
        for k in 0..8 {
            assert_eq!(cols[k][1].to_bits(), b[k].to_bits());
            assert_eq!(cols[k][3], 9.0);
        }
    }
}
