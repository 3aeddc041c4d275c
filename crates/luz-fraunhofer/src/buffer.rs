//! Large image buffers: allocated after luz-io's memory check, filled in parallel, and on
//! Linux advised to be backed by transparent huge pages.
//!
//! A pattern job touches about 120 MB of fresh memory at N = 1024 (the spectra, the
//! intensity, its display form, the RGB composite, the 8-bit image). In 4 KiB pages that
//! is some 30,000 page faults, which cost as much CPU time as the FFT; with 2 MiB pages it
//! is a few dozen. The advice changes no value: a buffer's contents are what the code
//! writes into it, whichever pages hold them.

use crate::error::Result;
use rayon::prelude::*;

/// Buffers below this size are left to the allocator as they come (no advice).
const ADVISE_FROM_BYTES: usize = 4 << 20;

/// An empty vector with room for exactly `len` elements (after the memory check, an
/// error naming `what` if they do not fit), its pages advised as huge.
pub(crate) fn with_capacity<T>(what: &str, len: usize) -> Result<Vec<T>> {
    let v = luz_io::try_with_capacity(what, len)?;
    advise_huge_pages(&v);
    Ok(v)
}

/// `len` copies of `value`, written in parallel (so the threads share the first touches
/// of the fresh pages) into a [`with_capacity`] buffer.
pub(crate) fn filled<T: Copy + Send + Sync>(what: &str, len: usize, value: T) -> Result<Vec<T>> {
    let mut v = with_capacity(what, len)?;
    v.par_extend(rayon::iter::repeat_n(value, len));
    Ok(v)
}

/// The items of `iter` collected in parallel into a [`with_capacity`] buffer.
pub(crate) fn collect<T: Send, I>(what: &str, iter: I) -> Result<Vec<T>>
where
    I: IndexedParallelIterator<Item = T>,
{
    let mut v = with_capacity(what, iter.len())?;
    v.par_extend(iter);
    Ok(v)
}

/// Advises the kernel to back the allocation of `v` (its whole capacity) with transparent
/// huge pages, where the system allows it (`madvise` mode); a no-op for small buffers,
/// on other systems, or where the advice is refused.
#[allow(clippy::ptr_arg)] // the capacity, not the length, is advised
pub(crate) fn advise_huge_pages<T>(v: &Vec<T>) {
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
    fn buffers_hold_what_was_written() {
        let n = (ADVISE_FROM_BYTES / 4) * 3 + 7; // advised, not a whole number of pages
        let v = filled("test buffer", n, 1.5f32).unwrap();
        assert_eq!(v.len(), n);
        assert!(v.iter().all(|&x| x == 1.5));
        let c = collect("test buffer", (0..n).into_par_iter().map(|i| i as u32)).unwrap();
        assert!(c.iter().enumerate().all(|(i, &x)| x == i as u32));
        let small = filled("small", 3, 2u8).unwrap();
        assert_eq!(small, vec![2, 2, 2]);
    }

    #[test]
    fn an_impossible_buffer_is_an_error_naming_it() {
        let e = with_capacity::<u64>("the impossible buffer", usize::MAX / 4).unwrap_err();
        assert!(e.to_string().contains("the impossible buffer"), "{e}");
    }
}
