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
