//! The crate's error type: every message names the bad value and the rule it broke.

/// Errors of aperture builders, transforms, colour composition and file output.
#[derive(Debug, thiserror::Error)]
pub enum FraunhoferError {
    /// A text specification (an aperture like `polygon:7:12`) that does not parse or
    /// breaks a rule.
    #[error("{spec:?}: {rule}")]
    BadSpec {
        /// The text given.
        spec: String,
        /// What is wrong with it.
        rule: String,
    },
    /// A parameter is outside its allowed range (or not finite).
    #[error("{name} = {value} is invalid: {rule}")]
    BadParameter {
        /// Parameter name.
        name: &'static str,
        /// The value given, formatted.
        value: String,
        /// The rule it broke.
        rule: &'static str,
    },
    /// A buffer does not hold width × height values.
    #[error("{what} has {got} values, expected {width} × {height} = {expected}")]
    SizeMismatch {
        /// What the buffer is.
        what: &'static str,
        /// Number of values given.
        got: usize,
        /// Expected width.
        width: usize,
        /// Expected height.
        height: usize,
        /// width × height.
        expected: usize,
    },
    /// An aperture does not match the transform it is given to.
    #[error("aperture is {got_w} × {got_h} but the transform was planned for {want_w} × {want_h}")]
    PlanMismatch {
        /// Aperture width.
        got_w: usize,
        /// Aperture height.
        got_h: usize,
        /// Planned width.
        want_w: usize,
        /// Planned height.
        want_h: usize,
    },
    /// An image file could not be read or written.
    #[error("image file {path}: {source}")]
    Image {
        /// The file.
        path: String,
        /// The decoder's or encoder's error.
        #[source]
        source: image::ImageError,
    },
    /// An OpenEXR file could not be written.
    #[error("EXR file {path}: {source}")]
    Exr {
        /// The file.
        path: String,
        /// The EXR writer's error.
        #[source]
        source: exr::error::Error,
    },
    /// A file, memory or allocation failure of the shared I/O layer (names the path, or
    /// the request, its bytes and the limit).
    #[error(transparent)]
    Resource(#[from] luz_io::IoError),
    /// The output file name has an extension no writer handles.
    #[error("output file {0:?} has an unsupported extension: use .png, .tga or .exr")]
    UnsupportedExtension(String),
}

/// Result with this crate's [`FraunhoferError`].
pub type Result<T> = std::result::Result<T, FraunhoferError>;

/// Builds an [`FraunhoferError::BadParameter`].
pub(crate) fn invalid(
    name: &'static str,
    value: impl std::fmt::Display,
    rule: &'static str,
) -> FraunhoferError {
    FraunhoferError::BadParameter {
        name,
        value: value.to_string(),
        rule,
    }
}
