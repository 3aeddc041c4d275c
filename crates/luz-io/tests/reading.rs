//! Reading refuses what is not a regular file and bounds what it reads.

use luz_io::{IoError, open, read, read_limited, read_to_string};
use std::path::PathBuf;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("luz-io-reading-{}-{name}", std::process::id()));
    luz_io::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn a_regular_file_is_read_whole_and_within_its_limit() {
    let dir = scratch("regular");
    let f = dir.join("a.txt");
    luz_io::write_bytes(&f, b"hello").unwrap();
    assert_eq!(read(&f).unwrap(), b"hello");
    assert_eq!(read_to_string(&f).unwrap(), "hello");
    assert_eq!(read_limited(&f, 5).unwrap(), b"hello");
    let e = read_limited(&f, 4).unwrap_err();
    assert!(matches!(e, IoError::TooLong { limit: 4, .. }), "{e}");
    assert!(e.to_string().contains("a.txt"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

#[cfg(unix)]
#[test]
fn devices_are_refused_without_reading() {
    for dev in ["/dev/zero", "/dev/null"] {
        if !std::path::Path::new(dev).exists() {
            continue;
        }
        let e = read(dev).unwrap_err();
        assert!(matches!(e, IoError::NotARegularFile { .. }), "{e}");
        assert!(
            e.to_string().contains(dev) && e.to_string().contains("device"),
            "{e}"
        );
    }
}

#[cfg(unix)]
#[test]
fn a_fifo_is_refused_at_once_instead_of_blocking() {
    let dir = scratch("fifo");
    let fifo = dir.join("pipe");
    let made = std::process::Command::new("mkfifo").arg(&fifo).status();
    if !made.is_ok_and(|s| s.success()) {
        return; // no mkfifo on this system
    }
    let start = std::time::Instant::now();
    let e = open(&fifo).unwrap_err();
    assert!(e.to_string().contains("FIFO"), "{e}");
    let e = read(&fifo).unwrap_err();
    assert!(matches!(e, IoError::NotARegularFile { .. }), "{e}");
    assert!(start.elapsed().as_secs() < 5);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_directory_is_refused() {
    let dir = scratch("dir");
    assert!(matches!(
        read(&dir).unwrap_err(),
        IoError::IsDirectory { .. }
    ));
    std::fs::remove_dir_all(&dir).ok();
}

#[cfg(target_os = "linux")]
#[test]
fn a_file_that_reports_no_length_is_still_read() {
    // /proc files report a length of 0 and have content: the reader does not trust it.
    let text = read_to_string("/proc/self/status").unwrap();
    assert!(text.contains("Name:"), "{text}");
    assert!(matches!(
        read_limited("/proc/self/status", 8).unwrap_err(),
        IoError::TooLong { .. }
    ));
}
