//! The error type of luz-lab: the libraries' errors passed through, the lab's own checks
//! (each message names the bad value and the rule), and context naming what was being
//! done when something failed.

/// Everything that can go wrong in an experiment or a gallery part.
#[derive(Debug, thiserror::Error)]
pub enum LabError {
    /// A file, memory or allocation failure (names the path, or the request and the limit).
    #[error(transparent)]
    Io(#[from] luz_io::IoError),
    /// Reading, segmenting or tracking a volume failed.
    #[error(transparent)]
    Surface(#[from] luz_surface::SurfaceError),
    /// A blob or lattice could not be built.
    #[error(transparent)]
    Blob(#[from] luz_blob::BlobError),
    /// A normal estimator failed.
    #[error(transparent)]
    Normals(#[from] luz_normals::NormalsError),
    /// A reconstruction failed.
    #[error(transparent)]
    Art(#[from] luz_art::ArtError),
    /// A diffraction pattern could not be made or written.
    #[error(transparent)]
    Fraunhofer(#[from] luz_fraunhofer::FraunhoferError),
    /// A polarization computation failed.
    #[error(transparent)]
    Polar(#[from] luz_polar::PolarError),
    /// A scene could not be built, rendered or written.
    #[error(transparent)]
    Trace(#[from] luz_trace::TraceError),
    /// A pipeline (dataset, fit, method, scene) failed.
    #[error(transparent)]
    Pipeline(#[from] luz_pipeline::PipelineError),
    /// A JSON record could not be written.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    /// An image could not be encoded.
    #[error(transparent)]
    Image(#[from] image::ImageError),
    /// A file could not be read or listed.
    #[error(transparent)]
    StdIo(#[from] std::io::Error),
    /// A check of the lab's own failed; the message names the value and the rule.
    #[error("{0}")]
    Check(String),
    /// Something that had to be there is missing (the message names it).
    #[error("{0}")]
    Missing(String),
    /// What was being done when `source` failed (shown as `context: source`).
    #[error("{context}")]
    Context {
        /// What was being done (a file, a step).
        context: String,
        /// The error.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync + 'static>,
    },
}

/// Result with [`LabError`].
pub type Result<T> = std::result::Result<T, LabError>;

/// The whole message of `error`: its own text and every source's, joined by `": "`.
pub fn message(error: &(dyn std::error::Error + 'static)) -> String {
    let mut text = error.to_string();
    let mut source = error.source();
    while let Some(e) = source {
        text.push_str(": ");
        text.push_str(&e.to_string());
        source = e.source();
    }
    text
}

/// Adds what was being done to an error, or names what an `Option` lacks.
pub trait Context<T> {
    /// Wraps the error (or the missing value) with `context`.
    fn context(self, context: impl std::fmt::Display) -> Result<T>;
    /// Wraps the error (or the missing value) with the text `f` makes, made only on failure.
    fn with_context<C: std::fmt::Display>(self, f: impl FnOnce() -> C) -> Result<T>;
}

impl<T, E: std::error::Error + Send + Sync + 'static> Context<T> for std::result::Result<T, E> {
    fn context(self, context: impl std::fmt::Display) -> Result<T> {
        self.map_err(|e| LabError::Context {
            context: context.to_string(),
            source: Box::new(e),
        })
    }

    fn with_context<C: std::fmt::Display>(self, f: impl FnOnce() -> C) -> Result<T> {
        self.map_err(|e| LabError::Context {
            context: f().to_string(),
            source: Box::new(e),
        })
    }
}

impl<T> Context<T> for Option<T> {
    fn context(self, context: impl std::fmt::Display) -> Result<T> {
        self.ok_or_else(|| LabError::Missing(context.to_string()))
    }

    fn with_context<C: std::fmt::Display>(self, f: impl FnOnce() -> C) -> Result<T> {
        self.ok_or_else(|| LabError::Missing(f().to_string()))
    }
}

/// A [`LabError::Check`] with a formatted message.
macro_rules! err {
    ($($arg:tt)+) => {
        $crate::error::LabError::Check(format!($($arg)+))
    };
}

/// Returns a [`LabError::Check`] with a formatted message.
macro_rules! bail {
    ($($arg:tt)+) => {
        return Err($crate::error::err!($($arg)+))
    };
}

/// Returns a [`LabError::Check`] with a formatted message unless the condition holds.
macro_rules! ensure {
    ($cond:expr, $($arg:tt)+) => {
        if !$cond {
            $crate::error::bail!($($arg)+);
        }
    };
}

pub(crate) use {bail, ensure, err};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_message_joins_the_context_and_its_sources() {
        let e: Result<()> = Err(std::io::Error::other("disk full")).context("writing a.csv");
        let e = e.unwrap_err();
        assert_eq!(e.to_string(), "writing a.csv");
        assert_eq!(message(&e), "writing a.csv: disk full");
        let missing: Result<u8> = None.context("no stats");
        assert_eq!(message(&missing.unwrap_err()), "no stats");
    }
}
