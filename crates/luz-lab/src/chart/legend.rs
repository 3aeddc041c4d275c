//! The legend of a chart, below the plot so that it never covers a curve: entries in
//! reading order, in as many columns as fit, long labels wrapped.

use super::Style;
use plotters::prelude::*;

/// Font size of the legend labels (pixels at scale 1).
pub const FONT: u32 = 19;
/// Height of one line of legend text (pixels at scale 1).
const LINE: u32 = 25;
/// Width of an entry's sample line or marker (pixels at scale 1).
const SWATCH: u32 = 30;
/// Space between the sample and the label, and between columns (pixels at scale 1).
const PAD: u32 = 10;
const COLUMN_GAP: u32 = 28;
/// Space above and below the legend (pixels at scale 1).
const MARGIN: u32 = 8;

/// Where each entry of the legend goes, at scale 1.
#[derive(Debug, Clone)]
pub struct Layout {
    /// Entries per row.
    columns: usize,
    /// Width of one column.
    column_width: u32,
    /// Each entry's label, wrapped into lines.
    lines: Vec<Vec<String>>,
    /// Left edge of the legend.
    left: u32,
}

/// Width of `text` in the legend font at scale 1 (an estimate of 0.6 em a character when
/// the font cannot measure it).
fn text_width(text: &str) -> u32 {
    ("sans-serif", FONT)
        .into_font()
        .box_size(text)
        .map_or(text.chars().count() as u32 * FONT * 3 / 5, |(w, _)| w)
}

/// `text` broken into lines no wider than `width` (at word boundaries; a single word wider
/// than that stays whole).
fn wrap(text: &str, width: u32) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    for word in text.split(' ') {
        match lines.last_mut() {
            Some(line) if text_width(&format!("{line} {word}")) <= width => {
                line.push(' ');
                line.push_str(word);
            }
            _ => lines.push(word.to_string()),
        }
    }
    lines
}

impl Layout {
    /// The layout of `labels` across a chart `width` pixels wide (at scale 1).
    pub fn new(labels: &[&str], width: u32) -> Layout {
        let usable = width.saturating_sub(2 * PAD);
        let entry = |w: u32| SWATCH + PAD + w;
        let widest = labels.iter().map(|l| text_width(l)).max().unwrap_or(0);
        let text_room = usable.saturating_sub(SWATCH + PAD).max(1);
        let column_width = entry(widest.min(text_room));
        let columns = (((usable + COLUMN_GAP) / (column_width + COLUMN_GAP)) as usize)
            .clamp(1, labels.len().max(1));
        let lines = labels
            .iter()
            .map(|l| wrap(l, column_width - SWATCH - PAD))
            .collect();
        let used = columns as u32 * column_width + (columns as u32 - 1) * COLUMN_GAP;
        Layout {
            columns,
            column_width,
            lines,
            left: (width.saturating_sub(used)) / 2,
        }
    }

    /// Heights of the rows of entries (the tallest entry of each row).
    fn row_heights(&self) -> Vec<u32> {
        self.lines
            .chunks(self.columns)
            .map(|row| row.iter().map(|l| l.len() as u32).max().unwrap_or(1) * LINE)
            .collect()
    }

    /// Height of the legend (0 without entries), at scale 1.
    pub fn height(&self) -> u32 {
        if self.lines.is_empty() {
            return 0;
        }
        self.row_heights().iter().sum::<u32>() + 2 * MARGIN
    }

    /// Draws the entries on `area` (the strip below the plot) at scale `s`, each with the
    /// sample of its series' `styles` in `colours`.
    pub fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, plotters::coord::Shift>,
        styles: &[(Style, RGBColor)],
        s: u32,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let font = ("sans-serif", FONT * s).into_font().color(&BLACK);
        let heights = self.row_heights();
        let mut top = MARGIN;
        for (row, height) in heights.iter().enumerate() {
            for col in 0..self.columns {
                let i = row * self.columns + col;
                let (Some(lines), Some(&(style, colour))) = (self.lines.get(i), styles.get(i))
                else {
                    continue;
                };
                let x = self.left + col as u32 * (self.column_width + COLUMN_GAP);
                let y = top + LINE / 2;
                swatch(area, style, colour, (x * s) as i32, (y * s) as i32, s)?;
                for (k, line) in lines.iter().enumerate() {
                    let ty = top + k as u32 * LINE + (LINE - FONT) / 2 - 1;
                    area.draw(&Text::new(
                        line.clone(),
                        (((x + SWATCH + PAD) * s) as i32, (ty * s) as i32),
                        font.clone(),
                    ))?;
                }
            }
            top += height;
        }
        Ok(())
    }
}

/// The sample of a series of `style` in `colour`, its left end at (x, y).
fn swatch<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    style: Style,
    colour: RGBColor,
    x: i32,
    y: i32,
    s: u32,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let w = (SWATCH * s) as i32;
    let stroke = colour.stroke_width(2 * s);
    match style {
        Style::Line => area.draw(&PathElement::new(vec![(x, y), (x + w, y)], stroke)),
        Style::LineMarkers => {
            area.draw(&PathElement::new(vec![(x, y), (x + w, y)], stroke))?;
            area.draw(&Circle::new(
                (x + w / 2, y),
                (4 * s) as i32,
                colour.filled(),
            ))
        }
        Style::Markers => area.draw(&Circle::new(
            (x + w / 2, y),
            (6 * s) as i32,
            colour.filled(),
        )),
        Style::Level => {
            let d = w / 4;
            for k in [0, 2] {
                area.draw(&PathElement::new(
                    vec![(x + k * d, y), (x + (k + 1) * d, y)],
                    stroke,
                ))?;
            }
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{Layout, wrap};

    #[test]
    fn short_labels_share_rows_and_long_ones_wrap() {
        crate::chart::register_font();
        let labels = [
            "gman",
            "sobel-tricubic",
            "sman-gray-voxels",
            "sman-binary-voxels",
        ];
        let one_row = Layout::new(&labels, 960);
        assert_eq!(one_row.columns, 4);
        assert_eq!(one_row.row_heights().len(), 1);
        let long = "nearest reciprocal lattice point (cubic Δ = 1 and bcc Δβ = 1/√2: R = 1) of both blobs, drawn at the floor";
        let wrapped = Layout::new(&["GMAN", long], 600);
        assert!(wrapped.lines[1].len() >= 2, "{:?}", wrapped.lines[1]);
        assert_eq!(wrapped.lines[1].join(" "), long);
        assert!(wrapped.height() > one_row.height());
        assert_eq!(wrap("one", 10), ["one"]);
        assert_eq!(Layout::new(&[], 960).height(), 0);
    }
}
