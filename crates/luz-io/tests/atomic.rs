//! Atomic writes and memory refusals under real process limits: each case runs this test
//! binary again as a child under `ulimit -f` or `ulimit -v` (through `sh -c`), so the
//! limit applies to the child only.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Set in the child: which case to run and on which file.
const CHILD_ENV: &str = "LUZ_IO_TEST_CHILD";
const FILE_ENV: &str = "LUZ_IO_TEST_FILE";

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("luz-io-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs the test `child` of this binary under the shell limit `limit` (e.g. `-f 16`).
fn run_child(child: &str, limit: &str, file: &Path) -> std::process::Output {
    let exe = std::env::current_exe().unwrap();
    Command::new("sh")
        .arg("-c")
        .arg(format!(
            "ulimit {limit} && exec \"$0\" --exact {child} --nocapture --test-threads=1"
        ))
        .arg(exe)
        .env(CHILD_ENV, child)
        .env(FILE_ENV, file)
        .output()
        .expect("sh runs")
}

fn temporaries(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect()
}

/// The child of `write_past_the_file_size_limit_keeps_the_old_file`: writes 4 MiB, which
/// the limit stops, and reports the error on stderr.
#[test]
fn child_big_write() {
    if std::env::var(CHILD_ENV).as_deref() != Ok("child_big_write") {
        return;
    }
    let path = PathBuf::from(std::env::var(FILE_ENV).unwrap());
    let block = vec![7u8; 1 << 16];
    let r = luz_io::write_with(&path, |w| {
        for _ in 0..64 {
            w.write_all(&block)?;
        }
        Ok(())
    });
    let e = r.expect_err("the file-size limit must stop a 4 MiB write");
    eprintln!("CHILD-ERROR: {e}");
    std::process::exit(3);
}

#[test]
fn write_past_the_file_size_limit_keeps_the_old_file() {
    let dir = scratch("fsize");
    let path = dir.join("result.ply");
    luz_io::write_bytes(&path, b"the previous, complete file\n").unwrap();
    // 64 blocks (32 KiB with 512-byte blocks, 64 KiB with 1 KiB blocks) < 4 MiB.
    let out = run_child("child_big_write", "-f 64", &path);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "child: {stderr}");
    assert!(
        stderr.contains("CHILD-ERROR: cannot write") && stderr.contains("result.ply"),
        "the error names the file: {stderr}"
    );
    assert_eq!(
        std::fs::read(&path).unwrap(),
        b"the previous, complete file\n",
        "the previous file is intact"
    );
    assert!(
        temporaries(&dir).is_empty(),
        "no temporary is left: {:?}",
        temporaries(&dir)
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// The child of `too_large_requests_under_ulimit_v_are_errors`.
#[test]
fn child_big_alloc() {
    if std::env::var(CHILD_ENV).as_deref() != Ok("child_big_alloc") {
        return;
    }
    // 1 GiB under a 256 MiB address-space limit: the budget refuses it before allocating.
    let e = luz_io::try_vec::<u8>("test image of 32768 × 32768 pixels", 1 << 30, 0).unwrap_err();
    eprintln!("CHILD-ERROR: {e}");
    assert!(matches!(
        e,
        luz_io::IoError::OutOfMemory {
            kind: luz_io::LimitKind::AddressSpace,
            ..
        }
    ));
    // A small request still works.
    let v = luz_io::try_vec::<u8>("small buffer", 1 << 20, 1).unwrap();
    assert_eq!(v.len(), 1 << 20);
    std::process::exit(4);
}

#[test]
fn too_large_requests_under_ulimit_v_are_errors() {
    let dir = scratch("vmem");
    let out = run_child("child_big_alloc", "-v 262144", &dir.join("unused"));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(4), "child: {stderr}");
    assert!(
        stderr.contains("CHILD-ERROR: test image of 32768 × 32768 pixels needs 1073741824 bytes")
            && stderr.contains("RLIMIT_AS"),
        "the refusal names the request, the bytes and the limit: {stderr}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_failed_encoder_leaves_no_file_and_no_temporary() {
    let dir = scratch("encoder");
    let path = dir.join("never.png");
    let r = luz_io::write_with(&path, |w| {
        w.write_all(b"half a header")?;
        Err(std::io::Error::other("encoder gave up"))
    });
    assert!(r.unwrap_err().to_string().contains("never.png"));
    assert!(!path.exists());
    assert!(temporaries(&dir).is_empty());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_dropped_file_is_not_committed() {
    let dir = scratch("drop");
    let path = dir.join("a.txt");
    luz_io::write_bytes(&path, b"old").unwrap();
    {
        let mut f = luz_io::AtomicFile::create(&path).unwrap();
        f.write_all(b"new but abandoned").unwrap();
    }
    assert_eq!(std::fs::read(&path).unwrap(), b"old");
    assert!(temporaries(&dir).is_empty());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn errors_name_the_path() {
    let dir = scratch("names");
    let e = luz_io::write_bytes(dir.join("missing/dir/out.obj"), b"x").unwrap_err();
    assert!(e.to_string().contains("missing/dir/out.obj"), "{e}");
    let e = luz_io::write_bytes(&dir, b"x").unwrap_err();
    assert!(e.to_string().contains("is a directory"), "{e}");
    let e = luz_io::open(&dir).unwrap_err();
    assert!(e.to_string().contains("is a directory"), "{e}");
    let file = dir.join("afile");
    luz_io::write_bytes(&file, b"x").unwrap();
    let e = luz_io::create_dir_all(&file).unwrap_err();
    assert!(
        e.to_string()
            .contains("afile exists and is not a directory"),
        "{e}"
    );
    let e = luz_io::create_dir_all(file.join("sub")).unwrap_err();
    assert!(e.to_string().contains("is not a directory"), "{e}");
    let e = luz_io::read(dir.join("nothing.nrrd")).unwrap_err();
    assert!(e.to_string().contains("nothing.nrrd"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

#[cfg(unix)]
#[test]
fn outputs_equal_to_inputs_are_refused_after_resolution() {
    let dir = scratch("same");
    let input = dir.join("ap.png");
    luz_io::write_bytes(&input, b"png").unwrap();
    // Same path, a dotted path, a symbolic link and a hard link all name the input.
    let dotted = dir
        .join(".")
        .join("..")
        .join(dir.file_name().unwrap())
        .join("ap.png");
    let link = dir.join("link.png");
    std::os::unix::fs::symlink(&input, &link).unwrap();
    let hard = dir.join("hard.png");
    std::fs::hard_link(&input, &hard).unwrap();
    for out in [&input, &dotted, &link, &hard] {
        let e = luz_io::check_not_input(out, [&input]).unwrap_err();
        assert!(
            matches!(e, luz_io::IoError::OutputIsInput { .. }),
            "{out:?}"
        );
    }
    luz_io::check_not_input(dir.join("new.png"), [&input]).unwrap();
    // Writing through the symbolic link replaces its target and keeps the link.
    luz_io::write_bytes(&link, b"new").unwrap();
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert_eq!(std::fs::read(&input).unwrap(), b"new");
    std::fs::remove_dir_all(&dir).ok();
}

#[cfg(unix)]
#[test]
fn devices_are_written_directly_and_never_replaced() {
    luz_io::write_bytes("/dev/null", b"discarded").unwrap();
    let meta = std::fs::metadata("/dev/null").unwrap();
    use std::os::unix::fs::FileTypeExt;
    assert!(
        meta.file_type().is_char_device(),
        "/dev/null is still a device"
    );
}

/// The child of `an_interrupted_write_leaves_no_temporary`: starts an atomic write and
/// never finishes it (the parent sends a signal meanwhile); exits 5 if nobody does.
#[test]
fn child_endless_write() {
    if std::env::var(CHILD_ENV).as_deref() != Ok("child_endless_write") {
        return;
    }
    let path = PathBuf::from(std::env::var(FILE_ENV).unwrap());
    let _ = luz_io::write_with(&path, |w| {
        w.write_all(b"ply\nformat binary_little_endian 1.0\n")?;
        w.flush()?;
        for _ in 0..1000 {
            std::thread::sleep(std::time::Duration::from_millis(10));
        }
        Ok(())
    });
    std::process::exit(5);
}

#[cfg(unix)]
#[test]
fn an_interrupted_write_leaves_no_temporary() {
    use std::os::unix::process::ExitStatusExt;
    for (signal, name) in [(libc::SIGINT, "int"), (libc::SIGTERM, "term")] {
        let dir = scratch(&format!("signal-{name}"));
        let path = dir.join("mesh.ply");
        luz_io::write_bytes(&path, b"the previous mesh\n").unwrap();
        let mut child = Command::new(std::env::current_exe().unwrap())
            .args([
                "--exact",
                "child_endless_write",
                "--nocapture",
                "--test-threads=1",
            ])
            .env(CHILD_ENV, "child_endless_write")
            .env(FILE_ENV, &path)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .expect("the child starts");
        // Wait for the write to be under way: its temporary exists.
        let start = std::time::Instant::now();
        while temporaries(&dir).is_empty() && start.elapsed().as_secs() < 5 {
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        assert_eq!(temporaries(&dir).len(), 1, "the write started");
        // SAFETY: kill sends a signal to the child this test started.
        let sent = unsafe { libc::kill(child.id() as libc::pid_t, signal) };
        assert_eq!(sent, 0);
        let status = child.wait().unwrap();
        assert_eq!(
            status.signal(),
            Some(signal),
            "the child ends by the signal: {status:?}"
        );
        assert!(
            temporaries(&dir).is_empty(),
            "SIG{} leaves no temporary: {:?}",
            name.to_uppercase(),
            temporaries(&dir)
        );
        assert_eq!(std::fs::read(&path).unwrap(), b"the previous mesh\n");
        std::fs::remove_dir_all(&dir).ok();
    }
}
