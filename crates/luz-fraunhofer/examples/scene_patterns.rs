//! Writes the aperture patterns that luz-trace's built-in diffraction scenes use as
//! textures: `circle.exr`, `hexagon.exr` and `cd-pit.exr` in
//! `crates/luz-trace/scenes/patterns/` (linear 32-bit float RGB, corner-centred).
//!
//! Each is the colour pattern of a 64² aperture over 256² frequency bins (4× padding): the
//! far-field intensity (theory §6), log display `LogSquared { weight: 2000 }` normalised to
//! its peak, the thesis composite (red at 645 nm, green and blue the same pattern sampled
//! at 526 and 444 nm), then scaled so that the largest channel value is 1 (as luz-trace's
//! `PatternTexture::normalized`). The apertures:
//!
//! * `circle`: a disc of radius 5 pixels;
//! * `hexagon`: a regular hexagon of circumradius 6 pixels;
//! * `cd-pit`: one CD pit at 1/8 of the shortest pit length per pixel (8 pixels long, as
//!   `luz pattern --aperture cd-pit`): a pit of a pixel or two would give a featureless
//!   pattern that fills the whole texture.
//!
//! The scene files refer to them as `pattern = "patterns/hexagon.exr"`; luz-trace reads
//! them without depending on luz-fraunhofer. Regenerate them after a change to the
//! far-field, display or composite code, and check that the stored files are current:
//!
//! ```text
//! cargo run --release -p luz-fraunhofer --example scene_patterns           # write
//! cargo run --release -p luz-fraunhofer --example scene_patterns -- --check # compare
//! ```
//!
//! An optional further argument is the output folder (default: the scenes' `patterns/`).

use luz_fraunhofer::{Aperture, FarField, Form, Normalisation, RgbImage, thesis_composite};
use std::path::{Path, PathBuf};

/// Any error, for an example's `main`.
type BoxError = Box<dyn std::error::Error>;

/// The three pattern names, as used in the file names.
pub const NAMES: [&str; 3] = ["circle", "hexagon", "cd-pit"];

/// The normalised colour pattern of aperture `name` (see the module doc).
pub fn pattern(name: &str) -> Result<RgbImage, BoxError> {
    let aperture = match name {
        "circle" => Aperture::circle(64, 5.0, 1e-6, 4)?,
        "hexagon" => Aperture::hexagon(64, 6.0, 1e-6, 4)?,
        "cd-pit" => Aperture::cd_pit(64, luz_fraunhofer::aperture::cd::SHORTEST_PIT / 8.0, 4)?,
        other => return Err(format!("unknown pattern `{other}`").into()),
    };
    let intensity = FarField::new(64, 64, 4)?.intensity(&aperture)?;
    let shown = intensity.display(Form::LogSquared { weight: 2000.0 }, Normalisation::Peak)?;
    let rgb = thesis_composite(&shown);
    // Largest channel value to 1, dividing each value as PatternTexture::normalized does.
    let peak = rgb
        .pixels()
        .iter()
        .map(|p| p[0].max(p[1]).max(p[2]))
        .fold(0.0, f32::max);
    let (w, h, layout) = (rgb.width(), rgb.height(), rgb.layout());
    let mut pixels = rgb.into_pixels();
    if peak > 0.0 {
        for p in &mut pixels {
            for c in p.iter_mut() {
                *c /= peak;
            }
        }
    }
    Ok(RgbImage::from_pixels(w, h, layout, pixels)?)
}

/// The default output folder: the scene files' `patterns/`.
pub fn default_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../luz-trace/scenes/patterns")
}

/// The largest difference between the stored `dir/NAME.exr` and the computed pattern
/// (infinite if the sizes differ).
pub fn stored_difference(dir: &Path, name: &str) -> Result<f32, BoxError> {
    let image = pattern(name)?;
    let (w, h, stored) = read_exr(&dir.join(format!("{name}.exr")))?;
    if (w, h) != (image.width(), image.height()) {
        return Ok(f32::INFINITY);
    }
    Ok(stored
        .iter()
        .flatten()
        .zip(image.pixels().iter().flatten())
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f32::max))
}

/// Reads an RGB float EXR into row-major pixels.
fn read_exr(path: &Path) -> Result<(usize, usize, Vec<[f32; 3]>), BoxError> {
    use exr::prelude::*;
    let image = read_first_rgba_layer_from_file(
        path,
        |res: Vec2<usize>, _| (res, vec![[0.0f32; 3]; res.width() * res.height()]),
        |(res, px): &mut (Vec2<usize>, Vec<[f32; 3]>),
         pos: Vec2<usize>,
         (r, g, b, _a): (f32, f32, f32, f32)| {
            px[pos.y() * res.width() + pos.x()] = [r, g, b];
        },
    )?;
    let (res, px) = image.layer_data.channel_data.pixels;
    Ok((res.width(), res.height(), px))
}

fn main() -> Result<(), BoxError> {
    let mut check = false;
    let mut dir = default_dir();
    for arg in std::env::args().skip(1) {
        if arg == "--check" {
            check = true;
        } else {
            dir = PathBuf::from(arg);
        }
    }
    let mut stale = Vec::new();
    for name in NAMES {
        let path = dir.join(format!("{name}.exr"));
        if check {
            let diff = stored_difference(&dir, name)?;
            println!("{}: max |stored - computed| = {diff:e}", path.display());
            if diff != 0.0 {
                stale.push(name);
            }
        } else {
            let image = pattern(name)?;
            std::fs::create_dir_all(&dir)?;
            image.write(&path)?;
            println!("{}: {}x{}", path.display(), image.width(), image.height());
        }
    }
    if !stale.is_empty() {
        return Err(format!(
            "stale patterns: {} (rerun without --check)",
            stale.join(", ")
        )
        .into());
    }
    Ok(())
}
