//! Line and scatter charts written as SVG and PNG with plotters.
//!
//! One mechanism for every chart of the tool: a [`Chart`] holds labelled [`Series`]; axes
//! may be logarithmic (values are plotted as log10 on a linear axis and labelled as powers
//! of ten). PNG text is drawn with the DejaVu Sans font embedded in the binary, so charts
//! render on machines without system fonts.

use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

static FONT: Once = Once::new();

/// Registers the embedded DejaVu Sans as plotters' "sans-serif" font (once per process).
pub(crate) fn register_font() {
    FONT.call_once(|| {
        let bytes: &'static [u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");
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
        let mut text = String::new();
        {
            let root = SVGBackend::with_string(&mut text, (900, 600)).into_drawing_area();
            self.draw(&root)?;
            root.present()
                .map_err(|e| crate::error::err!("drawing {}: {e}", svg.display()))?;
        }
        crate::paths::write(&svg, text)?;
        let (w, h) = (900u32, 600u32);
        let mut buf = vec![0u8; (w * h * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
            self.draw(&root)?;
            root.present()
                .map_err(|e| crate::error::err!("drawing {}: {e}", png.display()))?;
        }
        let image = image::RgbImage::from_raw(w, h, buf)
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

    /// The corner of the plot holding the fewest points (upper right on a tie), so the legend
    /// hides as little data as possible: each corner is a box of 40 % × 22 % of the plot, about a legend of five entries.
    fn legend_corner(&self) -> SeriesLabelPosition {
        let ((x0, x1), (y0, y1)) = self.range();
        let unit: Vec<(f64, f64)> = self
            .series
            .iter()
            .flat_map(|s| s.points.iter().filter_map(|&p| self.transform(p)))
            .map(|(x, y)| ((x - x0) / (x1 - x0), (y - y0) / (y1 - y0)))
            .collect();
        let count = |right: bool, upper: bool| {
            unit.iter()
                .filter(|&&(x, y)| {
                    (if right { x > 0.6 } else { x < 0.4 })
                        && (if upper { y > 0.78 } else { y < 0.22 })
                })
                .count()
        };
        [
            (SeriesLabelPosition::UpperRight, count(true, true)),
            (SeriesLabelPosition::UpperLeft, count(false, true)),
            (SeriesLabelPosition::LowerRight, count(true, false)),
            (SeriesLabelPosition::LowerLeft, count(false, false)),
        ]
        .into_iter()
        .min_by_key(|&(_, n)| n)
        .map_or(SeriesLabelPosition::UpperRight, |(corner, _)| corner)
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, plotters::coord::Shift>,
    ) -> crate::Result<()>
    where
        DB::ErrorType: 'static,
    {
        let err =
            |e: DrawingAreaErrorKind<DB::ErrorType>| crate::error::err!("drawing chart: {e:?}");
        root.fill(&WHITE).map_err(err)?;
        let ((x0, x1), (y0, y1)) = self.range();
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, ("sans-serif", 24))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(80)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(err)?;
        let (x_log, y_log) = (self.x_log, self.y_log);
        // Ticks of a linear axis that are zero up to rounding (e.g. -2.2e-16) print as 0.
        let fmt = |log: bool, span: f64, v: f64| -> String {
            if log {
                format_number(10f64.powf(v))
            } else if v.abs() < 1e-9 * span {
                "0".into()
            } else {
                format_number(v)
            }
        };
        let (x_span, y_span) = (x1 - x0, y1 - y0);
        chart
            .configure_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .x_label_formatter(&|v| fmt(x_log, x_span, *v))
            .y_label_formatter(&|v| fmt(y_log, y_span, *v))
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 17))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(err)?;
        for (i, s) in self.series.iter().enumerate() {
            let color = PALETTE[i % PALETTE.len()];
            let pts: Vec<(f64, f64)> = s.points.iter().filter_map(|&p| self.transform(p)).collect();
            if pts.is_empty() {
                continue;
            }
            let label = s.label.clone();
            match s.style {
                Style::Line | Style::LineMarkers => {
                    chart
                        .draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))
                        .map_err(err)?
                        .label(label)
                        .legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                        });
                    if s.style == Style::LineMarkers {
                        chart
                            .draw_series(pts.iter().map(|&p| Circle::new(p, 3, color.filled())))
                            .map_err(err)?;
                    }
                }
                Style::Markers => {
                    chart
                        .draw_series(pts.iter().map(|&p| Circle::new(p, 5, color.filled())))
                        .map_err(err)?
                        .label(label)
                        .legend(move |(x, y)| Circle::new((x + 10, y), 5, color.filled()));
                }
                Style::Level => {
                    let y = pts[0].1;
                    let dashes: Vec<_> = dash_segments(x0, x1, 60)
                        .map(|(a, b)| PathElement::new(vec![(a, y), (b, y)], color.stroke_width(2)))
                        .collect();
                    chart
                        .draw_series(dashes)
                        .map_err(err)?
                        .label(label)
                        .legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 8, y)], color.stroke_width(2))
                        });
                }
            }
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .position(self.legend_corner())
            .draw()
            .map_err(err)?;
        Ok(())
    }
}

/// `n` dash segments covering every other `1/(2n)` of `[x0, x1]`.
fn dash_segments(x0: f64, x1: f64, n: usize) -> impl Iterator<Item = (f64, f64)> {
    let step = (x1 - x0) / (2 * n) as f64;
    (0..n).map(move |i| {
        let a = x0 + 2.0 * i as f64 * step;
        (a, a + step)
    })
}

/// Short human form of a number for axis labels: three significant digits, so that the
/// ticks of a log axis (placed at fractional powers of ten, e.g. 10^-2.8 = 1.58e-3) read
/// as their true values.
pub fn format_number(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 || !a.is_finite() {
        return if a == 0.0 { "0".into() } else { v.to_string() };
    }
    if !(1e-3..1e5).contains(&a) {
        return format!("{v:.2e}");
    }
    let digits = (2 - a.log10().floor() as i32).clamp(0, 5) as usize;
    format!("{v:.digits$}")
}

#[cfg(test)]
mod tests {
    use super::{Chart, Series, Style, format_number};
    use plotters::prelude::SeriesLabelPosition;

    #[test]
    fn legend_goes_to_the_emptiest_corner() {
        let chart = |points: Vec<(f64, f64)>| Chart {
            series: vec![Series::new("s", points, Style::LineMarkers)],
            ..Chart::default()
        };
        let rising = chart((0..10).map(|i| (f64::from(i), f64::from(i))).collect());
        assert!(matches!(
            rising.legend_corner(),
            SeriesLabelPosition::UpperLeft
        ));
        let falling = chart((0..10).map(|i| (f64::from(i), f64::from(-i))).collect());
        assert!(matches!(
            falling.legend_corner(),
            SeriesLabelPosition::UpperRight
        ));
    }

    #[test]
    fn labels_keep_three_significant_digits() {
        assert_eq!(format_number(10f64.powf(-2.8)), "0.00158");
        assert_eq!(format_number(10f64.powf(-2.6)), "0.00251");
        assert_eq!(format_number(0.0159), "0.0159");
        assert_eq!(format_number(6.31e-4), "6.31e-4");
        assert_eq!(format_number(25.12), "25.1");
        assert_eq!(format_number(1.5), "1.50");
        assert_eq!(format_number(158.4), "158");
        assert_eq!(format_number(-0.5), "-0.500");
        assert_eq!(format_number(0.0), "0");
        assert_eq!(format_number(2.0e6), "2.00e6");
    }
}
