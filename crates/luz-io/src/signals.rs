//! Removing the temporaries of unfinished atomic writes when the process is interrupted.
//!
//! An interrupt (`SIGINT`, Ctrl-C), a termination request (`SIGTERM`) or a hang-up
//! (`SIGHUP`) ends a process by default without running destructors, so the temporary
//! file of an [`crate::AtomicFile`] being written would stay behind. [`clean_up_on_signals`]
//! installs, for each of these signals whose action is still the default, a handler that
//! removes every registered temporary and then ends the process by the same signal (its
//! default action is restored and the signal raised again, so the exit status still says
//! "killed by SIGINT").
//!
//! A handler that the program installed itself is left alone, and so is an ignored signal:
//! the Python interpreter owns `SIGINT` (Ctrl-C becomes `KeyboardInterrupt` once the call
//! returns, and the write's own error path removes its temporary), and `nohup` ignores
//! `SIGHUP`.
//!
//! The handler may run at any moment, so it touches only a fixed table of
//! [`SLOTS`] paths of at most [`PATH_BYTES`] bytes each, with atomic state per slot, and
//! calls only `unlink`, `sigaction` and `raise`, which are async-signal-safe. A write whose
//! temporary path is longer, or that starts while every slot is in use, is still atomic;
//! only its temporary is not removed on a signal.

use std::cell::UnsafeCell;
use std::path::Path;
use std::sync::atomic::{AtomicU8, Ordering};

/// Temporaries that can be registered at once (concurrent atomic writes).
pub const SLOTS: usize = 64;
/// Longest temporary path that can be registered, in bytes (with its terminating NUL).
pub const PATH_BYTES: usize = 4096;

const FREE: u8 = 0;
const WRITING: u8 = 1;
const READY: u8 = 2;

struct Slot {
    state: AtomicU8,
    path: UnsafeCell<[u8; PATH_BYTES]>,
}

// SAFETY: `path` is written only by the thread that moved `state` from FREE to WRITING,
// and read (by the signal handler) only while `state` is READY.
unsafe impl Sync for Slot {}

static TABLE: [Slot; SLOTS] = [const {
    Slot {
        state: AtomicU8::new(FREE),
        path: UnsafeCell::new([0; PATH_BYTES]),
    }
}; SLOTS];

/// A registered temporary: removed by the signal handler until it is dropped.
#[derive(Debug)]
pub(crate) struct Registration(Option<usize>);

impl Registration {
    /// Registers `path`; a path that does not fit (or a full table) is not registered.
    pub(crate) fn new(path: &Path) -> Self {
        Registration(register(path))
    }
}

impl Drop for Registration {
    fn drop(&mut self) {
        if let Some(i) = self.0 {
            TABLE[i].state.store(FREE, Ordering::Release);
        }
    }
}

#[cfg(unix)]
fn register(path: &Path) -> Option<usize> {
    use std::os::unix::ffi::OsStrExt;
    let bytes = path.as_os_str().as_bytes();
    if bytes.len() >= PATH_BYTES || bytes.contains(&0) {
        return None;
    }
    for (i, slot) in TABLE.iter().enumerate() {
        if slot
            .state
            .compare_exchange(FREE, WRITING, Ordering::Acquire, Ordering::Relaxed)
            .is_ok()
        {
            // SAFETY: this thread owns the slot (state WRITING) until it stores READY.
            let buf = unsafe { &mut *slot.path.get() };
            buf[..bytes.len()].copy_from_slice(bytes);
            buf[bytes.len()] = 0;
            slot.state.store(READY, Ordering::Release);
            return Some(i);
        }
    }
    None
}

#[cfg(not(unix))]
fn register(_path: &Path) -> Option<usize> {
    None
}

/// The signals whose default action ends the process and that a user or a supervisor
/// sends to stop a run.
#[cfg(unix)]
const SIGNALS: [libc::c_int; 3] = [libc::SIGINT, libc::SIGTERM, libc::SIGHUP];

#[cfg(unix)]
extern "C" fn remove_temporaries(sig: libc::c_int) {
    for slot in &TABLE {
        if slot.state.load(Ordering::Acquire) == READY {
            // SAFETY: a READY slot holds a NUL-terminated path; unlink is
            // async-signal-safe.
            unsafe {
                libc::unlink(slot.path.get().cast::<libc::c_char>());
            }
        }
    }
    // SAFETY: sigaction and raise are async-signal-safe. With the default action back,
    // the raised signal (blocked while this handler runs) ends the process as it would
    // have without the handler.
    unsafe {
        let mut dfl: libc::sigaction = std::mem::zeroed();
        dfl.sa_sigaction = libc::SIG_DFL;
        libc::sigemptyset(&mut dfl.sa_mask);
        libc::sigaction(sig, &dfl, std::ptr::null_mut());
        libc::raise(sig);
    }
}

/// Installs the handler of the module docs for `SIGINT`, `SIGTERM` and `SIGHUP`, each
/// only if its action is still the default. Idempotent; [`crate::AtomicFile::create`]
/// calls it, so every atomic write is covered. Does nothing on systems without these
/// signals.
pub fn clean_up_on_signals() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        #[cfg(unix)]
        for sig in SIGNALS {
            // SAFETY: a zeroed sigaction with a null new action only queries; the
            // installed handler is async-signal-safe (see `remove_temporaries`).
            unsafe {
                let mut old: libc::sigaction = std::mem::zeroed();
                if libc::sigaction(sig, std::ptr::null(), &mut old) == 0
                    && old.sa_sigaction == libc::SIG_DFL
                {
                    let mut new: libc::sigaction = std::mem::zeroed();
                    new.sa_sigaction =
                        remove_temporaries as extern "C" fn(libc::c_int) as libc::sighandler_t;
                    libc::sigemptyset(&mut new.sa_mask);
                    // Interrupted reads and writes restart, as without a handler.
                    new.sa_flags = libc::SA_RESTART;
                    libc::sigaction(sig, &new, std::ptr::null_mut());
                }
            }
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn registrations_take_and_free_slots() {
        let path = Path::new("/tmp/luz-io-signal-slot-test");
        let r = Registration::new(path);
        let i = r.0.expect("a short path is registered");
        assert_eq!(TABLE[i].state.load(Ordering::Acquire), READY);
        drop(r);
        assert_eq!(TABLE[i].state.load(Ordering::Acquire), FREE);
        let long = "x".repeat(PATH_BYTES);
        assert!(Registration::new(Path::new(&long)).0.is_none());
    }
}
