//! What this process has used: CPU time of all its threads and its peak resident memory,
//! the measures every benchmark and report of the workspace shares.

/// CPU time of every thread of this process so far, in seconds (from
/// `/proc/self/task/*/schedstat`); `None` where that is not available. On a loaded machine
/// it measures the work better than wall time.
pub fn cpu_seconds() -> Option<f64> {
    let mut total = 0u64;
    for e in std::fs::read_dir("/proc/self/task").ok()? {
        let s = std::fs::read_to_string(e.ok()?.path().join("schedstat")).ok()?;
        total += s.split_whitespace().next()?.parse::<u64>().ok()?;
    }
    Some(total as f64 * 1e-9)
}

/// The peak resident memory of this process so far, in bytes (`VmHWM` of
/// `/proc/self/status`); `None` where the system does not report it.
pub fn peak_resident_bytes() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    Some(line.split_whitespace().nth(1)?.parse::<u64>().ok()? * 1024)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    #[cfg(target_os = "linux")]
    fn cpu_time_grows_and_the_peak_is_reported() {
        let a = cpu_seconds().unwrap();
        let mut x = 0u64;
        for i in 0..20_000_000u64 {
            x = x.wrapping_mul(31).wrapping_add(i);
        }
        std::hint::black_box(x);
        assert!(cpu_seconds().unwrap() >= a);
        assert!(peak_resident_bytes().unwrap() > 0);
    }
}
