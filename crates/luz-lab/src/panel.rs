//! Labelled side-by-side panels: the layout of the thesis's comparison figures (Fig 4.3/4.4),
//! written by `luz render --normals a,b,c` and the demo.

use crate::Context as _;
use plotters::prelude::*;
use std::path::Path;

/// Height of the label strip above the panels (pixels).
pub const LABEL: u32 = 26;
/// Gap between panels and around them (pixels).
pub const GAP: u32 = 4;

/// Pastes square sRGB panels of side `size` into one row with a [`GAP`]-pixel gap and
/// writes it with each panel's label above it.
pub fn write_row(path: &Path, panels: &[Vec<u8>], labels: &[&str], size: u32) -> crate::Result<()> {
    let n = panels.len() as u32;
    let width = n * size + (n + 1) * GAP;
    let height = size + LABEL + GAP;
    let mut buf = vec![255u8; (width * height * 3) as usize];
    for (i, panel) in panels.iter().enumerate() {
        crate::error::ensure!(
            panel.len() == (size * size * 3) as usize,
            "panel {i} has {} bytes, expected {size}²·3",
            panel.len()
        );
        let x0 = GAP + i as u32 * (size + GAP);
        for y in 0..size {
            let src = (y * size * 3) as usize;
            let dst = (((y + LABEL) * width + x0) * 3) as usize;
            buf[dst..dst + (size * 3) as usize]
                .copy_from_slice(&panel[src..src + (size * 3) as usize]);
        }
    }
    crate::chart::register_font();
    {
        let root = BitMapBackend::with_buffer(&mut buf, (width, height)).into_drawing_area();
        let style = TextStyle::from(("sans-serif", 18).into_font())
            .color(&BLACK)
            .pos(plotters::style::text_anchor::Pos::new(
                plotters::style::text_anchor::HPos::Center,
                plotters::style::text_anchor::VPos::Center,
            ));
        for (i, label) in labels.iter().enumerate() {
            let cx = GAP + i as u32 * (size + GAP) + size / 2;
            root.draw_text(label, &style, (cx as i32, (LABEL / 2) as i32))
                .map_err(|e| crate::error::err!("drawing label {label}: {e}"))?;
        }
        root.present()
            .map_err(|e| crate::error::err!("drawing labels: {e}"))?;
    }
    let image = image::RgbImage::from_raw(width, height, buf).context("row buffer size")?;
    crate::paths::write_png(path, &image)
}
