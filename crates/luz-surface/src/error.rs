//! The error type of this crate: every fallible operation names the bad value and the rule.

use std::path::PathBuf;

/// Everything that can go wrong in luz-surface.
#[derive(Debug, thiserror::Error)]
pub enum SurfaceError {
    /// A file could not be opened, read or written.
    #[error("{path}: {error}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        error: std::io::Error,
    },
    /// Volume dimensions are zero, overflow, or do not match the data.
    #[error("bad dimensions {dims:?}: {rule}")]
    BadDims {
        /// The dimensions given (x, y, z).
        dims: [usize; 3],
        /// The rule they broke.
        rule: String,
    },
    /// A volume would need more memory than the machine has (or than addresses allow).
    #[error(
        "dimensions {dims:?} of {bytes_per_voxel}-byte voxels need {needed} bytes, more than the {limit} bytes of {kind}"
    )]
    TooLarge {
        /// The dimensions given (x, y, z).
        dims: [usize; 3],
        /// Bytes per voxel.
        bytes_per_voxel: usize,
        /// Bytes the volume would need (saturated at `u64::MAX`).
        needed: u64,
        /// The limit (available memory or address space left).
        limit: u64,
        /// Where the limit comes from.
        kind: luz_io::LimitKind,
    },
    /// The voxel spacing is not finite and positive.
    #[error("bad spacing {spacing:?}: every component must be finite and > 0")]
    BadSpacing {
        /// The spacing given.
        spacing: [f64; 3],
    },
    /// The origin is not finite.
    #[error("bad origin {origin:?}: every component must be finite")]
    BadOrigin {
        /// The origin given.
        origin: [f64; 3],
    },
    /// A voxel type name that is not supported.
    #[error(
        "unknown voxel type {name:?}: expected one of uint8, uint16, int16, float32, float64 (or their NRRD/numpy spellings)"
    )]
    UnknownType {
        /// The name found.
        name: String,
    },
    /// The data is shorter than the dimensions require.
    #[error("{what}: truncated data: expected {expected} bytes, found {found}")]
    Truncated {
        /// Which file or stream.
        what: String,
        /// Bytes required.
        expected: u64,
        /// Bytes present.
        found: u64,
    },
    /// The data is longer than the dimensions allow (likely wrong dims or type).
    #[error(
        "{what}: wrong size: expected {expected} bytes, found {}{found} (check dims and voxel type)",
        if *at_least { "at least " } else { "" }
    )]
    WrongSize {
        /// Which file or stream.
        what: String,
        /// Bytes required.
        expected: u64,
        /// Bytes present (counted up to a bound, see `at_least`).
        found: u64,
        /// Whether counting stopped at its bound (a stream longer than that).
        at_least: bool,
    },
    /// A header (NRRD or JSON sidecar) is malformed.
    #[error("{what}: bad header: {reason}")]
    BadHeader {
        /// Which file.
        what: String,
        /// What is wrong.
        reason: String,
    },
    /// No voxel of a label map has the label asked for.
    #[error("label {label}: no voxel has this label (the labels present: {present})")]
    NoLabel {
        /// The label asked for.
        label: i64,
        /// The labels the volume has (the first few).
        present: String,
    },
    /// A parameter outside its valid range.
    #[error("bad parameter {name} = {value}: {rule}")]
    BadParameter {
        /// Parameter name.
        name: &'static str,
        /// The value given, formatted.
        value: String,
        /// The rule it broke.
        rule: &'static str,
    },
    /// The default threshold cannot segment a constant volume: every voxel has one value.
    #[error(
        "the volume is constant (every voxel is {value}): the default threshold (midway between min and max) finds no surface; give a threshold"
    )]
    ConstantVolume {
        /// The one value of the volume.
        value: f64,
    },
    /// The volume holds no finite value (all NaN or infinite).
    #[error("the volume holds no finite value (all NaN or infinite): nothing to segment")]
    NoFiniteValue,
    /// The threshold selects no object voxel.
    #[error(
        "threshold {threshold} selects no voxel (object iff value >= threshold; the values lie in [{min}, {max}]): no surface"
    )]
    NoObject {
        /// The threshold used.
        threshold: f64,
        /// The smallest finite value.
        min: f64,
        /// The largest finite value.
        max: f64,
    },
    /// A header field over its limit (docs/limits.md gives each limit and its reason).
    #[error("{what}: {field} = {value} is over the limit {limit}: {reason}")]
    OverLimit {
        /// Which file.
        what: String,
        /// The field.
        field: &'static str,
        /// The value found.
        value: String,
        /// The limit.
        limit: String,
        /// Why the limit exists.
        reason: &'static str,
    },
    /// A file, memory or allocation failure of the shared I/O layer (names the path, or
    /// the request, its bytes and the limit). Plain operating-system errors on a file
    /// become [`SurfaceError::Io`].
    #[error(transparent)]
    Resource(luz_io::IoError),
    /// Normals passed to a writer do not match the mesh.
    #[error("{found} normals given for a mesh of {expected} vertices")]
    NormalCount {
        /// Vertices of the mesh.
        expected: usize,
        /// Normals given.
        found: usize,
    },
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, SurfaceError>;

impl From<luz_io::IoError> for SurfaceError {
    fn from(e: luz_io::IoError) -> Self {
        match e {
            luz_io::IoError::Io { path, source, .. } => SurfaceError::Io {
                path,
                error: source,
            },
            other => SurfaceError::Resource(other),
        }
    }
}

impl SurfaceError {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        SurfaceError::Io {
            path: path.into(),
            error: source,
        }
    }
}
