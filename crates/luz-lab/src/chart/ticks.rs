//! Where an axis puts its ticks and what they say: one rule for every chart.
//!
//! A linear axis gets ticks at the multiples of a round step (1, 2 or 5 × 10^k) and labels
//! with as many decimals as the step needs, trailing zeros dropped, so integers read as
//! integers ("5", "10") and decimals are short ("0.2", "0.4"). Very large or very small
//! values share one power of ten ("2×10⁻⁴").
//!
//! A logarithmic axis (its plot coordinate is log10 of the value) gets ticks at the powers
//! of ten, and at 2 and 5 times them when it spans at most three decades. Its labels are
//! plain decimals when every label lies between 0.001 and 10 000 ("0.001", "0.002", "0.01")
//! and powers of ten otherwise ("10⁻⁴", "2×10⁻⁴"): one style per axis.

/// The ticks of one axis, in plot coordinates (log10 of the value on a log axis).
#[derive(Debug, Clone, PartialEq)]
pub struct Ticks {
    /// Labelled ticks: position and label.
    pub major: Vec<(f64, String)>,
    /// Unlabelled grid lines between them.
    pub minor: Vec<f64>,
}

impl Ticks {
    /// The ticks of an axis spanning `lo..hi` (plot coordinates), logarithmic or not.
    pub fn new(lo: f64, hi: f64, log: bool) -> Ticks {
        let (lo, hi) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        if !(lo.is_finite() && hi.is_finite()) || hi - lo <= 0.0 {
            return Ticks {
                major: vec![(
                    lo,
                    if log {
                        short(10f64.powf(lo))
                    } else {
                        short(lo)
                    },
                )],
                minor: Vec::new(),
            };
        }
        if log {
            log_ticks(lo, hi)
        } else {
            linear_ticks(lo, hi, |v| v)
        }
    }

    /// The label of the tick at plot coordinate `at` (the nearest tick; plotters hands the
    /// formatter the positions it was given).
    pub fn label(&self, at: f64) -> String {
        self.major
            .iter()
            .min_by(|a, b| (a.0 - at).abs().total_cmp(&(b.0 - at).abs()))
            .map(|t| t.1.clone())
            .unwrap_or_default()
    }

    /// The positions of the labelled ticks.
    pub fn positions(&self) -> Vec<f64> {
        self.major.iter().map(|t| t.0).collect()
    }
}

/// At most this many intervals between labelled ticks on a linear axis.
const MAX_INTERVALS: f64 = 8.0;

/// The smallest round step (1, 2 or 5 × 10^k) that splits `span` into at most
/// [`MAX_INTERVALS`] intervals.
fn nice_step(span: f64) -> f64 {
    let raw = span / MAX_INTERVALS;
    let magnitude = 10f64.powf(raw.log10().floor());
    let f = raw / magnitude;
    let m = if f <= 1.0 {
        1.0
    } else if f <= 2.0 {
        2.0
    } else if f <= 5.0 {
        5.0
    } else {
        10.0
    };
    m * magnitude
}

/// Linear ticks over the values `lo..hi`, placed at `place(value)` (the identity on a
/// linear axis, log10 inside one decade of a log axis).
fn linear_ticks(lo: f64, hi: f64, place: impl Fn(f64) -> f64) -> Ticks {
    let step = nice_step(hi - lo);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    let values: Vec<f64> = (first..=last).map(|k| k as f64 * step).collect();
    let labels = linear_labels(&values, step);
    let sub = if (step / 10f64.powf(step.log10().floor()) - 2.0).abs() < 1e-9 {
        4.0
    } else {
        5.0
    };
    let minor_step = step / sub;
    let minor = ((lo / minor_step).ceil() as i64..=(hi / minor_step).floor() as i64)
        .filter(|k| k.rem_euclid(sub as i64) != 0)
        .map(|k| place(k as f64 * minor_step))
        .collect();
    Ticks {
        major: values.iter().map(|&v| place(v)).zip(labels).collect(),
        minor,
    }
}

/// Labels of the linear ticks `values`, `step` apart: decimals as the step needs, or a
/// shared power of ten when the values are very large or the step very small.
fn linear_labels(values: &[f64], step: f64) -> Vec<String> {
    let biggest = values.iter().fold(0f64, |m, v| m.max(v.abs()));
    let decimals = (-step.log10()).ceil().max(0.0) as usize;
    if biggest == 0.0 || ((1e-3..1e5).contains(&biggest) && decimals <= 5) {
        return values.iter().map(|&v| fixed(v, decimals)).collect();
    }
    let e = biggest.log10().floor() as i32;
    let scale = 10f64.powi(e);
    let decimals = (-(step / scale).log10()).ceil().max(0.0) as usize;
    values
        .iter()
        .map(|&v| {
            if v.abs() < step * 1e-6 {
                "0".into()
            } else {
                format!("{}×10{}", fixed(v / scale, decimals), superscript(e))
            }
        })
        .collect()
}

/// Ticks of a log axis whose plot coordinates (log10 of the values) span `lo..hi`.
fn log_ticks(lo: f64, hi: f64) -> Ticks {
    let span = hi - lo;
    let multiples: &[f64] = if span > 3.0 {
        &[1.0]
    } else if span > 1.2 {
        &[1.0, 2.0, 5.0]
    } else {
        &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]
    };
    // Powers of ten every `stride` decades when there are many.
    let decades = hi.floor() as i32 - lo.ceil() as i32 + 1;
    let stride = (decades.max(1) + 7) / 8;
    let mut labelled: Vec<(i32, f64)> = Vec::new();
    let mut minor = Vec::new();
    for e in (lo.floor() as i32)..=(hi.ceil() as i32) {
        for m in 1..10 {
            let m = f64::from(m);
            let at = m.log10() + f64::from(e);
            if at < lo - 1e-9 || at > hi + 1e-9 {
                continue;
            }
            let label = multiples.contains(&m) && (m != 1.0 || e.rem_euclid(stride) == 0);
            if label {
                labelled.push((e, m));
            } else if span <= 6.0 || m == 1.0 {
                minor.push(at);
            }
        }
    }
    if labelled.len() < 3 && span < 1.0 {
        // A narrow range inside one decade: round linear steps of the values.
        return linear_ticks(10f64.powf(lo), 10f64.powf(hi), f64::log10);
    }
    let decimal = labelled
        .iter()
        .all(|&(e, m)| (1e-3..=1e4).contains(&(m * 10f64.powi(e))));
    let major = labelled
        .iter()
        .map(|&(e, m)| {
            let at = m.log10() + f64::from(e);
            let label = if decimal {
                fixed(m * 10f64.powi(e), (-e).max(0) as usize)
            } else if m == 1.0 {
                format!("10{}", superscript(e))
            } else {
                format!("{m}×10{}", superscript(e))
            };
            (at, label)
        })
        .collect();
    Ticks { major, minor }
}

/// `v` with `decimals` decimals, trailing zeros (and a trailing point) dropped; "0" for
/// zero and for values that round to it ("-0" never).
fn fixed(v: f64, decimals: usize) -> String {
    let mut s = format!("{v:.decimals$}");
    if s.contains('.') {
        let trimmed = s.trim_end_matches('0').trim_end_matches('.').len();
        s.truncate(trimmed);
    }
    if s == "-0" { "0".into() } else { s }
}

/// A lone value in the same style: short decimals, or a power of ten outside 0.001 … 10⁵.
fn short(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 || !a.is_finite() {
        return if a == 0.0 { "0".into() } else { v.to_string() };
    }
    if (1e-3..1e5).contains(&a) {
        let decimals = (2 - a.log10().floor() as i32).clamp(0, 5) as usize;
        return fixed(v, decimals);
    }
    let e = a.log10().floor() as i32;
    format!("{}×10{}", fixed(v / 10f64.powi(e), 2), superscript(e))
}

/// `e` in superscript digits ("⁻³").
fn superscript(e: i32) -> String {
    const DIGITS: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let mut s = String::new();
    if e < 0 {
        s.push('⁻');
    }
    for c in e.unsigned_abs().to_string().chars() {
        s.push(DIGITS[c.to_digit(10).unwrap_or(0) as usize]);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::Ticks;

    fn labels(t: &Ticks) -> Vec<&str> {
        t.major.iter().map(|m| m.1.as_str()).collect()
    }

    #[test]
    fn integers_read_as_integers_and_decimals_carry_no_trailing_zeros() {
        let it = Ticks::new(0.3, 15.7, false);
        assert_eq!(labels(&it), ["2", "4", "6", "8", "10", "12", "14"]);
        let r = Ticks::new(-0.05, 1.05, false);
        assert_eq!(labels(&r), ["0", "0.2", "0.4", "0.6", "0.8", "1"]);
        let d = Ticks::new(29.5, 42.5, false);
        assert_eq!(labels(&d), ["30", "32", "34", "36", "38", "40", "42"]);
        let small = Ticks::new(-1.0e-4, 5.5e-4, false);
        assert_eq!(
            labels(&small),
            [
                "-1×10⁻⁴",
                "0",
                "1×10⁻⁴",
                "2×10⁻⁴",
                "3×10⁻⁴",
                "4×10⁻⁴",
                "5×10⁻⁴"
            ]
        );
        // Grid lines between the labels, none on them.
        assert!(
            it.minor
                .iter()
                .all(|m| it.positions().iter().all(|p| (p - m).abs() > 1e-9))
        );
    }

    #[test]
    fn log_axes_label_powers_of_ten_in_one_style() {
        // Two decades: 1, 2 and 5 times the powers; one label is below 0.001, so all are
        // powers of ten.
        let rms = Ticks::new(2.3e-4f64.log10(), 1.3e-2f64.log10(), true);
        assert_eq!(labels(&rms), ["5×10⁻⁴", "10⁻³", "2×10⁻³", "5×10⁻³", "10⁻²"]);
        let r = Ticks::new(1e-3f64.log10() - 0.1, 0.2f64.log10(), true);
        assert_eq!(
            labels(&r),
            [
                "0.001", "0.002", "0.005", "0.01", "0.02", "0.05", "0.1", "0.2"
            ]
        );
        // Many decades: the powers alone, every third one past sixteen.
        let wide = Ticks::new(-18.9, 0.1, true);
        assert_eq!(labels(&wide)[..3], ["10⁻¹⁸", "10⁻¹⁵", "10⁻¹²"]);
        assert_eq!(labels(&wide).last(), Some(&"10⁰"));
        let seconds = Ticks::new(-3.2, 0.05, true);
        assert_eq!(labels(&seconds), ["0.001", "0.01", "0.1", "1"]);
        // Inside one decade: every multiple, or round linear steps when that is too few.
        let narrow = Ticks::new(0.3f64.log10(), 0.75f64.log10(), true);
        assert_eq!(labels(&narrow), ["0.3", "0.4", "0.5", "0.6", "0.7"]);
        let tiny = Ticks::new(0.0101f64.log10(), 0.0109f64.log10(), true);
        assert!(labels(&tiny).len() >= 3, "{:?}", labels(&tiny));
        assert_eq!(tiny.label(0.0104f64.log10()), "0.0104");
    }

    #[test]
    fn a_degenerate_axis_has_one_tick() {
        assert_eq!(labels(&Ticks::new(2.0, 2.0, false)), ["2"]);
        assert_eq!(labels(&Ticks::new(-3.0, -3.0, true)), ["0.001"]);
    }
}
