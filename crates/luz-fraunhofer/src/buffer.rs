//! Large image buffers: allocated after luz-io's memory check, filled in parallel, and on
//! Linux advised to be backed by transparent huge pages.
//!
//! A pattern job touches about 120 MB of fresh memory at N = 1024 (the spectra, the
//! intensity, its display form, the RGB composite, the 8-bit image). In 4 KiB pages that
//! is some 30,000 page faults, which cost as much CPU time as the FFT; with 2 MiB pages it
//! is a few dozen. The advice changes no value: a buffer's contents are what the code
//! writes into it, whichever pages hold them.

use crate::error::Result;
pub(crate) use luz_io::advise_huge_pages;
use rayon::prelude::*;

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn buffers_hold_what_was_written() {
        let n = (luz_io::ADVISE_FROM_BYTES / 4) * 3 + 7; // advised, not a whole number of pages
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
