//! The error type of the crate.

/// Everything that can go wrong in luz-polar. Each variant names the bad value and the
/// rule it broke.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PolarError {
    /// A parameter is outside its allowed range (or not finite).
    #[error("{name} = {value} is invalid: {rule}")]
    BadParameter {
        /// Parameter name.
        name: &'static str,
        /// The value given.
        value: f64,
        /// The rule it broke.
        rule: &'static str,
    },
    /// A text specification (an element like `linear-polarizer:30`, an index like
    /// `0.18+3.42i`) that does not parse or breaks a rule.
    #[error("{spec:?}: {rule}")]
    BadSpec {
        /// The text given.
        spec: String,
        /// What is wrong with it.
        rule: String,
    },
    /// A relative refractive index that cannot describe an interface.
    #[error("relative index eta = {re}{im:+}i is invalid: {rule}")]
    InvalidEta {
        /// Real part given.
        re: f64,
        /// Imaginary part given.
        im: f64,
        /// The rule it broke.
        rule: &'static str,
    },
    /// A direction or axis vector that is zero, not finite, or degenerate.
    #[error("{name} = {value:?} is invalid: {rule}")]
    InvalidVector {
        /// Vector name.
        name: &'static str,
        /// The value given.
        value: [f64; 3],
        /// The rule it broke.
        rule: &'static str,
    },
    /// Two frames that must share a propagation direction do not.
    #[error(
        "propagation directions differ: expected {expected:?}, found {found:?} \
         (a Stokes vector can only be rotated into a frame with the same direction)"
    )]
    DirectionMismatch {
        /// Direction required.
        expected: [f64; 3],
        /// Direction found.
        found: [f64; 3],
    },
    /// Two frames that must be equal (same direction and same horizontal axis) are not.
    #[error(
        "reference frames differ: expected x axis {expected_x:?} along {expected_dir:?}, \
         found x axis {found_x:?} along {found_dir:?} (rotate with `rotate_to` first)"
    )]
    FrameMismatch {
        /// Direction of the frame required.
        expected_dir: [f64; 3],
        /// Horizontal axis of the frame required.
        expected_x: [f64; 3],
        /// Direction of the frame found.
        found_dir: [f64; 3],
        /// Horizontal axis of the frame found.
        found_x: [f64; 3],
    },
    /// A Stokes vector that is not physical (s₀ < |s⃗| beyond the tolerance).
    #[error(
        "Stokes vector {value:?} is not physical: s0 must be >= sqrt(s1^2+s2^2+s3^2) (excess {excess:e})"
    )]
    NonPhysicalStokes {
        /// The vector (s₀, s₁, s₂, s₃).
        value: [f64; 4],
        /// By how much |s⃗| exceeds s₀.
        excess: f64,
    },
    /// An image buffer whose length does not match its width × height.
    #[error("image of {width} x {height} pixels needs {expected} values, got {len}")]
    ImageSize {
        /// Values given.
        len: usize,
        /// Width given.
        width: usize,
        /// Height given.
        height: usize,
        /// width × height (saturating).
        expected: usize,
    },
    /// A Mueller matrix that cannot be decomposed (e.g. a singular ideal polarizer).
    #[error("Mueller matrix cannot be decomposed: {reason}")]
    NotDecomposable {
        /// Why.
        reason: &'static str,
    },
}

/// Shorthand for results of this crate.
pub type Result<T> = std::result::Result<T, PolarError>;

pub(crate) fn check_finite(name: &'static str, value: f64) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(PolarError::BadParameter {
            name,
            value,
            rule: "must be finite",
        })
    }
}
