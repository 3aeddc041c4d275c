//! The vector unit luz-trace runs on: one detection for the crate, one switch to force a
//! lower level, and [`F32x8`], the eight-lane type of the shading kernels.
//!
//! [`SimdLevel::current`] is the widest level the CPU has, chosen once per process:
//! AVX-512 (F, BW and VL, on top of the AVX2 level's features), else AVX2 (with FMA and
//! the bit-count instructions POPCNT, LZCNT and BMI1 that the traversal's masks use), else
//! scalar. luz-trace has no AVX-512 kernels yet, so an AVX-512 host runs the AVX2 ones.
//!
//! The environment variable [`SIMD_ENV`] (`LUZ_SIMD`) lowers the level: `avx512`, `avx2`
//! or `scalar` (never a wider level than the CPU has). [`NARROW_ENV`]
//! (`LUZ_TRACE_NARROW`, set to anything) is the older name for `LUZ_SIMD=scalar`. At the
//! scalar level every kernel runs one lane at a time: the BVH walk uses obvhs's 4-wide
//! node test and one triangle test per primitive, and the shading code (camera rays,
//! sample draws, light samples, gains) its plain loops.

#[cfg(target_arch = "x86_64")]
mod f32x8;

#[cfg(target_arch = "x86_64")]
pub(crate) use f32x8::F32x8;

pub use luz_io::{NARROW_ENV, SIMD_ENV, SimdLevel};

/// True if the kernels run in AVX2 lanes ([`SimdLevel::current`] is AVX2 or wider): the
/// one gate of every eight-wide kernel of the crate.
#[inline]
pub(crate) fn avx2() -> bool {
    SimdLevel::current() >= SimdLevel::Avx2
}

/// True if this CPU has the AVX2 level, whatever the switch says (for tests that compare
/// the eight-wide kernels with the scalar ones).
#[cfg(test)]
pub(crate) fn avx2_detected() -> bool {
    SimdLevel::detected() >= SimdLevel::Avx2
}
