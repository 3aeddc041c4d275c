//! The error type of luz-pipeline: the method crates' errors, passed through, and the
//! pipeline's own checks, each naming the bad value and the rule.

use std::path::PathBuf;

/// Everything that can go wrong in a pipeline.
#[derive(Debug, thiserror::Error)]
pub enum PipelineError {
    /// Reading, segmenting or tracking a volume failed.
    #[error(transparent)]
    Surface(#[from] luz_surface::SurfaceError),
    /// A normal estimator failed.
    #[error(transparent)]
    Normals(#[from] luz_normals::NormalsError),
    /// A reconstruction failed.
    #[error(transparent)]
    Art(#[from] luz_art::ArtError),
    /// A blob or expansion could not be built.
    #[error(transparent)]
    Blob(#[from] luz_blob::BlobError),
    /// A scene could not be built or rendered.
    #[error(transparent)]
    Trace(#[from] luz_trace::TraceError),
    /// A parameter (an option, a scene-file field, a method name) is out of its range.
    #[error("{name} = {value}: {rule}")]
    BadParameter {
        /// The parameter, as the user wrote it (`--lambda`, `shapes[2].threshold`).
        name: String,
        /// The value given.
        value: String,
        /// The rule it broke.
        rule: String,
    },
    /// A size (a side, a count, a reach) is over a documented limit.
    #[error("{name} = {value}: {rule}")]
    OverLimit {
        /// What is too large, as the user wrote it (`array`, `radius`).
        name: String,
        /// The value given.
        value: String,
        /// The limit and why it exists.
        rule: String,
    },
    /// A tracked volume has no surface.
    #[error("{what} has no surface: {why}")]
    NoSurface {
        /// The volume (a file name or a phantom label).
        what: String,
        /// Why (no object voxel, …).
        why: String,
    },
    /// A file could not be read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
}

impl PipelineError {
    /// An [`PipelineError::BadParameter`] for `name = value` breaking `rule`.
    pub fn invalid(
        name: impl Into<String>,
        value: impl std::fmt::Display,
        rule: impl Into<String>,
    ) -> Self {
        PipelineError::BadParameter {
            name: name.into(),
            value: value.to_string(),
            rule: rule.into(),
        }
    }
}

impl PipelineError {
    /// An [`PipelineError::OverLimit`] for `name = value` over the limit `rule` states.
    pub fn over_limit(
        name: impl Into<String>,
        value: impl std::fmt::Display,
        rule: impl Into<String>,
    ) -> Self {
        PipelineError::OverLimit {
            name: name.into(),
            value: value.to_string(),
            rule: rule.into(),
        }
    }
}

/// Result with [`PipelineError`].
pub type Result<T> = std::result::Result<T, PipelineError>;
