//! Reliable file output and resource limits, shared by every luz library and the `luz`
//! tool, so that a write never leaves a truncated file, an output never replaces an input,
//! and a request too large for the machine is a clear error instead of an abort.
//!
//! * [`AtomicFile`], [`write_with`], [`write_bytes`]: a file appears complete or not at
//!   all. The bytes go to a temporary file in the target's directory, which is flushed,
//!   fsynced and renamed over the target; on any error (a full disk, a file-size limit, an
//!   encoder failure, a panic) the temporary is removed and a previous file at the target
//!   is left untouched. An interrupt (`SIGINT`, `SIGTERM`, `SIGHUP`) removes the
//!   temporaries of unfinished writes before the process ends ([`clean_up_on_signals`]).
//! * [`check_not_input`], [`same_file`]: refuse an output that is the same file as an
//!   input, after resolving both paths (symbolic links, `..`, hard links by device and
//!   inode).
//! * [`check_memory`], [`available_memory`]: compare the bytes a request needs with the
//!   memory really available — `MemAvailable` of `/proc/meminfo` and what is left of the
//!   address-space limit (`RLIMIT_AS` of `/proc/self/limits` minus `VmSize`).
//! * [`try_vec`], [`try_with_capacity`], [`try_reserve`]: allocation that returns an error
//!   (after the same memory check) instead of aborting the process.
//! * [`open`], [`read`], [`read_limited`], [`read_to_string`]: reading that refuses what is
//!   not a regular file (a FIFO would block, `/dev/zero` never ends) and bounds what it
//!   reads as it reads it, by a limit and by the available memory.
//! * [`IoError`]: every message names its path, or the request, the bytes and the limit.
//!
//! ```
//! let dir = std::env::temp_dir().join(format!("luz-io-doc-{}", std::process::id()));
//! luz_io::create_dir_all(&dir)?;
//! let out = dir.join("table.csv");
//! luz_io::write_bytes(&out, b"x,y\n1,2\n")?;           // atomic: complete or absent
//! luz_io::check_not_input(dir.join("other.csv"), [&out])?; // a different file: fine
//! assert!(luz_io::check_not_input(&out, [&out]).is_err()); // the input itself: refused
//! let buffer: Vec<f32> = luz_io::try_vec("doc buffer", 1024, 0.0)?; // checked, fallible
//! assert_eq!(buffer.len(), 1024);
//! # std::fs::remove_dir_all(&dir).ok();
//! # Ok::<(), luz_io::IoError>(())
//! ```

mod alloc;
mod atomic;
mod error;
mod memory;
mod paths;
mod process;
mod signals;
mod simd;

pub use alloc::{ADVISE_FROM_BYTES, advise_huge_pages, try_reserve, try_vec, try_with_capacity};
pub use atomic::{AtomicFile, ignore_file_size_signal, write_bytes, write_with};
pub use error::{IoError, Result};
pub use memory::{
    LimitKind, MAX_MEMORY_ENV, MemoryLimit, available_memory, bytes_for, check_memory,
};
pub use paths::{
    check_input_file, check_not_input, create_dir_all, open, read, read_limited, read_to_string,
    read_to_string_limited, resolve, same_file,
};
pub use process::{cpu_seconds, peak_resident_bytes};
pub use signals::{PATH_BYTES as SIGNAL_PATH_BYTES, SLOTS as SIGNAL_SLOTS, clean_up_on_signals};
pub use simd::{NARROW_ENV, SIMD_ENV, SimdLevel};
