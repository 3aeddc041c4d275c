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

/// Fails unless `path` is a regular file (naming the path): a directory is
/// [`IoError::IsDirectory`]; a FIFO, socket or device (`/dev/zero`, a named pipe), which
/// could block a reader forever or never end, is [`IoError::NotARegularFile`]. Symbolic
/// links are followed.
pub fn check_input_file(path: impl AsRef<Path>) -> Result<()> {
    let path = path.as_ref();
    let meta = std::fs::metadata(path).map_err(|e| IoError::io("open", path, e))?;
    check_regular(path, &meta)
}

fn check_regular(path: &Path, meta: &std::fs::Metadata) -> Result<()> {
    if meta.is_dir() {
        return Err(IoError::IsDirectory {
            path: path.to_path_buf(),
        });
    }
    if !meta.is_file() {
        return Err(IoError::NotARegularFile {
            path: path.to_path_buf(),
            kind: file_kind(meta),
        });
    }
    Ok(())
}

/// What a non-regular file is, for messages.
fn file_kind(meta: &std::fs::Metadata) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        let t = meta.file_type();
        if t.is_fifo() {
            return "a named pipe (FIFO)";
        }
        if t.is_socket() {
            return "a socket";
        }
        if t.is_char_device() {
            return "a character device";
        }
        if t.is_block_device() {
            return "a block device";
        }
    }
    let _ = meta;
    "not a regular file"
}

/// Opens `path` for reading, refusing anything but a regular file
/// ([`check_input_file`]). The file is opened without blocking and checked again through
/// the open handle, so a FIFO swapped in after the first check cannot block the caller.
pub fn open(path: impl AsRef<Path>) -> Result<File> {
    let path = path.as_ref();
    check_input_file(path)?;
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        // Opening a FIFO for reading blocks until a writer appears; O_NONBLOCK returns at
        // once. It has no effect on reads of regular files, the only ones let through.
        options.custom_flags(libc::O_NONBLOCK);
    }
    let file = options
        .open(path)
        .map_err(|e| IoError::io("open", path, e))?;
    let meta = file.metadata().map_err(|e| IoError::io("open", path, e))?;
    check_regular(path, &meta)?;
    Ok(file)
}

/// The whole file, which must be a regular file ([`open`]). The memory for the size the
/// file reports is checked before reading, and every further growth as it is read, so a
/// file that reports a wrong size (`/proc` files report 0) or keeps growing is bounded by
/// the available memory ([`crate::check_memory`]), not trusted.
pub fn read(path: impl AsRef<Path>) -> Result<Vec<u8>> {
    read_limited(path, u64::MAX)
}

/// Like [`read`], and at most `limit` bytes: a longer file is [`IoError::TooLong`],
/// found after reading `limit + 1` bytes, whatever size the file reports.
pub fn read_limited(path: impl AsRef<Path>, limit: u64) -> Result<Vec<u8>> {
    use std::io::Read;
    let path = path.as_ref();
    let file = open(path)?;
    let reported = file.metadata().map(|m| m.len()).unwrap_or(0);
    if reported > limit {
        return Err(IoError::TooLong {
            path: path.to_path_buf(),
            limit,
        });
    }
    let what = format!("reading {}", path.display());
    let first = usize::try_from(reported).unwrap_or(usize::MAX);
    let mut buf: Vec<u8> = crate::try_with_capacity(&what, first)?;
    let mut reader = file.take(limit.saturating_add(1));
    let mut chunk = [0u8; 64 * 1024];
    loop {
        let n = match reader.read(&mut chunk) {
            Ok(0) => break,
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(IoError::io("read", path, e)),
        };
        if buf.len() + n > buf.capacity() {
            // Grow geometrically, each growth checked against the available memory.
            let extra = buf.capacity().max(n).max(1 << 20);
            crate::try_reserve(&mut buf, extra, &what)?;
        }
        buf.extend_from_slice(&chunk[..n]);
        if buf.len() as u64 > limit {
            return Err(IoError::TooLong {
                path: path.to_path_buf(),
                limit,
            });
        }
    }
    Ok(buf)
}

/// The whole file as UTF-8 text, read as [`read`] reads it.
pub fn read_to_string(path: impl AsRef<Path>) -> Result<String> {
    read_to_string_limited(path, u64::MAX)
}

/// Like [`read_to_string`], and at most `limit` bytes ([`read_limited`]).
pub fn read_to_string_limited(path: impl AsRef<Path>, limit: u64) -> Result<String> {
    let path = path.as_ref();
    let bytes = read_limited(path, limit)?;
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
