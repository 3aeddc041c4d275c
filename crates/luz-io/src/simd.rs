//! The vector unit the workspace's kernels run on: one detection for every crate, and one
//! switch to force a lower level.
//!
//! [`SimdLevel::current`] is the widest level the CPU has, chosen once per process:
//! AVX-512 (F, BW and VL, on top of the AVX2 level's features), else AVX2 (with FMA and
//! the bit-count instructions POPCNT, LZCNT and BMI1 that luz-trace's traversal masks use),
//! else scalar. Each crate runs its widest kernels up to that level (luz-normals has
//! AVX-512 ones; luz-trace runs its AVX2 kernels on AVX-512 hosts).
//!
//! The environment variable [`SIMD_ENV`] (`LUZ_SIMD`) lowers the level: `avx512`, `avx2`
//! or `scalar` (never a wider level than the CPU has). [`NARROW_ENV`]
//! (`LUZ_TRACE_NARROW`, set to anything) is the older name for `LUZ_SIMD=scalar`.

use std::sync::OnceLock;

/// Environment variable that lowers the vector level: `avx512`, `avx2` or `scalar`.
pub const SIMD_ENV: &str = "LUZ_SIMD";

/// Environment variable that, set to any value, forces the scalar level (an alias of
/// `LUZ_SIMD=scalar`, kept for scripts that used it).
pub const NARROW_ENV: &str = "LUZ_TRACE_NARROW";

/// A vector level of the kernels, narrowest first.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum SimdLevel {
    /// Plain Rust, one lane at a time.
    Scalar,
    /// x86-64 AVX2 with FMA, POPCNT, LZCNT and BMI1: eight lanes per register.
    Avx2,
    /// x86-64 AVX-512 F, BW and VL (with the AVX2 level's features); runs the AVX2 kernels.
    Avx512,
}

impl SimdLevel {
    /// The widest level this CPU has.
    pub fn detected() -> SimdLevel {
        #[cfg(target_arch = "x86_64")]
        {
            let avx2 = std::is_x86_feature_detected!("avx2")
                && std::is_x86_feature_detected!("fma")
                && std::is_x86_feature_detected!("popcnt")
                && std::is_x86_feature_detected!("lzcnt")
                && std::is_x86_feature_detected!("bmi1");
            if avx2
                && std::is_x86_feature_detected!("avx512f")
                && std::is_x86_feature_detected!("avx512bw")
                && std::is_x86_feature_detected!("avx512vl")
            {
                return SimdLevel::Avx512;
            }
            if avx2 {
                return SimdLevel::Avx2;
            }
        }
        SimdLevel::Scalar
    }

    /// The level the kernels use: [`Self::detected`], lowered by `LUZ_SIMD` when it names
    /// a narrower level, or to scalar when `LUZ_TRACE_NARROW` is set. An unknown
    /// `LUZ_SIMD` value is reported once on standard error and ignored.
    pub fn current() -> SimdLevel {
        static LEVEL: OnceLock<SimdLevel> = OnceLock::new();
        *LEVEL.get_or_init(|| {
            let detected = SimdLevel::detected();
            let asked = match std::env::var(SIMD_ENV) {
                Ok(s) => SimdLevel::parse(&s).unwrap_or_else(|| {
                    eprintln!(
                        "warning: {SIMD_ENV}={s:?} is not one of avx512, avx2, scalar; using {}",
                        detected.name()
                    );
                    detected
                }),
                Err(_) => detected,
            };
            let asked = if std::env::var_os(NARROW_ENV).is_some() {
                SimdLevel::Scalar
            } else {
                asked
            };
            asked.min(detected)
        })
    }

    /// The level named `avx512`, `avx2` or `scalar` (case-insensitive).
    pub fn parse(s: &str) -> Option<SimdLevel> {
        match s.trim().to_ascii_lowercase().as_str() {
            "avx512" | "avx-512" => Some(SimdLevel::Avx512),
            "avx2" => Some(SimdLevel::Avx2),
            "scalar" | "none" => Some(SimdLevel::Scalar),
            _ => None,
        }
    }

    /// `avx512`, `avx2` or `scalar`.
    pub fn name(self) -> &'static str {
        match self {
            SimdLevel::Avx512 => "avx512",
            SimdLevel::Avx2 => "avx2",
            SimdLevel::Scalar => "scalar",
        }
    }

    /// Every level this CPU can run, narrowest first (for tests and benchmarks).
    pub fn available() -> Vec<SimdLevel> {
        let top = SimdLevel::detected();
        [SimdLevel::Scalar, SimdLevel::Avx2, SimdLevel::Avx512]
            .into_iter()
            .filter(|l| *l <= top)
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_back_and_levels_are_ordered() {
        for l in SimdLevel::available() {
            assert_eq!(SimdLevel::parse(l.name()), Some(l));
            assert!(l <= SimdLevel::detected());
        }
        assert_eq!(SimdLevel::parse(" AVX2 "), Some(SimdLevel::Avx2));
        assert_eq!(SimdLevel::parse("sse9"), None);
        assert!(SimdLevel::current() <= SimdLevel::detected());
        assert!(SimdLevel::Scalar < SimdLevel::Avx2 && SimdLevel::Avx2 < SimdLevel::Avx512);
    }
}
