//! Where the repository's data and built-in scenes are, and atomic file output.

use crate::error::{Context as _, Result};
use std::path::{Path, PathBuf};

/// The repository's `data/` directory: `LUZ_DATA` if set, else `data/` next to the
/// workspace root this library was built from, else `./data`.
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
/// workspace this library was built from, else `./scenes`.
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

/// Writes `contents` to `path` atomically (a temporary file beside it, then a rename), so a
/// failed write never leaves a truncated file or destroys the previous one; errors name
/// the path.
pub fn write(path: impl AsRef<Path>, contents: impl AsRef<[u8]>) -> Result<()> {
    Ok(luz_io::write_bytes(path, contents.as_ref())?)
}

/// Creates a directory and its parents; a path that exists as a file is an error naming it.
pub fn create_dir_all(path: impl AsRef<Path>) -> Result<()> {
    Ok(luz_io::create_dir_all(path)?)
}

/// Writes an sRGB image as PNG, atomically (see [`write()`]).
pub fn write_png(path: &Path, image: &image::RgbImage) -> Result<()> {
    let mut bytes = Vec::new();
    image
        .write_to(
            &mut std::io::Cursor::new(&mut bytes),
            image::ImageFormat::Png,
        )
        .with_context(|| format!("encoding {}", path.display()))?;
    write(path, bytes)
}
