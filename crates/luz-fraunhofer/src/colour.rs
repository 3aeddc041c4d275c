//! White-light composites of a pattern (theory §6).
//!
//! For an aperture fixed in physical units, the pattern at wavelength λ is the pattern at a
//! reference wavelength λ_r scaled by λ/λ_r in angle: the value at frequency bin k (on the
//! λ_r angle grid) is the reference value at bin k · λ_r/λ. All composites here sample one
//! stored reference pattern at scaled, periodically wrapped coordinates (bilinear).
//!
//! * [`thesis_composite`]: the thesis's RGB image, red = reference at 645 nm, green and
//!   blue resampled by 526/645 and 444/645 about zero frequency.
//! * [`ScaledSampler`]: the same three channels computed on demand from one stored
//!   pattern (no three copies), at a wrapped texture coordinate.
//! * [`SpectralComposite`]: N wavelengths weighted by a light spectrum and the CIE 1931 2°
//!   colour-matching functions, to XYZ and linear sRGB. It also applies the (λ_r/λ)²
//!   intensity factor of the Fraunhofer integral, so every wavelength carries the same
//!   power over the sphere of directions (the thesis composite omits it).

use crate::cie;
use crate::error::{Result, invalid};
use crate::pattern::{Layout, Pattern, frequency_of_index, signed_frequency};
use crate::rgb::RgbImage;
use rayon::prelude::*;

/// The thesis's wavelengths in nm: red (the reference), green, blue.
pub const THESIS_WAVELENGTHS_NM: [f64; 3] = [645.0, 526.0, 444.0];

/// Lower end of the visible range used by the spectral composite, nm.
pub const VISIBLE_MIN_NM: f64 = 380.0;
/// Upper end of the visible range used by the spectral composite, nm.
pub const VISIBLE_MAX_NM: f64 = 780.0;

fn check_nm(name: &'static str, nm: f64) -> Result<f64> {
    if nm.is_finite() && (100.0..=3000.0).contains(&nm) {
        Ok(nm)
    } else {
        Err(invalid(
            name,
            nm,
            "must be a wavelength between 100 and 3000 nm",
        ))
    }
}

/// Samples one stored pattern at three scaled coordinates, one per colour channel.
#[derive(Debug, Clone, Copy)]
pub struct ScaledSampler<'a> {
    pattern: &'a Pattern,
    factors: [f64; 3],
}

impl<'a> ScaledSampler<'a> {
    /// Channels at `wavelengths_nm` from a pattern computed at `reference_nm`.
    pub fn new(pattern: &'a Pattern, reference_nm: f64, wavelengths_nm: [f64; 3]) -> Result<Self> {
        let r = check_nm("reference wavelength", reference_nm)?;
        let mut factors = [0.0; 3];
        for (f, &l) in factors.iter_mut().zip(&wavelengths_nm) {
            *f = r / check_nm("channel wavelength", l)?;
        }
        Ok(ScaledSampler { pattern, factors })
    }

    /// The thesis's channels: 645 nm (reference), 526 nm and 444 nm.
    pub fn thesis(pattern: &'a Pattern) -> Self {
        ScaledSampler {
            pattern,
            factors: THESIS_WAVELENGTHS_NM.map(|l| THESIS_WAVELENGTHS_NM[0] / l),
        }
    }

    /// The per-channel coordinate factors λ_r / λ_c.
    pub fn factors(&self) -> [f64; 3] {
        self.factors
    }

    /// RGB at fractional frequency (fx, fy) in bins of the reference grid.
    pub fn sample_frequency(&self, fx: f64, fy: f64) -> [f32; 3] {
        self.factors.map(|f| self.pattern.sample(fx * f, fy * f))
    }

    /// RGB at a wrapped texture coordinate (u, v) (corner-centred: (0, 0) is the peak).
    pub fn sample_uv(&self, u: f64, v: f64) -> [f32; 3] {
        let (w, h) = (self.pattern.width() as f64, self.pattern.height() as f64);
        let fu = u - u.floor();
        let fv = v - v.floor();
        let fx = if fu < 0.5 { fu * w } else { (fu - 1.0) * w };
        let fy = if fv < 0.5 { fv * h } else { (fv - 1.0) * h };
        self.sample_frequency(fx, fy)
    }

    /// Bakes the three channels into an image in the pattern's layout.
    pub fn bake(&self) -> RgbImage {
        let (w, h, layout) = (
            self.pattern.width(),
            self.pattern.height(),
            self.pattern.layout(),
        );
        let mut data = vec![[0.0f32; 3]; w * h];
        data.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
            for (x, px) in row.iter_mut().enumerate() {
                let (kx, ky) = signed_frequency(x, y, w, h, layout);
                *px = self.sample_frequency(kx as f64, ky as f64);
            }
        });
        RgbImage::from_pixels(w, h, layout, data)
            .unwrap_or_else(|_| RgbImage::from_pattern(self.pattern))
    }
}

/// Bilinear taps of a scaled, wrapped coordinate along one axis: for each output index i
/// (signed frequency k), the two source indices and the weight of the second, so that the
/// 2D resampling is separable (the scale acts on kx and ky independently).
fn axis_taps(n: usize, factor: f64) -> Vec<(usize, usize, f32)> {
    (0..n)
        .map(|i| {
            let u = (frequency_of_index(i, n) as f64 * factor).rem_euclid(n as f64);
            let i0 = (u.floor() as usize).min(n - 1);
            let i1 = if i0 + 1 == n { 0 } else { i0 + 1 };
            (i0, i1, (u - i0 as f64) as f32)
        })
        .collect()
}

/// The thesis composite: red = the pattern (taken as 645 nm), green and blue = the pattern
/// resampled by 526/645 and 444/645 about zero frequency, wrapped (theory §6). Bilinear, with
/// the per-axis taps computed once, so each channel costs four loads per pixel.
pub fn thesis_composite(pattern: &Pattern) -> RgbImage {
    let (w, h) = (pattern.width(), pattern.height());
    // The taps are laid out for the corner layout: a centred pattern is shifted first, a
    // corner one is read where it is (no copy).
    let shifted;
    let corner = if pattern.layout() == Layout::Corner {
        pattern
    } else {
        shifted = pattern.to_layout(Layout::Corner);
        &shifted
    };
    let src = corner.values();
    let f = THESIS_WAVELENGTHS_NM.map(|l| THESIS_WAVELENGTHS_NM[0] / l);
    let taps_x = [axis_taps(w, f[1]), axis_taps(w, f[2])];
    let taps_y = [axis_taps(h, f[1]), axis_taps(h, f[2])];
    // Zeroed by the allocator (untouched pages), advised as huge before the threads
    // write it (crate::buffer).
    let mut data = vec![[0.0f32; 3]; w * h];
    crate::buffer::advise_huge_pages(&data);
    data.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
        for (px, &r) in row.iter_mut().zip(&src[y * w..(y + 1) * w]) {
            px[0] = r;
        }
        for c in 0..2 {
            let (y0, y1, ty) = taps_y[c][y];
            let r0 = &src[y0 * w..(y0 + 1) * w];
            let r1 = &src[y1 * w..(y1 + 1) * w];
            for (px, &(x0, x1, tx)) in row.iter_mut().zip(&taps_x[c]) {
                let top = r0[x0] + (r0[x1] - r0[x0]) * tx;
                let bottom = r1[x0] + (r1[x1] - r1[x0]) * tx;
                px[c + 1] = top + (bottom - top) * ty;
            }
        }
    });
    let img = RgbImage::from_pixels(w, h, Layout::Corner, data)
        .unwrap_or_else(|_| RgbImage::from_pattern(corner));
    if pattern.layout() == Layout::Corner {
        img
    } else {
        img.to_layout(pattern.layout())
    }
}

/// The spectrum of the light that illuminates the aperture (an illuminant: CIE E, D65, or
/// one laser line).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Illuminant {
    /// Equal energy per wavelength (CIE illuminant E).
    EqualEnergy,
    /// CIE standard illuminant D65 (daylight).
    D65,
    /// A single laser line, e.g. 632.8 nm (He–Ne).
    Laser {
        /// The line's wavelength in nm.
        wavelength_nm: f64,
    },
}

/// A spectral composite planned for a light, a number of wavelengths and a reference.
#[derive(Debug, Clone)]
pub struct SpectralComposite {
    reference_nm: f64,
    /// (coordinate factor λ_r/λ, linear sRGB weight) per wavelength sample.
    samples: Vec<(f64, [f32; 3])>,
}

/// Linear sRGB (D65 white) from CIE XYZ (IEC 61966-2-1 matrix).
pub fn xyz_to_linear_srgb(xyz: [f64; 3]) -> [f64; 3] {
    let [x, y, z] = xyz;
    [
        3.240_454_2 * x - 1.537_138_5 * y - 0.498_531_4 * z,
        -0.969_266_0 * x + 1.876_010_8 * y + 0.041_556_0 * z,
        0.055_643_4 * x - 0.204_025_9 * y + 1.057_225_2 * z,
    ]
}

impl SpectralComposite {
    /// Plans `samples` wavelengths at the midpoints of equal steps over 380–780 nm (a laser
    /// uses its single line), for a pattern computed at `reference_nm`.
    ///
    /// Weights: w_i = S(λ_i) · (x̄, ȳ, z̄)(λ_i) · Δλ · (λ_r/λ_i)², divided by Σ S ȳ Δλ so that
    /// a pattern equal to 1 at every angle, scattered with equal power per wavelength, has
    /// luminance Y = 1; then converted to linear sRGB.
    pub fn new(light: Illuminant, samples: usize, reference_nm: f64) -> Result<Self> {
        let reference_nm = check_nm("reference wavelength", reference_nm)?;
        let lines: Vec<(f64, f64)> = match light {
            Illuminant::Laser { wavelength_nm } => {
                let l = check_nm("laser wavelength", wavelength_nm)?;
                if cie::y_bar(l) < 1e-4 {
                    return Err(invalid(
                        "laser wavelength",
                        l,
                        "must be visible (380–780 nm)",
                    ));
                }
                vec![(l, 1.0)]
            }
            _ => {
                if !(1..=4000).contains(&samples) {
                    return Err(invalid(
                        "spectral samples",
                        samples,
                        "must be between 1 and 4000",
                    ));
                }
                let step = (VISIBLE_MAX_NM - VISIBLE_MIN_NM) / samples as f64;
                (0..samples)
                    .map(|i| {
                        let l = VISIBLE_MIN_NM + (i as f64 + 0.5) * step;
                        let s = match light {
                            Illuminant::D65 => cie::d65(l),
                            _ => 1.0,
                        };
                        (l, s * step)
                    })
                    .collect()
            }
        };
        let norm: f64 = lines.iter().map(|&(l, s)| s * cie::y_bar(l)).sum();
        let samples = lines
            .iter()
            .map(|&(l, s)| {
                let f = reference_nm / l;
                let k = s * f * f / norm;
                let xyz = [k * cie::x_bar(l), k * cie::y_bar(l), k * cie::z_bar(l)];
                (f, xyz_to_linear_srgb(xyz).map(|v| v as f32))
            })
            .collect();
        Ok(SpectralComposite {
            reference_nm,
            samples,
        })
    }

    /// The reference wavelength in nm.
    pub fn reference_nm(&self) -> f64 {
        self.reference_nm
    }

    /// Number of wavelength samples.
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// Whether there are no samples (never, for a composite built by [`Self::new`]).
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// Linear sRGB at fractional frequency (fx, fy) in bins of the reference grid.
    pub fn sample_frequency(&self, pattern: &Pattern, fx: f64, fy: f64) -> [f32; 3] {
        let mut rgb = [0.0f32; 3];
        for &(f, w) in &self.samples {
            let v = pattern.sample(fx * f, fy * f);
            for c in 0..3 {
                rgb[c] += w[c] * v;
            }
        }
        rgb
    }

    /// The composite of `pattern` (taken as the intensity at the reference wavelength), in
    /// the pattern's layout, linear sRGB (may hold small negative values out of gamut).
    pub fn apply(&self, pattern: &Pattern) -> RgbImage {
        let (w, h, layout) = (pattern.width(), pattern.height(), pattern.layout());
        let mut data = vec![[0.0f32; 3]; w * h];
        data.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
            for (x, px) in row.iter_mut().enumerate() {
                let (kx, ky) = signed_frequency(x, y, w, h, layout);
                *px = self.sample_frequency(pattern, kx as f64, ky as f64);
            }
        });
        RgbImage::from_pixels(w, h, layout, data)
            .unwrap_or_else(|_| RgbImage::from_pattern(pattern))
    }
}
