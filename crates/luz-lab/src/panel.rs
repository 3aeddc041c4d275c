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
    write_grid(path, panels, labels, size, panels.len())
}

/// Pastes square sRGB panels of side `size` into rows of `columns` (a shorter last row is
/// centred), [`GAP`] pixels apart, each with its label above it, and writes the image.
/// With as many columns as panels this is [`write_row`].
pub fn write_grid(
    path: &Path,
    panels: &[Vec<u8>],
    labels: &[&str],
    size: u32,
    columns: usize,
) -> crate::Result<()> {
    let n = panels.len().max(1);
    let columns = columns.clamp(1, n);
    let rows = n.div_ceil(columns) as u32;
    let cols = columns as u32;
    let width = cols * size + (cols + 1) * GAP;
    let row_height = size + LABEL + GAP;
    let height = rows * row_height;
    // Top-left corner of panel i (its label strip above it).
    let corner = |i: usize| {
        let (row, col) = ((i / columns) as u32, (i % columns) as u32);
        let in_row = (n - (i / columns) * columns).min(columns) as u32;
        let indent = (cols - in_row) * (size + GAP) / 2;
        (indent + GAP + col * (size + GAP), row * row_height)
    };
    let mut buf = vec![255u8; (width * height * 3) as usize];
    for (i, panel) in panels.iter().enumerate() {
        crate::error::ensure!(
            panel.len() == (size * size * 3) as usize,
            "panel {i} has {} bytes, expected {size}²·3",
            panel.len()
        );
        let (x0, y0) = corner(i);
        for y in 0..size {
            let src = (y * size * 3) as usize;
            let dst = (((y0 + y + LABEL) * width + x0) * 3) as usize;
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
            let (x0, y0) = corner(i);
            let cx = x0 + size / 2;
            root.draw_text(label, &style, (cx as i32, (y0 + LABEL / 2) as i32))
                .map_err(|e| crate::error::err!("drawing label {label}: {e}"))?;
        }
        root.present()
            .map_err(|e| crate::error::err!("drawing labels: {e}"))?;
    }
    let image = image::RgbImage::from_raw(width, height, buf).context("row buffer size")?;
    crate::paths::write_png(path, &image)
}

#[cfg(test)]
mod tests {
    use super::{GAP, LABEL, write_grid, write_row};

    #[test]
    fn a_grid_of_one_row_is_the_row_and_a_short_last_row_is_centred() {
        let dir = crate::gallery::scratch("panel");
        let size = 8u32;
        let panels: Vec<Vec<u8>> = (0..5u8)
            .map(|k| vec![40 * k; (size * size * 3) as usize])
            .collect();
        let labels = ["a", "b", "c", "d", "e"];
        write_row(&dir.join("row.png"), &panels, &labels, size).unwrap();
        write_grid(&dir.join("grid1.png"), &panels, &labels, size, 5).unwrap();
        let row = std::fs::read(dir.join("row.png")).unwrap();
        assert_eq!(row, std::fs::read(dir.join("grid1.png")).unwrap());
        write_grid(&dir.join("grid.png"), &panels, &labels, size, 3).unwrap();
        let grid = image::open(dir.join("grid.png")).unwrap().to_rgb8();
        assert_eq!(grid.width(), 3 * size + 4 * GAP);
        assert_eq!(grid.height(), 2 * (size + LABEL + GAP));
        // Panel 3 (value 120) opens the second row, half a panel in from the left.
        let (x, y) = (GAP + (size + GAP) / 2 + 1, size + LABEL + GAP + LABEL + 1);
        assert_eq!(grid.get_pixel(x, y).0, [120, 120, 120]);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
