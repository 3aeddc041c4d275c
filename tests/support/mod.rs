//! What the tool's test targets share: running the release binary, the repository's data
//! files, fresh scratch directories and the parts of a run's output the tests read.

#![allow(dead_code)] // each test target uses some of these

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs `luz` (this build's release binary) with `args`.
pub fn luz(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_luz"))
        .args(args)
        .output()
        .expect("the luz binary runs")
}

/// A file of the repository's `data/` folder.
pub fn data(file: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../data")
        .join(file)
        .display()
        .to_string()
}

/// The tooth CT volume (103 × 94 × 161 uint8, raw with its sidecar).
pub fn tooth() -> String {
    data("tooth_103x94x161_uint8.raw")
}

/// A fresh directory for one test's files, named after the test target and `name`.
pub fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "luz-{}-{name}-{}",
        env!("CARGO_CRATE_NAME"),
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The JSON object a successful run printed on stdout.
pub fn json(out: &Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "exit {:?}: {}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    serde_json::from_str(text.trim()).unwrap_or_else(|e| panic!("{e}: {text}"))
}

/// The stderr of a run that must fail.
pub fn failure(args: &[&str]) -> String {
    let out = luz(args);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(
        !out.status.success(),
        "{args:?} succeeded: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    stderr
}
