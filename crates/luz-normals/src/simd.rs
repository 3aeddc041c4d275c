//! The vector unit luz-normals' kernels run on: one detection for the crate, and one
//! switch to force a level.
//!
//! [`SimdLevel::current`] is the widest level the CPU has (AVX-512 F/BW/VL, else AVX2 with
//! FMA, else scalar), lowered by the environment variable [`SIMD_ENV`] (`LUZ_SIMD`): set it
//! to `avx512`, `avx2` or `scalar` to run a narrower path (never a wider one than the CPU
//! has). Every level gives bit-identical sums (crate::lanes), so the switch changes only
//! the speed.

use std::sync::OnceLock;

/// Environment variable that lowers the vector level: `avx512`, `avx2` or `scalar`.
pub const SIMD_ENV: &str = "LUZ_SIMD";

/// A vector level of the kernels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum SimdLevel {
    /// Plain Rust, the same lane arithmetic one lane at a time.
    Scalar,
    /// x86-64 AVX2 with FMA: eight lanes per register.
    Avx2,
    /// x86-64 AVX-512 F, BW and VL: sixteen lanes per register.
    Avx512,
}

impl SimdLevel {
    /// The widest level this CPU has.
    pub fn detected() -> SimdLevel {
        #[cfg(target_arch = "x86_64")]
        {
            if std::is_x86_feature_detected!("avx512f")
                && std::is_x86_feature_detected!("avx512bw")
                && std::is_x86_feature_detected!("avx512vl")
            {
                return SimdLevel::Avx512;
            }
            if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
                return SimdLevel::Avx2;
            }
        }
        SimdLevel::Scalar
    }

    /// The level the kernels use: [`Self::detected`], lowered by `LUZ_SIMD` when it names
    /// a narrower level. An unknown value is reported once on standard error and ignored.
    pub fn current() -> SimdLevel {
        static LEVEL: OnceLock<SimdLevel> = OnceLock::new();
        *LEVEL.get_or_init(|| {
            let detected = SimdLevel::detected();
            match std::env::var(SIMD_ENV) {
                Ok(s) => match SimdLevel::parse(&s) {
                    Some(asked) => asked.min(detected),
                    None => {
                        eprintln!(
                            "warning: {SIMD_ENV}={s:?} is not one of avx512, avx2, scalar; using {}",
                            detected.name()
                        );
                        detected
                    }
                },
                Err(_) => detected,
            }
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
    }
}
