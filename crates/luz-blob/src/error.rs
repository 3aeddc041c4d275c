//! The error type of the crate.

/// Why a blob, lattice, table or expansion could not be built, naming the bad value and
/// the rule it broke.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BlobError {
    /// The blob order is outside the supported range.
    #[error("blob order m = {0} is not supported: m must be an integer in 0..={max}", max = crate::blob::MAX_ORDER)]
    Order(u32),
    /// A length or shape parameter is not a finite positive number.
    #[error("{name} = {value} is invalid: it must be finite and > 0")]
    NotPositive {
        /// Which parameter.
        name: &'static str,
        /// The value given.
        value: f64,
    },
    /// A parameter is finite and positive but beyond the range luz supports.
    #[error("{name} = {value} is out of range: it must be at most {max} ({reason})")]
    TooLarge {
        /// Which parameter.
        name: &'static str,
        /// The value given.
        value: f64,
        /// The largest value accepted.
        max: f64,
        /// Why the limit is there.
        reason: &'static str,
    },
    /// The blob radius is too small for the grid: no real α puts the first zero of the
    /// blob's Fourier transform on the nearest reciprocal lattice point.
    #[error(
        "a = {a} is too small for a {grid} grid of spacing {spacing} with m = {m}: the relation needs 2π·a·ρ > x₁ = {first_zero} (ρ = {rho}, the nearest reciprocal lattice distance)"
    )]
    RadiusTooSmall {
        /// Grid name.
        grid: &'static str,
        /// Grid spacing.
        spacing: f64,
        /// Blob radius given.
        a: f64,
        /// Blob order.
        m: u32,
        /// First positive zero of J_(m+3/2).
        first_zero: f64,
        /// Distance of the nearest non-zero reciprocal lattice point.
        rho: f64,
    },
    /// A table resolution is out of range.
    #[error("table resolution {0} is invalid: it must be in 2..=16777216 intervals")]
    Resolution(usize),
    /// An index is not a point of the lattice.
    #[error("index ({x}, {y}, {z}) is not a point of the {grid} lattice ({rule})")]
    NotALatticePoint {
        /// Index components.
        x: i32,
        /// Index components.
        y: i32,
        /// Index components.
        z: i32,
        /// Grid name.
        grid: &'static str,
        /// The membership rule.
        rule: &'static str,
    },
    /// A coefficient is NaN or infinite.
    #[error("coefficient {value} at index ({x}, {y}, {z}) is not finite")]
    Coefficient {
        /// Index components.
        x: i32,
        /// Index components.
        y: i32,
        /// Index components.
        z: i32,
        /// The value given.
        value: f64,
    },
    /// A sampling grid has a zero dimension or too many points.
    #[error("sampling grid {0:?} is invalid: every dimension must be ≥ 1 and the total ≤ 2^32")]
    Dimensions([usize; 3]),
}

/// Checks that `value` is finite and positive.
pub(crate) fn positive(name: &'static str, value: f64) -> Result<f64, BlobError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(BlobError::NotPositive { name, value })
    }
}
