//! Atomic file output: write a temporary file in the target's directory, flush, fsync,
//! rename it over the target. Readers see the old file or the new one, never a part.
//!
//! **The file-size limit.** A write past `RLIMIT_FSIZE` (`ulimit -f`) raises `SIGXFSZ`,
//! whose default action kills the process — no destructor runs and the temporary would
//! stay behind. [`AtomicFile::create`] therefore calls [`ignore_file_size_signal`] once:
//! when the signal still has its default action it is set to ignored, so such a write
//! fails with `EFBIG` ("File too large"), which becomes an [`IoError`] naming the target
//! and removes the temporary. A handler the program installed itself is left alone. An
//! ignored signal stays ignored in child processes the program starts.
//!
//! **Interrupts.** `SIGINT`, `SIGTERM` and `SIGHUP` end a process without running
//! destructors; [`AtomicFile::create`] also calls [`crate::clean_up_on_signals`], whose
//! handler removes the temporaries of unfinished writes before the process ends by the
//! signal (a handler the program installed itself is left alone).

use crate::error::{IoError, Result};
use std::fs::File;
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Buffer of the writer behind an [`AtomicFile`].
const BUFFER: usize = 1 << 20;

/// Sets `SIGXFSZ` to ignored if it has its default action (module docs), so that a write
/// beyond the file-size limit is an error instead of the end of the process. Idempotent;
/// does nothing on systems without the signal.
pub fn ignore_file_size_signal() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        #[cfg(unix)]
        // SAFETY: sigaction with a zeroed struct only queries; the second call installs
        // SIG_IGN, which runs no code of ours in signal context.
        unsafe {
            let mut old: libc::sigaction = std::mem::zeroed();
            if libc::sigaction(libc::SIGXFSZ, std::ptr::null(), &mut old) == 0
                && old.sa_sigaction == libc::SIG_DFL
            {
                let mut ign: libc::sigaction = std::mem::zeroed();
                ign.sa_sigaction = libc::SIG_IGN;
                libc::sigemptyset(&mut ign.sa_mask);
                libc::sigaction(libc::SIGXFSZ, &ign, std::ptr::null_mut());
            }
        }
    });
}

/// A file being written atomically: write to it (it is [`Write`] and [`Seek`]), then
/// [`AtomicFile::commit`]. Dropping it uncommitted (an error, a panic) removes the
/// temporary and leaves the target as it was. A target that exists and is not a regular
/// file (`/dev/null`, a FIFO) is written directly: it cannot be replaced by a rename.
#[derive(Debug)]
pub struct AtomicFile {
    target: PathBuf,
    temp: PathBuf,
    writer: Option<BufWriter<File>>,
    direct: bool,
    /// The temporary's entry in the table the signal handler cleans up.
    registration: Option<crate::signals::Registration>,
}

impl AtomicFile {
    /// Starts writing `path`. Fails, naming `path`, when it is a directory or its
    /// directory does not exist or is not writable. A symbolic link at `path` is followed:
    /// its target is replaced and the link stays.
    pub fn create(path: impl AsRef<Path>) -> Result<Self> {
        ignore_file_size_signal();
        crate::signals::clean_up_on_signals();
        let given = path.as_ref();
        if given.as_os_str().is_empty() {
            return Err(IoError::io(
                "create",
                given,
                std::io::Error::new(std::io::ErrorKind::InvalidInput, "empty path"),
            ));
        }
        let existing = std::fs::metadata(given).ok();
        if existing.as_ref().is_some_and(|m| m.is_dir()) {
            return Err(IoError::IsDirectory {
                path: given.to_path_buf(),
            });
        }
        if let Some(meta) = &existing
            && !meta.is_file()
        {
            // A device, FIFO or socket (`/dev/null`, `/dev/stdout`, a pipe): it cannot be
            // replaced by a rename (and must not be), so it is written directly.
            let file = std::fs::OpenOptions::new()
                .write(true)
                .truncate(true)
                .open(given)
                .map_err(|e| IoError::io("open", given, e))?;
            return Ok(AtomicFile {
                target: given.to_path_buf(),
                temp: PathBuf::new(),
                writer: Some(BufWriter::with_capacity(BUFFER, file)),
                direct: true,
                registration: None,
            });
        }
        let is_link = std::fs::symlink_metadata(given).is_ok_and(|m| m.file_type().is_symlink());
        let target = if is_link {
            given.canonicalize().unwrap_or_else(|_| given.to_path_buf())
        } else {
            given.to_path_buf()
        };
        let dir = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        match std::fs::metadata(&dir) {
            Ok(m) if m.is_dir() => {}
            Ok(_) => return Err(IoError::NotADirectory { path: dir }),
            Err(e) => return Err(IoError::io("create", given, e)),
        }
        let name = target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "out".into());
        static COUNTER: AtomicU64 = AtomicU64::new(0);
        let mut attempt = 0;
        let (temp, file, registration) = loop {
            let n = COUNTER.fetch_add(1, Ordering::Relaxed);
            let temp = dir.join(format!(".{name}.{}-{n}.tmp", std::process::id()));
            // Registered before it exists, so that no moment of the write leaves it
            // behind on a signal; a name that turns out to be taken is unregistered.
            let registration = crate::signals::Registration::new(&temp);
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&temp)
            {
                Ok(f) => break (temp, f, registration),
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && attempt < 100 => {
                    attempt += 1;
                }
                Err(e) => return Err(IoError::io("create", given, e)),
            }
        };
        if let Some(meta) = existing {
            // Keep the permissions of the file being replaced.
            let _ = file.set_permissions(meta.permissions());
        }
        Ok(AtomicFile {
            target,
            temp,
            writer: Some(BufWriter::with_capacity(BUFFER, file)),
            direct: false,
            registration: Some(registration),
        })
    }

    /// The file that [`AtomicFile::commit`] replaces.
    pub fn path(&self) -> &Path {
        &self.target
    }

    /// The temporary file being written (removed on drop unless committed).
    pub fn temp_path(&self) -> &Path {
        &self.temp
    }

    /// An [`IoError::Io`] of `action` naming the target, for errors of the caller's
    /// encoder.
    pub fn error(&self, action: &'static str, source: std::io::Error) -> IoError {
        IoError::io(action, &self.target, source)
    }

    fn writer(&mut self) -> std::io::Result<&mut BufWriter<File>> {
        self.writer
            .as_mut()
            .ok_or_else(|| std::io::Error::other("the file was already committed"))
    }

    /// Flushes, fsyncs and renames the temporary over the target, then fsyncs the
    /// directory (best effort). On failure the temporary is removed and the target is
    /// untouched.
    pub fn commit(mut self) -> Result<()> {
        let target = self.target.clone();
        let Some(writer) = self.writer.take() else {
            return Ok(());
        };
        let file = writer
            .into_inner()
            .map_err(|e| IoError::io("write", &target, e.into_error()))?;
        if self.direct {
            return Ok(());
        }
        file.sync_all()
            .map_err(|e| IoError::io("write", &target, e))?;
        drop(file);
        std::fs::rename(&self.temp, &target).map_err(|e| IoError::io("rename", &target, e))?;
        // Committed: nothing to remove any more.
        self.temp = PathBuf::new();
        self.registration = None;
        #[cfg(unix)]
        if let Some(dir) = target.parent() {
            let dir = if dir.as_os_str().is_empty() {
                Path::new(".")
            } else {
                dir
            };
            if let Ok(d) = File::open(dir) {
                let _ = d.sync_all();
            }
        }
        Ok(())
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.writer()?.write(buf)
    }

    fn write_all(&mut self, buf: &[u8]) -> std::io::Result<()> {
        self.writer()?.write_all(buf)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.writer()?.flush()
    }
}

impl Seek for AtomicFile {
    fn seek(&mut self, pos: SeekFrom) -> std::io::Result<u64> {
        self.writer()?.seek(pos)
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        drop(self.writer.take());
        if !self.temp.as_os_str().is_empty() {
            let _ = std::fs::remove_file(&self.temp);
        }
    }
}

/// Writes `path` atomically with `f` writing the content; an I/O error of `f` (a full
/// disk, the file-size limit) becomes [`IoError::Io`] naming `path`.
pub fn write_with(
    path: impl AsRef<Path>,
    f: impl FnOnce(&mut AtomicFile) -> std::io::Result<()>,
) -> Result<()> {
    let mut file = AtomicFile::create(path)?;
    f(&mut file).map_err(|e| file.error("write", e))?;
    file.commit()
}

/// Writes `bytes` to `path` atomically.
pub fn write_bytes(path: impl AsRef<Path>, bytes: &[u8]) -> Result<()> {
    write_with(path, |w| w.write_all(bytes))
}
