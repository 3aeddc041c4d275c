//! Errors of the tracer: scene building, scene files, meshes and image output.

use std::path::PathBuf;

/// Everything that can go wrong while building, loading or writing a scene or image.
#[derive(Debug, thiserror::Error)]
pub enum TraceError {
    /// A file could not be read: missing, not a regular file (a FIFO, a device), longer
    /// than its limit or beyond the memory; the message names the path.
    #[error("{field}: {message}")]
    Read {
        /// The key or argument that named the file (`shapes[2].file`).
        field: String,
        /// The path.
        path: PathBuf,
        /// What went wrong (luz-io's message, which names the path).
        message: String,
    },
    /// A scene value breaks a rule; `field` is the path of the value (e.g. `shapes[2].radius`).
    #[error("{field}: {value} is invalid: {rule}")]
    BadParameter {
        /// Where the value sits (scene-file path or builder argument name).
        field: String,
        /// The offending value, formatted.
        value: String,
        /// The rule it broke.
        rule: String,
    },
    /// A name refers to nothing (e.g. an unknown material name).
    #[error("{field}: unknown {kind} `{name}` (known: {known})")]
    Unknown {
        /// Where the reference sits.
        field: String,
        /// What kind of thing was referenced.
        kind: &'static str,
        /// The name used.
        name: String,
        /// The names that exist.
        known: String,
    },
    /// A file could not be read or written.
    #[error("{field}: cannot access `{path}`: {source}")]
    Io {
        /// The field or argument that named the file.
        field: String,
        /// The path.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A scene file does not parse (the message names the line and the field).
    #[error("scene file `{path}`: {message}")]
    Parse {
        /// The scene file.
        path: PathBuf,
        /// The parser's message.
        message: String,
    },
    /// An OBJ file could not be loaded.
    #[error("{field}: cannot load mesh `{path}`: {message}")]
    Mesh {
        /// The field that named the file.
        field: String,
        /// The path.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// A shape type that a caller's [`crate::scene_file::ShapeExtension`] builds failed.
    #[error("{field}: {message}")]
    Extension {
        /// Where the shape sits (e.g. `shapes[2]`).
        field: String,
        /// What went wrong, from the extension.
        message: String,
    },
    /// A scene-file value has the wrong type or shape, or a required key is missing;
    /// `field` is the key's path (e.g. `shapes[2].smooth`).
    #[error("{field}: {message}")]
    Schema {
        /// The key's path.
        field: String,
        /// What is wrong and what was expected.
        message: String,
    },
    /// An image could not be decoded or encoded.
    #[error("{field}: image `{path}`: {message}")]
    Image {
        /// The field or argument that named the file.
        field: String,
        /// The path.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
}

impl TraceError {
    /// Shorthand for [`TraceError::BadParameter`].
    pub fn invalid(field: impl Into<String>, value: impl std::fmt::Display, rule: &str) -> Self {
        TraceError::BadParameter {
            field: field.into(),
            value: value.to_string(),
            rule: rule.into(),
        }
    }
}

impl TraceError {
    /// The error of reading `path`, named by `field`, from luz-io's error: the
    /// operating system's errors (a missing file, no permission) as [`TraceError::Io`],
    /// luz-io's refusals (not a regular file, too long, beyond the memory) as
    /// [`TraceError::Read`].
    pub fn read(field: impl Into<String>, path: &std::path::Path, e: luz_io::IoError) -> Self {
        match e {
            luz_io::IoError::Io { source, .. } => TraceError::Io {
                field: field.into(),
                path: path.to_path_buf(),
                source,
            },
            other => TraceError::Read {
                field: field.into(),
                path: path.to_path_buf(),
                message: other.to_string(),
            },
        }
    }
}

/// Result alias of the crate.
pub type Result<T> = std::result::Result<T, TraceError>;

/// Checks that a value is finite and strictly positive.
pub(crate) fn positive(field: &str, v: f32) -> Result<f32> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(TraceError::invalid(field, v, "must be finite and > 0"))
    }
}

/// Checks that a value is finite and non-negative.
pub(crate) fn non_negative(field: &str, v: f32) -> Result<f32> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(TraceError::invalid(field, v, "must be finite and >= 0"))
    }
}

/// Checks that every component of a colour is finite and non-negative.
pub(crate) fn check_colour(field: &str, c: glam::Vec3) -> Result<glam::Vec3> {
    if c.is_finite() && c.min_element() >= 0.0 {
        Ok(c)
    } else {
        Err(TraceError::invalid(
            field,
            format!("{c:?}"),
            "every component must be finite and >= 0",
        ))
    }
}

/// Checks that a vector is finite.
pub(crate) fn finite(field: &str, v: glam::Vec3) -> Result<glam::Vec3> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(TraceError::invalid(
            field,
            format!("{v:?}"),
            "must be finite",
        ))
    }
}

/// Checks that a vector is finite and not (nearly) zero; returns it normalised.
pub(crate) fn direction(field: &str, v: glam::Vec3) -> Result<glam::Vec3> {
    if v.is_finite() && v.length_squared() > 1e-20 {
        Ok(v.normalize())
    } else {
        Err(TraceError::invalid(
            field,
            format!("{v:?}"),
            "must be a finite, non-zero vector",
        ))
    }
}
