//! The error type of luz-io: a path, or a request with its bytes and the limit it broke.

use crate::memory::LimitKind;
use std::path::PathBuf;

/// Everything that can go wrong in luz-io. Every variant names the file, or the request,
/// the bytes and the limit.
#[derive(Debug, thiserror::Error)]
pub enum IoError {
    /// An operation on a file failed; `action` says which ("open", "write", "rename"…).
    #[error("cannot {action} {path}: {source}")]
    Io {
        /// What was being done: "open", "read", "create", "write", "rename", ….
        action: &'static str,
        /// The file (the final target for writes, never the temporary).
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// A directory was given where a file is needed.
    #[error("{path} is a directory, expected a file")]
    IsDirectory {
        /// The path.
        path: PathBuf,
    },
    /// A FIFO, socket or device was given where a regular file is needed.
    #[error("{path} is {kind}, expected a regular file")]
    NotARegularFile {
        /// The path.
        path: PathBuf,
        /// What it is ("a named pipe (FIFO)", "a character device", …).
        kind: &'static str,
    },
    /// A file is longer than the reader accepts.
    #[error("{path} is longer than the {limit} bytes ({}) accepted for it", human(*limit))]
    TooLong {
        /// The path.
        path: PathBuf,
        /// The largest accepted length in bytes.
        limit: u64,
    },
    /// A file exists where a directory is needed.
    #[error("{path} exists and is not a directory")]
    NotADirectory {
        /// The path.
        path: PathBuf,
    },
    /// An output path is the same file as an input.
    #[error(
        "output {output} is the same file as the input {input}: refusing to overwrite an input (choose another output path)"
    )]
    OutputIsInput {
        /// The output path as given.
        output: PathBuf,
        /// The input path as given.
        input: PathBuf,
    },
    /// A request needs more memory than is available.
    #[error(
        "{what} needs {needed} bytes ({}), more than the {limit} bytes ({}) of {kind}",
        human(*needed),
        human(*limit)
    )]
    OutOfMemory {
        /// The request (e.g. "film of 32768 × 32768 pixels").
        what: String,
        /// Bytes it needs (saturated at `u64::MAX`).
        needed: u64,
        /// The limit.
        limit: u64,
        /// Where the limit comes from.
        kind: LimitKind,
    },
    /// The allocator refused a request that passed the memory check.
    #[error("{what}: allocating {bytes} bytes ({}) failed", human(*bytes))]
    AllocationFailed {
        /// The request.
        what: String,
        /// Bytes requested (saturated at `u64::MAX`).
        bytes: u64,
    },
    /// The size of a request overflows 64-bit byte counts.
    #[error("{what}: the size overflows ({count} elements of {element_bytes} bytes)")]
    SizeOverflow {
        /// The request.
        what: String,
        /// Number of elements (saturated).
        count: u128,
        /// Bytes per element.
        element_bytes: usize,
    },
}

/// Result alias of luz-io.
pub type Result<T> = std::result::Result<T, IoError>;

impl IoError {
    /// An [`IoError::Io`] naming `path`.
    pub fn io(action: &'static str, path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        IoError::Io {
            action,
            path: path.into(),
            source,
        }
    }

    /// The operating system's error kind, for [`IoError::Io`].
    pub fn kind(&self) -> Option<std::io::ErrorKind> {
        match self {
            IoError::Io { source, .. } => Some(source.kind()),
            _ => None,
        }
    }
}

/// Bytes in binary units with three significant digits ("12.9 GiB").
pub(crate) fn human(bytes: u64) -> String {
    const UNITS: [&str; 7] = ["B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"];
    let mut v = bytes as f64;
    let mut u = 0;
    while v >= 1024.0 && u + 1 < UNITS.len() {
        v /= 1024.0;
        u += 1;
    }
    if u == 0 {
        format!("{bytes} B")
    } else {
        format!("{v:.3} {}", UNITS[u])
    }
}

#[cfg(test)]
mod tests {
    use super::human;

    #[test]
    fn human_sizes_read_naturally() {
        assert_eq!(human(17), "17 B");
        assert_eq!(human(1536), "1.500 KiB");
        assert_eq!(human(3 << 30), "3.000 GiB");
    }
}
