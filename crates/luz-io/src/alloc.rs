//! Fallible allocation: the memory check of [`crate::check_memory`] first, then
//! `try_reserve_exact`, so that neither a huge request nor a refusing allocator aborts the
//! process.

use crate::error::{IoError, Result};
use crate::memory::{bytes_for, check_memory};

/// An empty vector with room for exactly `len` elements, or an error naming `what`.
pub fn try_with_capacity<T>(what: &str, len: usize) -> Result<Vec<T>> {
    let mut v = Vec::new();
    try_reserve(&mut v, len, what)?;
    Ok(v)
}

/// A vector of `len` copies of `value`, or an error naming `what`.
pub fn try_vec<T: Clone>(what: &str, len: usize, value: T) -> Result<Vec<T>> {
    let mut v = try_with_capacity(what, len)?;
    v.resize(len, value);
    Ok(v)
}

/// Reserves room for `additional` more elements in `v` (exactly), after the memory check,
/// or returns an error naming `what`.
pub fn try_reserve<T>(v: &mut Vec<T>, additional: usize, what: &str) -> Result<()> {
    let bytes = bytes_for(what, &[additional], std::mem::size_of::<T>())?;
    check_memory(what, bytes)?;
    v.try_reserve_exact(additional)
        .map_err(|_| IoError::AllocationFailed {
            what: what.to_string(),
            bytes,
        })
}

/// Buffers below this size are left to the allocator as they come: [`advise_huge_pages`]
/// gives them no advice.
pub const ADVISE_FROM_BYTES: usize = 4 << 20;

/// Advises the kernel to back the allocation of `v` (its whole capacity) with transparent
/// huge pages, where the system allows it (`madvise` mode): a large buffer filled once is
/// then a few dozen page faults instead of tens of thousands. It changes no value. A no-op
/// for buffers under [`ADVISE_FROM_BYTES`], on other systems, or where the advice is
/// refused.
#[allow(clippy::ptr_arg)] // the capacity, not the length, is advised
pub fn advise_huge_pages<T>(v: &Vec<T>) {
    let bytes = v.capacity().saturating_mul(std::mem::size_of::<T>());
    if bytes < ADVISE_FROM_BYTES {
        return;
    }
    advise(v.as_ptr() as usize, bytes);
}

#[cfg(target_os = "linux")]
fn advise(start: usize, bytes: usize) {
    // SAFETY: sysconf has no preconditions.
    let page = unsafe { libc::sysconf(libc::_SC_PAGESIZE) };
    let page = usize::try_from(page).unwrap_or(4096).max(1);
    let Some(first) = start.checked_next_multiple_of(page) else {
        return;
    };
    let last = (start + bytes) / page * page;
    if last > first {
        // SAFETY: [first, last) lies inside one live allocation of this process (the
        // vector's capacity), page-aligned. MADV_HUGEPAGE only tells the kernel how to
        // back those pages: it changes no byte of them and unmaps nothing. An error (a
        // kernel without THP) leaves the pages as they were, so it is ignored.
        unsafe {
            libc::madvise(
                first as *mut libc::c_void,
                last - first,
                libc::MADV_HUGEPAGE,
            );
        }
    }
}

#[cfg(not(target_os = "linux"))]
fn advise(_start: usize, _bytes: usize) {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_vectors_are_filled() {
        let v = try_vec("t", 5, 7u16).unwrap();
        assert_eq!(v, vec![7; 5]);
        let c: Vec<u64> = try_with_capacity("t", 9).unwrap();
        assert!(c.capacity() >= 9 && c.is_empty());
    }

    #[test]
    fn impossible_vectors_are_errors_not_aborts() {
        let e = try_vec("huge test buffer", usize::MAX / 2, 0u64).unwrap_err();
        assert!(e.to_string().contains("huge test buffer"), "{e}");
    }
}
