//! What this process has used: CPU time of all its threads and its peak resident memory,
//! the measures every benchmark and report of the workspace shares.

/// CPU time of every thread of this process so far, in seconds, threads that have ended
/// included (`clock_gettime(CLOCK_PROCESS_CPUTIME_ID)`); `None` where the clock is not
/// available. On a loaded machine it measures the work better than wall time.
pub fn cpu_seconds() -> Option<f64> {
    let mut t = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `t` is a valid, writable timespec for the duration of the call, and the clock
    // id is a constant every POSIX system defines; the call writes nothing else.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut t) };
    (rc == 0).then_some(t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9)
}

/// The peak resident memory of this process so far, in bytes: `VmHWM` of
/// `/proc/self/status`, else `ru_maxrss` of `getrusage`; `None` where the system reports
/// neither.
pub fn peak_resident_bytes() -> Option<u64> {
    peak_from_status().or_else(peak_from_rusage)
}

/// `VmHWM` of `/proc/self/status`, in bytes.
fn peak_from_status() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib = line.split_whitespace().nth(1)?.parse::<u64>().ok()?;
    (kib > 0).then_some(kib * 1024)
}

/// `ru_maxrss` of `getrusage(RUSAGE_SELF)` (KiB on Linux), in bytes.
fn peak_from_rusage() -> Option<u64> {
    // SAFETY: an all-zero `rusage` is a valid value of this plain C struct.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: `u` is a valid, writable rusage for the duration of the call.
    let rc = unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut u) };
    let kib = u64::try_from(u.ru_maxrss).ok()?;
    (rc == 0 && kib > 0).then_some(kib * 1024)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    #[cfg(target_os = "linux")]
    fn cpu_time_grows_and_the_peak_is_reported() {
        let a = cpu_seconds().expect("CLOCK_PROCESS_CPUTIME_ID is always there on Linux");
        let mut x = 0u64;
        for i in 0..20_000_000u64 {
            x = x.wrapping_mul(31).wrapping_add(i);
        }
        std::hint::black_box(x);
        let b = cpu_seconds().expect("CLOCK_PROCESS_CPUTIME_ID is always there on Linux");
        assert!(b > a, "{b} after {a}");
        assert!(peak_resident_bytes().unwrap() > 0);
    }
}
