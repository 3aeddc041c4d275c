//! The vector unit luz-normals' kernels run on: luz-io's one detection for the workspace
//! ([`SimdLevel`]), and its one switch to force a level.
//!
//! [`SimdLevel::current`] is the widest level the CPU has (AVX-512 F/BW/VL, else AVX2 with
//! FMA and the bit-count instructions, else scalar), lowered by the environment variable [`SIMD_ENV`] (`LUZ_SIMD`): set it
//! to `avx512`, `avx2` or `scalar` to run a narrower path (never a wider one than the CPU
//! has). Every level gives bit-identical sums (crate::lanes), so the switch changes only
//! the speed.

pub use luz_io::{SIMD_ENV, SimdLevel};
