//! Line and scatter charts written as SVG and PNG with plotters.
//!
//! One mechanism for every chart of the tool: a [`Chart`] holds labelled [`Series`]; axes
//! may be logarithmic (values are plotted as log10 on a linear axis). Every axis takes its
//! ticks and labels from one rule ([`Ticks`]), and every legend sits below the plot, where
//! it covers no curve. PNG text is drawn with the DejaVu Sans font embedded in the binary,
//! so charts render on machines without system fonts.

mod legend;
mod ticks;

pub use ticks::Ticks;

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

static FONT: Once = Once::new();

/// Registers the embedded DejaVu Sans as plotters' "sans-serif" font (once per process).
pub(crate) fn register_font() {
    FONT.call_once(|| {
        let bytes: &'static [u8] = include_bytes!("../../../../assets/fonts/DejaVuSans.ttf");
        // Registration fails only for a corrupt font file, which the embedded one is not;
        // charts then fall back to no text rather than failing.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, bytes);
    });
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Style {
    /// Points joined by a line.
    Line,
    /// Points joined by a line, with markers.
    LineMarkers,
    /// Markers only.
    Markers,
    /// A dashed horizontal line at the y of the first point (a reference level).
    Level,
}

/// One labelled series of (x, y) points.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Data points.
    pub points: Vec<(f64, f64)>,
    /// Drawing style.
    pub style: Style,
}

impl Series {
    /// A series of the given style.
    pub fn new(label: impl Into<String>, points: Vec<(f64, f64)>, style: Style) -> Self {
        Series {
            label: label.into(),
            points,
            style,
        }
    }
}

/// A chart with axes, title and series.
#[derive(Debug, Clone, Default)]
pub struct Chart {
    /// Title above the plot.
    pub title: String,
    /// x axis label.
    pub x_label: String,
    /// y axis label.
    pub y_label: String,
    /// Logarithmic x axis.
    pub x_log: bool,
    /// Logarithmic y axis.
    pub y_log: bool,
    /// The series.
    pub series: Vec<Series>,
}

const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// Width of every chart (pixels; the PNG is drawn at twice this and filtered down, so its
/// lines are antialiased).
pub const WIDTH: u32 = 960;
/// Height of the title, plot and axes of every chart (pixels); the legend adds its rows
/// below.
pub const PLOT_HEIGHT: u32 = 560;
/// Font sizes (pixels at scale 1): title, tick labels, axis descriptions.
const TITLE_FONT: u32 = 26;
const TICK_FONT: u32 = 20;
const AXIS_FONT: u32 = 22;
/// The PNG's drawing scale.
const PNG_SCALE: u32 = 2;

impl Chart {
    /// Writes `stem.svg` and `stem.png` (the stem is a path without extension).
    pub fn write(&self, stem: &Path) -> crate::Result<()> {
        if let Some(parent) = stem.parent() {
            crate::paths::create_dir_all(parent)?;
        }
        let svg = stem.with_extension("svg");
        let png = stem.with_extension("png");
        // Text layout needs the font for the SVG backend too, so register it first.
        register_font();
        let labels: Vec<&str> = self.series.iter().map(|s| s.label.as_str()).collect();
        let legend = legend::Layout::new(&labels, WIDTH);
        let (w, h) = (WIDTH, PLOT_HEIGHT + legend.height());
        let mut text = String::new();
        {
            let root = SVGBackend::with_string(&mut text, (w, h)).into_drawing_area();
            self.draw(&root, &legend, 1)?;
            root.present()
                .map_err(|e| crate::error::err!("drawing {}: {e}", svg.display()))?;
        }
        crate::paths::write(&svg, text)?;
        let s = PNG_SCALE;
        let mut buf = vec![0u8; (w * s * h * s * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut buf, (w * s, h * s)).into_drawing_area();
            self.draw(&root, &legend, s)?;
            root.present()
                .map_err(|e| crate::error::err!("drawing {}: {e}", png.display()))?;
        }
        let image = image::RgbImage::from_raw(w, h, downsample(&buf, w, h, s))
            .ok_or_else(|| crate::error::err!("chart buffer size"))?;
        crate::paths::write_png(&png, &image)?;
        Ok(())
    }

    fn transform(&self, (x, y): (f64, f64)) -> Option<(f64, f64)> {
        let x = if self.x_log { x.log10() } else { x };
        let y = if self.y_log { y.log10() } else { y };
        (x.is_finite() && y.is_finite()).then_some((x, y))
    }

    fn range(&self) -> ((f64, f64), (f64, f64)) {
        let pts: Vec<(f64, f64)> = self
            .series
            .iter()
            .flat_map(|s| s.points.iter().filter_map(|&p| self.transform(p)))
            .collect();
        let lo_hi = |v: &mut dyn Iterator<Item = f64>| {
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for x in v {
                lo = lo.min(x);
                hi = hi.max(x);
            }
            if !lo.is_finite() {
                return (0.0, 1.0);
            }
            let pad = if hi > lo { 0.05 * (hi - lo) } else { 0.5 };
            (lo - pad, hi + pad)
        };
        let xr = lo_hi(&mut pts.iter().map(|p| p.0));
        let yr = lo_hi(&mut pts.iter().map(|p| p.1));
        (xr, yr)
    }

    /// Draws the chart on `root` at scale `s` (every size in pixels times `s`), the plot at
    /// the top and the `legend` below it.
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, plotters::coord::Shift>,
        legend: &legend::Layout,
        s: u32,
    ) -> crate::Result<()>
    where
        DB::ErrorType: 'static,
    {
        let err =
            |e: DrawingAreaErrorKind<DB::ErrorType>| crate::error::err!("drawing chart: {e:?}");
        root.fill(&WHITE).map_err(err)?;
        let (top, bottom) = root.split_vertically(PLOT_HEIGHT * s);
        let ((x0, x1), (y0, y1)) = self.range();
        let (x_ticks, y_ticks) = (
            Ticks::new(x0, x1, self.x_log),
            Ticks::new(y0, y1, self.y_log),
        );
        let px = |v: u32| v * s;
        let mut chart = ChartBuilder::on(&top)
            .caption(&self.title, ("sans-serif", px(TITLE_FONT)))
            .margin(px(15))
            .margin_right(px(30))
            .x_label_area_size(px(62))
            .y_label_area_size(px(105))
            .build_cartesian_2d(
                TickedAxis::new(x0..x1, &x_ticks),
                TickedAxis::new(y0..y1, &y_ticks),
            )
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .x_label_formatter(&|v| x_ticks.label(*v))
            .y_label_formatter(&|v| y_ticks.label(*v))
            .label_style(("sans-serif", px(TICK_FONT)))
            .axis_desc_style(("sans-serif", px(AXIS_FONT)))
            .bold_line_style(RGBColor(200, 200, 200).stroke_width(s))
            .light_line_style(RGBColor(236, 236, 236).stroke_width(s))
            .axis_style(BLACK.stroke_width(s))
            .set_all_tick_mark_size(px(5))
            .draw()
            .map_err(err)?;
        let mut styles = Vec::with_capacity(self.series.len());
        for (i, series) in self.series.iter().enumerate() {
            let color = PALETTE[i % PALETTE.len()];
            styles.push((series.style, color));
            let pts: Vec<(f64, f64)> = series
                .points
                .iter()
                .filter_map(|&p| self.transform(p))
                .collect();
            if pts.is_empty() {
                continue;
            }
            let stroke = color.stroke_width(px(2));
            match series.style {
                Style::Line | Style::LineMarkers => {
                    chart
                        .draw_series(LineSeries::new(pts.clone(), stroke))
                        .map_err(err)?;
                    if series.style == Style::LineMarkers {
                        chart
                            .draw_series(
                                pts.iter()
                                    .map(|&p| Circle::new(p, px(4) as i32, color.filled())),
                            )
                            .map_err(err)?;
                    }
                }
                Style::Markers => {
                    chart
                        .draw_series(
                            pts.iter()
                                .map(|&p| Circle::new(p, px(6) as i32, color.filled())),
                        )
                        .map_err(err)?;
                }
                Style::Level => {
                    let y = pts[0].1;
                    let dashes: Vec<_> = dash_segments(x0, x1, 60)
                        .map(|(a, b)| PathElement::new(vec![(a, y), (b, y)], stroke))
                        .collect();
                    chart.draw_series(dashes).map_err(err)?;
                }
            }
        }
        legend.draw(&bottom, &styles, s).map_err(err)?;
        Ok(())
    }
}

/// A linear plot coordinate whose grid lines are the labelled and unlabelled [`Ticks`].
struct TickedAxis {
    inner: RangedCoordf64,
    major: Vec<f64>,
    minor: Vec<f64>,
}

impl TickedAxis {
    fn new(range: std::ops::Range<f64>, ticks: &Ticks) -> Self {
        TickedAxis {
            inner: range.into(),
            major: ticks.positions(),
            minor: ticks.minor.clone(),
        }
    }
}

impl Ranged for TickedAxis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.inner.map(value, limit)
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.minor.clone()
        } else {
            self.major.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.inner.range()
    }
}

/// The `w`×`h` image of an RGB buffer drawn at `s` times that size, each pixel the mean of
/// its `s`×`s` block (so lines and text come out antialiased).
fn downsample(buf: &[u8], w: u32, h: u32, s: u32) -> Vec<u8> {
    let (w, h, s) = (w as usize, h as usize, s as usize);
    let mut out = vec![0u8; w * h * 3];
    let n = (s * s) as u32;
    for y in 0..h {
        for x in 0..w {
            for c in 0..3 {
                let mut sum = 0u32;
                for dy in 0..s {
                    let row = (y * s + dy) * w * s;
                    for dx in 0..s {
                        sum += u32::from(buf[(row + x * s + dx) * 3 + c]);
                    }
                }
                out[(y * w + x) * 3 + c] = ((sum + n / 2) / n) as u8;
            }
        }
    }
    out
}

/// `n` dash segments covering every other `1/(2n)` of `[x0, x1]`.
fn dash_segments(x0: f64, x1: f64, n: usize) -> impl Iterator<Item = (f64, f64)> {
    let step = (x1 - x0) / (2 * n) as f64;
    (0..n).map(move |i| {
        let a = x0 + 2.0 * i as f64 * step;
        (a, a + step)
    })
}

#[cfg(test)]
mod tests {
    use super::{Chart, PLOT_HEIGHT, Series, Style, WIDTH};

    #[test]
    fn the_legend_goes_below_the_plot_and_the_png_matches_the_svg() {
        let dir = crate::gallery::scratch("chart");
        let chart = Chart {
            title: "t".into(),
            y_log: true,
            series: (0..6)
                .map(|k| {
                    let pts = (1..20)
                        .map(|i| (f64::from(i), f64::from(i * (k + 1))))
                        .collect();
                    Series::new(format!("series number {k}"), pts, Style::LineMarkers)
                })
                .collect(),
            ..Chart::default()
        };
        chart.write(&dir.join("c")).unwrap();
        let png = image::open(dir.join("c.png")).unwrap().to_rgb8();
        assert_eq!(png.width(), WIDTH);
        assert!(
            png.height() > PLOT_HEIGHT,
            "the legend adds rows below the plot"
        );
        let svg = std::fs::read_to_string(dir.join("c.svg")).unwrap();
        assert!(svg.contains(&format!("height=\"{}\"", png.height())));
        assert!(svg.contains("series number 5") && svg.contains("10"));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
