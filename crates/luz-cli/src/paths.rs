//! Where the tool finds the repository's data and built-in scenes.

use std::path::{Path, PathBuf};

/// The repository's `data/` directory: `LUZ_DATA` if set, else `data/` next to the
/// workspace root this binary was built from, else `./data`.
pub fn data_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("LUZ_DATA") {
        return PathBuf::from(d);
    }
    let built = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data");
    if built.is_dir() {
        return built;
    }
    PathBuf::from("data")
}

/// The built-in scenes: `LUZ_SCENES` if set, else `crates/luz-trace/scenes/` of the
/// workspace this binary was built from, else `./scenes`.
pub fn scenes_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("LUZ_SCENES") {
        return PathBuf::from(d);
    }
    let built = Path::new(env!("CARGO_MANIFEST_DIR")).join("../luz-trace/scenes");
    if built.is_dir() {
        return built;
    }
    PathBuf::from("scenes")
}
