//! Patterns: real images over frequency bins, their layouts, display forms and normalisations,
//! wrapped sampling and the azimuthal (radial) profile (theory §6).
//!
//! Layouts. [`Layout::Corner`] is the natural DFT order: index i holds the signed frequency
//! k = i for i < ⌈n/2⌉ and k = i − n above (numpy's `fftfreq` order), so zero frequency sits
//! at index 0 and, with wrapped coordinates, at every corner. [`Layout::Centred`] holds
//! frequency k at index k + ⌊n/2⌋ (numpy's `fftshift`). The conversion is an exact cyclic
//! shift for even and odd sizes.

use crate::error::{FraunhoferError, Result, invalid};
use rayon::prelude::*;

/// Where zero frequency sits in a pattern image.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layout {
    /// Zero frequency at index (0, 0) (natural DFT order; wraps to all four corners).
    Corner,
    /// Zero frequency at index (⌊w/2⌋, ⌊h/2⌋).
    Centred,
}

#[allow(non_upper_case_globals)]
impl Layout {
    /// The former, American name of [`Layout::Centred`].
    #[deprecated(note = "use Layout::Centred (the API spells the British way)")]
    pub const Centered: Layout = Layout::Centred;
}

/// The display forms of the thesis (theory §6).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Form {
    /// |F| = √I.
    Modulus,
    /// |F|² = I.
    Squared,
    /// ln(1 + w · I / I_max): the logarithm of the intensity with a weight w > 0, which
    /// lifts the faint outer rings; 0 where I = 0.
    LogSquared {
        /// The weight w.
        weight: f32,
    },
}

/// How display values are scaled after the form is applied.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Normalisation {
    /// Leave the values as they are.
    None,
    /// Divide by the maximum (the peak becomes 1).
    Peak,
    /// Divide by the maximum over bins farther than `radius` bins from zero frequency, so
    /// the central lobe saturates and the side lobes fill the range.
    ExcludingPeak {
        /// Radius of the excluded disc, in bins.
        radius: f64,
    },
    /// Divide by the sum of all values (the values sum to 1).
    Energy,
}

/// Signed frequency of index `i` of `n` in the corner layout.
pub fn frequency_of_index(i: usize, n: usize) -> i64 {
    if 2 * i < n {
        i as i64
    } else {
        i as i64 - n as i64
    }
}

/// Index of zero frequency along an axis of `n` bins in `layout`.
pub fn zero_index(layout: Layout, n: usize) -> usize {
    match layout {
        Layout::Corner => 0,
        Layout::Centred => n / 2,
    }
}

/// Cyclically shifts row-major `data` of `w × h` from `from` to `to` layout (exact for
/// even and odd sizes).
pub fn convert_layout<T: Copy + Send + Sync>(
    data: &[T],
    w: usize,
    h: usize,
    from: Layout,
    to: Layout,
) -> Vec<T> {
    if from == to {
        // In parallel: a copy of a large image is bound by the first touches of its fresh
        // pages, which the threads then share.
        return data.par_iter().copied().collect();
    }
    // out index (x, y) holds in index (x + sx, y + sy) mod (w, h).
    let (sx, sy) = match (from, to) {
        (Layout::Corner, Layout::Centred) => (w - w / 2, h - h / 2),
        _ => (w / 2, h / 2),
    };
    let mut out = Vec::with_capacity(data.len());
    for y in 0..h {
        let row = &data[((y + sy) % h) * w..((y + sy) % h + 1) * w];
        out.extend_from_slice(&row[sx % w..]);
        out.extend_from_slice(&row[..sx % w]);
    }
    out
}

/// Radius of bin (x, y) from zero frequency, in bins of the x axis (y scaled by w/h).
pub(crate) fn radius_of(x: usize, y: usize, w: usize, h: usize, layout: Layout) -> f64 {
    let (kx, ky) = signed_frequency(x, y, w, h, layout);
    (kx as f64).hypot(ky as f64 * w as f64 / h as f64)
}

/// Signed frequency (kx, ky) of pixel (x, y).
pub fn signed_frequency(x: usize, y: usize, w: usize, h: usize, layout: Layout) -> (i64, i64) {
    match layout {
        Layout::Corner => (frequency_of_index(x, w), frequency_of_index(y, h)),
        Layout::Centred => (x as i64 - (w / 2) as i64, y as i64 - (h / 2) as i64),
    }
}

/// Applies a display form and a normalisation in place to interleaved values with
/// `channels` values per pixel (one common scale for all channels). A zero or non-finite
/// divisor leaves the values unscaled, so an all-zero pattern stays zero (never NaN).
pub fn apply_display(
    values: &mut [f32],
    channels: usize,
    size: (usize, usize),
    layout: Layout,
    form: Form,
    normalisation: Normalisation,
) -> Result<()> {
    let (w, h) = size;
    check_display(form, normalisation)?;
    let max_of = |v: &[f32]| v.par_iter().cloned().reduce(|| 0.0f32, f32::max);
    let mut known_max = None;
    match form {
        Form::Modulus => values.par_iter_mut().for_each(|v| *v = v.max(0.0).sqrt()),
        Form::Squared => {}
        Form::LogSquared { weight } => {
            let peak = max_of(values);
            if peak > 0.0 && peak.is_finite() {
                let k = weight / peak;
                values
                    .par_iter_mut()
                    .for_each(|v| *v = (v.max(0.0) * k).ln_1p());
                // The maximum is now ln(1 + w), at the former peak.
                known_max = Some(weight.ln_1p());
            }
        }
    }
    let divisor = match normalisation {
        Normalisation::None => 1.0,
        Normalisation::Peak => f64::from(known_max.unwrap_or_else(|| max_of(values))),
        Normalisation::ExcludingPeak { radius } => values
            .par_chunks(channels * w)
            .enumerate()
            .map(|(y, row)| {
                row.chunks(channels)
                    .enumerate()
                    .filter(|(x, _)| radius_of(*x, y, w, h, layout) > radius)
                    .flat_map(|(_, px)| px.iter().cloned())
                    .fold(0.0f32, f32::max)
            })
            .reduce(|| 0.0f32, f32::max)
            .into(),
        Normalisation::Energy => values.par_iter().map(|&v| f64::from(v)).sum::<f64>(),
    };
    if divisor > 0.0 && divisor.is_finite() && divisor != 1.0 {
        let s = (1.0 / divisor) as f32;
        values.par_iter_mut().for_each(|v| *v *= s);
    }
    Ok(())
}

/// Refuses a log weight that is not finite and > 0 and an excluded radius that is not
/// finite and ≥ 0.
fn check_display(form: Form, normalisation: Normalisation) -> Result<()> {
    if let Form::LogSquared { weight } = form
        && !(weight.is_finite() && weight > 0.0)
    {
        return Err(invalid("log weight", weight, "must be finite and > 0"));
    }
    if let Normalisation::ExcludingPeak { radius } = normalisation
        && !(radius.is_finite() && radius >= 0.0)
    {
        return Err(invalid("excluded radius", radius, "must be finite and ≥ 0"));
    }
    Ok(())
}

/// [`apply_display`] of log-squared with peak normalisation on one channel, as one pass
/// from `values` into a new buffer: `ln(1 + max(v, 0) · w / peak) · s`, the same two
/// roundings in the same order as the form's pass and then the scaling pass. None where
/// that shortcut does not apply (another form or normalisation, a peak that is not
/// positive and finite).
fn log_squared_peak(
    values: &[f32],
    form: Form,
    normalisation: Normalisation,
) -> Option<Result<Vec<f32>>> {
    let (Form::LogSquared { weight }, Normalisation::Peak) = (form, normalisation) else {
        return None;
    };
    let peak = values.par_iter().cloned().reduce(|| 0.0f32, f32::max);
    if !(peak > 0.0 && peak.is_finite()) {
        return None;
    }
    let k = weight / peak;
    // The maximum after the form is ln(1 + w), at the former peak.
    let divisor = f64::from(weight.ln_1p());
    let s =
        (divisor > 0.0 && divisor.is_finite() && divisor != 1.0).then(|| (1.0 / divisor) as f32);
    const WHAT: &str = "display form of the pattern";
    let form = |v: f32| (v.max(0.0) * k).ln_1p();
    Some(match s {
        Some(s) => crate::buffer::collect(WHAT, values.par_iter().map(|&v| form(v) * s)),
        None => crate::buffer::collect(WHAT, values.par_iter().map(|&v| form(v))),
    })
}

/// One annulus of a radial profile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RadialBin {
    /// Mean radius of the bins in the annulus (in bins).
    pub radius: f64,
    /// Mean value over the annulus.
    pub mean: f64,
    /// Number of bins averaged.
    pub count: usize,
}

/// A located extremum of a radial profile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extremum {
    /// Radius in bins, refined to sub-bin accuracy by a parabola through three annuli.
    pub radius: f64,
    /// Value of the parabola at its vertex.
    pub value: f64,
}

/// Minima and maxima of a radial profile, in order of radius.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Extrema {
    /// Local minima (dark rings).
    pub minima: Vec<Extremum>,
    /// Local maxima other than the central peak (bright rings).
    pub maxima: Vec<Extremum>,
}

/// Vertex of the parabola through three points (x, y); None if they are collinear.
fn parabola_vertex(p: [(f64, f64); 3]) -> Option<(f64, f64)> {
    let [(x0, y0), (x1, y1), (x2, y2)] = p;
    let d = (x0 - x1) * (x0 - x2) * (x1 - x2);
    let a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / d;
    let b = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / d;
    let c = (x1 * x2 * (x1 - x2) * y0 + x2 * x0 * (x2 - x0) * y1 + x0 * x1 * (x0 - x1) * y2) / d;
    if a == 0.0 || !a.is_finite() {
        return None;
    }
    let xv = -b / (2.0 * a);
    Some((xv, c - b * b / (4.0 * a)))
}

/// Half-width, in annuli of half a bin, of the window an extremum must dominate.
const EXTREMUM_WINDOW: usize = 3;

/// A real image over frequency bins (an intensity or a display form of it).
#[derive(Debug, Clone, PartialEq)]
pub struct Pattern {
    width: usize,
    height: usize,
    layout: Layout,
    data: Vec<f32>,
}

impl Pattern {
    pub(crate) fn from_parts(width: usize, height: usize, layout: Layout, data: Vec<f32>) -> Self {
        Pattern {
            width,
            height,
            layout,
            data,
        }
    }

    /// A pattern from row-major finite values.
    pub fn from_values(
        width: usize,
        height: usize,
        layout: Layout,
        data: Vec<f32>,
    ) -> Result<Self> {
        if width == 0 || height == 0 || data.len() != width * height {
            return Err(FraunhoferError::SizeMismatch {
                what: "pattern data",
                got: data.len(),
                width,
                height,
                expected: width * height,
            });
        }
        if let Some(v) = data.iter().find(|v| !v.is_finite()) {
            return Err(invalid("pattern value", v, "must be finite"));
        }
        Ok(Pattern::from_parts(width, height, layout, data))
    }

    /// Width in bins.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in bins.
    pub fn height(&self) -> usize {
        self.height
    }

    /// The layout.
    pub fn layout(&self) -> Layout {
        self.layout
    }

    /// Row-major values.
    pub fn values(&self) -> &[f32] {
        &self.data
    }

    /// Consumes the pattern, returning its row-major values.
    pub fn into_values(self) -> Vec<f32> {
        self.data
    }

    /// Value of pixel (x, y).
    pub fn get(&self, x: usize, y: usize) -> Option<f32> {
        (x < self.width && y < self.height).then(|| self.data[y * self.width + x])
    }

    /// Value at signed frequency (kx, ky), wrapped periodically.
    pub fn at_frequency(&self, kx: i64, ky: i64) -> f32 {
        let x = (kx + zero_index(self.layout, self.width) as i64).rem_euclid(self.width as i64);
        let y = (ky + zero_index(self.layout, self.height) as i64).rem_euclid(self.height as i64);
        self.data[y as usize * self.width + x as usize]
    }

    /// Bilinear sample at fractional frequency (fx, fy) in bins, wrapped periodically (the
    /// wrap-around the corner-centred texture lookup of the renderer does).
    pub fn sample(&self, fx: f64, fy: f64) -> f32 {
        sample_bilinear(&self.data, self.width, self.height, self.layout, fx, fy)
    }

    /// Sum of the values.
    pub fn total(&self) -> f64 {
        self.data.par_iter().map(|&v| f64::from(v)).sum()
    }

    /// Largest value (0 for an empty or all-negative pattern).
    pub fn peak(&self) -> f32 {
        self.data.par_iter().cloned().reduce(|| 0.0f32, f32::max)
    }

    /// The same pattern in another layout (an exact cyclic shift).
    pub fn to_layout(&self, layout: Layout) -> Pattern {
        Pattern::from_parts(
            self.width,
            self.height,
            layout,
            convert_layout(&self.data, self.width, self.height, self.layout, layout),
        )
    }

    /// A display form with a normalisation (see [`apply_display`]).
    pub fn display(&self, form: Form, normalisation: Normalisation) -> Result<Pattern> {
        check_display(form, normalisation)?;
        if let Some(data) = log_squared_peak(&self.data, form, normalisation) {
            return Ok(Pattern::from_parts(
                self.width,
                self.height,
                self.layout,
                data?,
            ));
        }
        let mut data =
            crate::buffer::collect("display form of the pattern", self.data.par_iter().copied())?;
        apply_display(
            &mut data,
            1,
            (self.width, self.height),
            self.layout,
            form,
            normalisation,
        )?;
        Ok(Pattern::from_parts(
            self.width,
            self.height,
            self.layout,
            data,
        ))
    }

    /// Azimuthal average over annuli of `bin_width` bins about zero frequency, out to the
    /// largest full circle (radius w/2 in x-bins; the y axis is scaled by w/h).
    pub fn radial_profile(&self, bin_width: f64) -> Result<Vec<RadialBin>> {
        if !(bin_width.is_finite() && bin_width > 0.0) {
            return Err(invalid(
                "annulus width",
                bin_width,
                "must be finite and > 0",
            ));
        }
        let (w, h, layout) = (self.width, self.height, self.layout);
        let r_max = w as f64 / 2.0;
        let nbins = (r_max / bin_width).floor() as usize + 1;
        // Squared radius per axis, tabulated once: r² = kx² + (ky · w/h)².
        let sx = self.squared_kx();
        let yscale = w as f64 / h as f64;
        let inv_bw = 1.0 / bin_width;
        let r_max2 = r_max * r_max;
        let sums = self
            .data
            .par_chunks(w)
            .enumerate()
            .fold(
                || vec![(0.0f64, 0.0f64, 0usize); nbins],
                |mut acc, (y, row)| {
                    let ky = signed_frequency(0, y, w, h, layout).1 as f64 * yscale;
                    let ky2 = ky * ky;
                    if ky2 > r_max2 {
                        return acc;
                    }
                    for (&v, &kx2) in row.iter().zip(&sx) {
                        let r2 = kx2 + ky2;
                        if r2 <= r_max2 {
                            let r = r2.sqrt();
                            let b = ((r * inv_bw) as usize).min(nbins - 1);
                            acc[b].0 += r;
                            acc[b].1 += f64::from(v);
                            acc[b].2 += 1;
                        }
                    }
                    acc
                },
            )
            .reduce(
                || vec![(0.0, 0.0, 0); nbins],
                |mut a, b| {
                    for (x, y) in a.iter_mut().zip(b) {
                        x.0 += y.0;
                        x.1 += y.1;
                        x.2 += y.2;
                    }
                    a
                },
            );
        Ok(profile_of(sums))
    }

    /// kx² of every column.
    fn squared_kx(&self) -> Vec<f64> {
        let (w, h, layout) = (self.width, self.height, self.layout);
        (0..w)
            .map(|x| (signed_frequency(x, 0, w, h, layout).0 as f64).powi(2))
            .collect()
    }

    /// The first `bins` annuli of [`Pattern::radial_profile`] (annuli of `bin_width`
    /// bins, `bins · bin_width` + 1 < w/2), each summed over the same bins as there:
    /// only the rows and columns within that radius are read, in order.
    fn inner_profile(&self, bin_width: f64, bins: usize) -> Vec<RadialBin> {
        let (w, h, layout) = (self.width, self.height, self.layout);
        let r_max = w as f64 / 2.0;
        let nbins = (r_max / bin_width).floor() as usize + 1;
        let sx = self.squared_kx();
        let yscale = w as f64 / h as f64;
        let inv_bw = 1.0 / bin_width;
        // Every bin below `bins` lies within this radius (and within r_max).
        let reach = bins as f64 * bin_width + 1.0;
        let reach2 = reach * reach;
        let mut sums = vec![(0.0f64, 0.0f64, 0usize); bins];
        for (y, row) in self.data.chunks(w).enumerate() {
            let ky = signed_frequency(0, y, w, h, layout).1 as f64 * yscale;
            let ky2 = ky * ky;
            if ky2 > reach2 {
                continue;
            }
            for (&v, &kx2) in row.iter().zip(&sx) {
                let r2 = kx2 + ky2;
                if r2 <= reach2 {
                    let r = r2.sqrt();
                    let b = ((r * inv_bw) as usize).min(nbins - 1);
                    if let Some(s) = sums.get_mut(b) {
                        s.0 += r;
                        s.1 += f64::from(v);
                        s.2 += 1;
                    }
                }
            }
        }
        profile_of(sums)
    }

    /// Local minima and maxima of the radial profile (annuli of half a bin), each extreme
    /// over ±1.5 bins and refined by a parabola through the extreme annulus and its two
    /// neighbours.
    pub fn radial_extrema(&self) -> Extrema {
        let Ok(profile) = self.radial_profile(0.5) else {
            return Extrema::default();
        };
        extrema_of(&profile, profile.len(), false)
    }

    /// Radius in bins of the first dark ring (the first minimum of the azimuthally
    /// averaged profile), or None when the profile has no minimum (a flat or zero pattern).
    ///
    /// The profile is read outwards from the centre, in discs of 64, 256, … annuli, until a
    /// disc holds a minimum whose window lies inside it; that minimum is the one the whole
    /// profile ([`Pattern::radial_extrema`]) finds first, from the same sums.
    pub fn first_dark_ring(&self) -> Option<f64> {
        const BIN: f64 = 0.5;
        let r_max = self.width as f64 / 2.0;
        let mut bins = 64;
        while bins as f64 * BIN + 2.0 < r_max {
            let profile = self.inner_profile(BIN, bins);
            // A minimum at i is decided once its window, i + EXTREMUM_WINDOW, is inside.
            let decided = profile.len().saturating_sub(EXTREMUM_WINDOW);
            if let Some(e) = extrema_of(&profile, decided, true).minima.first() {
                return Some(e.radius);
            }
            bins *= 4;
        }
        self.radial_extrema().minima.first().map(|e| e.radius)
    }
}

/// The annuli of per-bin sums (radius, value, count), empty annuli left out.
fn profile_of(sums: Vec<(f64, f64, usize)>) -> Vec<RadialBin> {
    sums.into_iter()
        .filter(|s| s.2 > 0)
        .map(|(r, v, n)| RadialBin {
            radius: r / n as f64,
            mean: v / n as f64,
            count: n,
        })
        .collect()
}

/// The extrema of `profile` at annuli 1 ≤ i < `end` (and i + 1 < its length), each
/// extreme over ±[`EXTREMUM_WINDOW`] annuli (so that the small wiggles of a jagged,
/// non-anti-aliased aperture are not taken as rings); with `first_min`, it stops at the
/// first minimum.
fn extrema_of(profile: &[RadialBin], end: usize, first_min: bool) -> Extrema {
    let mut out = Extrema::default();
    for i in 1..end.min(profile.len().saturating_sub(1)) {
        let (a, b, c) = (profile[i - 1].mean, profile[i].mean, profile[i + 1].mean);
        let lo = i.saturating_sub(EXTREMUM_WINDOW);
        let hi = (i + EXTREMUM_WINDOW).min(profile.len() - 1);
        let window = &profile[lo..=hi];
        let is_min = b < a && b <= c && window.iter().all(|q| b <= q.mean);
        let is_max = b > a && b >= c && window.iter().all(|q| b >= q.mean);
        if !(is_min || is_max) {
            continue;
        }
        let pts = [
            (profile[i - 1].radius, a),
            (profile[i].radius, b),
            (profile[i + 1].radius, c),
        ];
        let (r, v) = parabola_vertex(pts).unwrap_or((profile[i].radius, b));
        let e = Extremum {
            radius: r.clamp(pts[0].0, pts[2].0),
            value: v,
        };
        if is_min {
            out.minima.push(e);
            if first_min {
                break;
            }
        } else {
            out.maxima.push(e);
        }
    }
    out
}

/// Bilinear, periodically wrapped sample of interleaved-free row-major data.
pub(crate) fn sample_bilinear(
    data: &[f32],
    w: usize,
    h: usize,
    layout: Layout,
    fx: f64,
    fy: f64,
) -> f32 {
    let u = (fx + zero_index(layout, w) as f64).rem_euclid(w as f64);
    let v = (fy + zero_index(layout, h) as f64).rem_euclid(h as f64);
    let (x0, y0) = (u.floor(), v.floor());
    let (tx, ty) = ((u - x0) as f32, (v - y0) as f32);
    let x0 = (x0 as usize).min(w - 1);
    let y0 = (y0 as usize).min(h - 1);
    let x1 = if x0 + 1 == w { 0 } else { x0 + 1 };
    let y1 = if y0 + 1 == h { 0 } else { y0 + 1 };
    let r0 = &data[y0 * w..y0 * w + w];
    let r1 = &data[y1 * w..y1 * w + w];
    let top = r0[x0] + (r0[x1] - r0[x0]) * tx;
    let bottom = r1[x0] + (r1[x1] - r1[x0]) * tx;
    top + (bottom - top) * ty
}
