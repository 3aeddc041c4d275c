//! Memory budgets: the bytes a request needs against the memory really available.
//!
//! The available memory is the smallest of
//! * `MemAvailable` of `/proc/meminfo` (what the kernel can hand out without swapping; total
//!   RAM would accept requests that only succeed by thrashing or the OOM killer),
//! * the address-space limit `RLIMIT_AS` (soft limit, `/proc/self/limits`; `getrlimit` on
//!   other Unix systems) minus the address space already in use (`VmSize` of
//!   `/proc/self/status`), since a request above it fails in the allocator,
//! * the cap in the environment variable [`MAX_MEMORY_ENV`], if set, minus the memory the
//!   process already holds (`VmRSS`): the cap is one budget for the whole run, so every
//!   request counts against what earlier ones took,
//! * `isize::MAX`, the largest allocation Rust allows (the portable fallback when nothing
//!   else is known).

use crate::error::{IoError, Result};

/// Environment variable that caps the memory budget, in bytes (an optional `K`, `M` or `G`
/// suffix multiplies by 2¹⁰, 2²⁰, 2³⁰): `LUZ_MAX_MEMORY=2G`.
pub const MAX_MEMORY_ENV: &str = "LUZ_MAX_MEMORY";

/// Where a memory limit comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LimitKind {
    /// `MemAvailable` of `/proc/meminfo`.
    Available,
    /// What is left of the address-space limit (`RLIMIT_AS`, `ulimit -v`).
    AddressSpace,
    /// The cap set by [`MAX_MEMORY_ENV`].
    Configured,
    /// The largest allocation the language allows (`isize::MAX`).
    Addressable,
}

impl std::fmt::Display for LimitKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            LimitKind::Available => "available memory (MemAvailable)",
            LimitKind::AddressSpace => {
                "address space left under the process limit (RLIMIT_AS, ulimit -v)"
            }
            LimitKind::Configured => "the memory cap LUZ_MAX_MEMORY",
            LimitKind::Addressable => "addressable memory (isize::MAX)",
        })
    }
}

/// A memory limit in bytes and its origin.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MemoryLimit {
    /// Bytes a new request may use.
    pub bytes: u64,
    /// Where the limit comes from.
    pub kind: LimitKind,
}

/// The memory a new request may use now (module docs). Reads a few small `/proc` files;
/// call it once per large request, not per element.
pub fn available_memory() -> MemoryLimit {
    let mut best = MemoryLimit {
        bytes: isize::MAX as u64,
        kind: LimitKind::Addressable,
    };
    let mut consider = |bytes: Option<u64>, kind| {
        if let Some(b) = bytes
            && b < best.bytes
        {
            best = MemoryLimit { bytes: b, kind };
        }
    };
    consider(mem_available(), LimitKind::Available);
    consider(
        address_space_limit().map(|lim| lim.saturating_sub(address_space_used())),
        LimitKind::AddressSpace,
    );
    consider(
        configured_cap().map(|cap| cap.saturating_sub(resident())),
        LimitKind::Configured,
    );
    best
}

/// Fails with [`IoError::OutOfMemory`] when `needed` bytes exceed [`available_memory`].
/// `what` names the request in the message ("film of 640 × 480 pixels").
pub fn check_memory(what: &str, needed: u64) -> Result<()> {
    let limit = available_memory();
    if needed > limit.bytes {
        return Err(IoError::OutOfMemory {
            what: what.to_string(),
            needed,
            limit: limit.bytes,
            kind: limit.kind,
        });
    }
    Ok(())
}

/// Bytes of `counts` multiplied together and by `element_bytes`, without overflow
/// ([`IoError::SizeOverflow`] past `u64::MAX`): `bytes_for("volume", &[nx, ny, nz], 4)`.
pub fn bytes_for(what: &str, counts: &[usize], element_bytes: usize) -> Result<u64> {
    let mut n: u128 = 1;
    for &c in counts {
        n = n.saturating_mul(c as u128);
    }
    let bytes = n.saturating_mul(element_bytes as u128);
    u64::try_from(bytes).map_err(|_| IoError::SizeOverflow {
        what: what.to_string(),
        count: n,
        element_bytes,
    })
}

/// `MemAvailable` in bytes (Linux ≥ 3.14), else `MemFree + Cached` of older kernels.
fn mem_available() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let field = |name: &str| {
        text.lines()
            .find(|l| l.starts_with(name))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|kb| kb.parse::<u64>().ok())
            .map(|kb| kb.saturating_mul(1024))
    };
    field("MemAvailable:").or_else(|| Some(field("MemFree:")? + field("Cached:").unwrap_or(0)))
}

/// The soft address-space limit in bytes; `None` when unlimited or unknown.
fn address_space_limit() -> Option<u64> {
    if let Ok(text) = std::fs::read_to_string("/proc/self/limits") {
        return parse_limits(&text);
    }
    getrlimit_as()
}

/// The soft limit of the "Max address space" line of `/proc/self/limits`.
fn parse_limits(text: &str) -> Option<u64> {
    let line = text.lines().find(|l| l.starts_with("Max address space"))?;
    let soft = line
        .strip_prefix("Max address space")?
        .split_whitespace()
        .next()?;
    soft.parse::<u64>().ok()
}

#[cfg(unix)]
#[allow(clippy::unnecessary_cast)] // rlim_t is u64 on Linux, not everywhere
fn getrlimit_as() -> Option<u64> {
    let mut lim = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: getrlimit only writes the struct it is given.
    let rc = unsafe { libc::getrlimit(libc::RLIMIT_AS, &mut lim) };
    (rc == 0 && lim.rlim_cur != libc::RLIM_INFINITY).then_some(lim.rlim_cur as u64)
}

#[cfg(not(unix))]
fn getrlimit_as() -> Option<u64> {
    None
}

/// Address space in use (`VmSize`), 0 when unknown.
fn address_space_used() -> u64 {
    status_bytes("VmSize:")
}

/// Memory the process holds now (`VmRSS`), 0 when unknown.
fn resident() -> u64 {
    status_bytes("VmRSS:")
}

/// A `kB` field of `/proc/self/status` in bytes, 0 when unknown.
fn status_bytes(field: &str) -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with(field))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|kb| kb.parse::<u64>().ok())
        })
        .map_or(0, |kb| kb.saturating_mul(1024))
}

/// The cap of [`MAX_MEMORY_ENV`]; an unparsable value is ignored.
fn configured_cap() -> Option<u64> {
    parse_size(&std::env::var(MAX_MEMORY_ENV).ok()?)
}

fn parse_size(s: &str) -> Option<u64> {
    let s = s.trim();
    let (num, shift) = match s.char_indices().last()? {
        (i, 'k' | 'K') => (&s[..i], 10),
        (i, 'm' | 'M') => (&s[..i], 20),
        (i, 'g' | 'G') => (&s[..i], 30),
        _ => (s, 0),
    };
    num.trim().parse::<u64>().ok()?.checked_mul(1u64 << shift)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits_line_gives_the_soft_limit() {
        let text = "Limit  Soft Limit  Hard Limit  Units\n\
                    Max address space         1048576              unlimited            bytes\n";
        assert_eq!(parse_limits(text), Some(1_048_576));
        let unlimited =
            "Max address space         unlimited            unlimited            bytes\n";
        assert_eq!(parse_limits(unlimited), None);
    }

    #[test]
    fn sizes_take_binary_suffixes() {
        assert_eq!(parse_size("2G"), Some(2 << 30));
        assert_eq!(parse_size("512k"), Some(512 << 10));
        assert_eq!(parse_size("1000"), Some(1000));
        assert_eq!(parse_size("lots"), None);
    }

    #[test]
    #[cfg(target_os = "linux")]
    fn the_process_holds_some_memory() {
        let r = resident();
        assert!(r > 0 && r < address_space_used().max(r + 1), "{r}");
    }

    #[test]
    fn available_memory_is_positive_and_bounded() {
        let m = available_memory();
        assert!(m.bytes > 0 && m.bytes <= isize::MAX as u64);
    }

    #[test]
    fn an_exabyte_request_is_refused_with_its_size() {
        let e = check_memory("test request", u64::MAX).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("test request") && msg.contains(&u64::MAX.to_string()),
            "{msg}"
        );
    }

    #[test]
    fn byte_counts_overflow_into_an_error() {
        assert_eq!(bytes_for("v", &[2, 3, 4], 8).unwrap(), 192);
        assert!(matches!(
            bytes_for("v", &[usize::MAX, usize::MAX], 8),
            Err(IoError::SizeOverflow { .. })
        ));
    }
}
