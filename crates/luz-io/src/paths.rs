//! Paths: resolving them, refusing an output that is an input, and reading and creating
//! with errors that name the path.

use crate::error::{IoError, Result};
use std::fs::File;
use std::path::{Path, PathBuf};

/// The absolute, resolved form of `path`: canonical (symbolic links and `..` resolved)
/// when it exists; otherwise its canonical parent joined with its file name; otherwise
/// the absolute path as given.
pub fn resolve(path: impl AsRef<Path>) -> PathBuf {
    let path = path.as_ref();
    if let Ok(p) = path.canonicalize() {
        return p;
    }
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if let (Ok(dir), Some(name)) = (parent.canonicalize(), path.file_name()) {
        return dir.join(name);
    }
    std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf())
}

/// Whether `a` and `b` are the same file: the same device and inode when both exist (so
/// hard links and symbolic links count), else the same resolved path.
pub fn same_file(a: impl AsRef<Path>, b: impl AsRef<Path>) -> bool {
    let (a, b) = (a.as_ref(), b.as_ref());
    if let (Ok(ma), Ok(mb)) = (std::fs::metadata(a), std::fs::metadata(b)) {
        #[cfg(unix)]
        {
            use std::os::unix::fs::MetadataExt;
            return ma.dev() == mb.dev() && ma.ino() == mb.ino();
        }
        #[cfg(not(unix))]
        {
            let _ = (ma, mb);
        }
    }
    resolve(a) == resolve(b)
}

/// Fails with [`IoError::OutputIsInput`] when `output` is the same file as any of
/// `inputs` ([`same_file`]). Call it before any work starts. A detached NRRD or a raw
/// volume with a sidecar has two files: pass both of the input's files.
pub fn check_not_input<P: AsRef<Path>>(
    output: impl AsRef<Path>,
    inputs: impl IntoIterator<Item = P>,
) -> Result<()> {
    let output = output.as_ref();
    for input in inputs {
        let input = input.as_ref();
        if same_file(output, input) {
            return Err(IoError::OutputIsInput {
                output: output.to_path_buf(),
                input: input.to_path_buf(),
            });
        }
    }
    Ok(())
}

/// Fails unless `path` exists and is not a directory (naming the path).
pub fn check_input_file(path: impl AsRef<Path>) -> Result<()> {
    let path = path.as_ref();
    let meta = std::fs::metadata(path).map_err(|e| IoError::io("open", path, e))?;
    if meta.is_dir() {
        return Err(IoError::IsDirectory {
            path: path.to_path_buf(),
        });
    }
    Ok(())
}

/// Opens `path` for reading; a directory is [`IoError::IsDirectory`].
pub fn open(path: impl AsRef<Path>) -> Result<File> {
    let path = path.as_ref();
    check_input_file(path)?;
    File::open(path).map_err(|e| IoError::io("open", path, e))
}

/// The whole file; a directory is [`IoError::IsDirectory`]. Checks the memory for the
/// file's size first.
pub fn read(path: impl AsRef<Path>) -> Result<Vec<u8>> {
    use std::io::Read;
    let path = path.as_ref();
    let mut f = open(path)?;
    let len = f.metadata().map(|m| m.len()).unwrap_or(0);
    let what = format!("reading {}", path.display());
    let mut buf = crate::try_with_capacity(&what, usize::try_from(len).unwrap_or(usize::MAX))?;
    f.read_to_end(&mut buf)
        .map_err(|e| IoError::io("read", path, e))?;
    Ok(buf)
}

/// The whole file as UTF-8 text; a directory is [`IoError::IsDirectory`].
pub fn read_to_string(path: impl AsRef<Path>) -> Result<String> {
    let path = path.as_ref();
    let bytes = read(path)?;
    String::from_utf8(bytes).map_err(|e| {
        IoError::io(
            "read",
            path,
            std::io::Error::new(std::io::ErrorKind::InvalidData, e.utf8_error()),
        )
    })
}

/// Creates `path` and its parents; an existing directory is fine, an existing file is
/// [`IoError::NotADirectory`], any other failure names the path.
pub fn create_dir_all(path: impl AsRef<Path>) -> Result<()> {
    let path = path.as_ref();
    if let Ok(meta) = std::fs::metadata(path) {
        return if meta.is_dir() {
            Ok(())
        } else {
            Err(IoError::NotADirectory {
                path: path.to_path_buf(),
            })
        };
    }
    std::fs::create_dir_all(path).map_err(|e| {
        // A parent that is a file gives "Not a directory" or "File exists": say which.
        let mut p = path.parent();
        while let Some(q) = p {
            if q.is_file() {
                return IoError::NotADirectory {
                    path: q.to_path_buf(),
                };
            }
            p = q.parent();
        }
        IoError::io("create directory", path, e)
    })
}
