//! Near-field (Fresnel) diffraction: the field of an aperture under a unit plane wave at
//! a finite distance z, by FFT (theory §6 names only the far field; this is its extension,
//! with the far field as the limit z → ∞).
//!
//! Two propagators share one plan ([`NearField`]: FFT plans made once, applied to any
//! number of apertures, wavelengths and distances), as in Voelz, *Computational Fourier
//! Optics* (SPIE 2011), ch. 5:
//!
//! * **Angular spectrum** (transfer function, exact scalar diffraction, no paraxial
//!   approximation): U(z) = F⁻¹{ F{T} · H }, H(f) = exp(2πi z √(1/λ² − |f|²)) for
//!   propagating frequencies and 0 for evanescent ones. The output samples have the
//!   aperture's pitch p. Its phase is sampled finely enough while
//!   z ≤ z_c = M p² √(1 − (λ/2p)²) / λ (M the padded size in samples): beyond it, H
//!   aliases.
//! * **Fresnel impulse response** (one FFT, paraxial):
//!   U(x) = e^{iπ|x|²/(λz)} / (iλz) · Σ_ξ T(ξ) e^{iπ|ξ|²/(λz)} e^{−2πi x·ξ/(λz)} p²,
//!   with output pitch λz/(M p). Its input chirp is sampled finely enough while
//!   z ≥ 2 ρ p / λ (ρ the largest distance of an open pixel from the axis). As z → ∞ the
//!   chirp tends to 1 and the sum is the far field of [`crate::FarField`]: sample k sits
//!   at the direction sine λ k/(M p) of [`crate::PhysicalAxes`].
//!
//! At z = z_c both have the output pitch p (Voelz's critical sampling Δx = λz/L);
//! [`PropagationMethod::Auto`] takes the angular spectrum below z_c and the impulse
//! response above, so every distance is sampled correctly. A method forced outside its
//! range still runs, and the result says so in [`NearFieldPattern::warnings`].
//!
//! Coordinates: the optical axis passes through the aperture's centre (width/2, height/2)
//! in pixel units (pixel (x, y) covers [x, x+1) × [y, y+1), as in [`crate::Aperture`]).
//! Output images are corner-centred: sample (0, 0) lies on the axis, sample (i, j) at
//! (i, j) output pitches from it (indices past the middle wrap to negative offsets).
//! Intensities are relative to the incident plane wave (1 everywhere without aperture).

use crate::aperture::Aperture;
use crate::error::{FraunhoferError, Result, invalid};
use crate::pattern::{Layout, Pattern, frequency_of_index};
use num_complex::{Complex32, Complex64};
use rayon::prelude::*;
use rustfft::{Fft, FftPlanner};
use std::f64::consts::PI;
use std::ops::Range;
use std::sync::Arc;

/// Which propagator to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PropagationMethod {
    /// Angular spectrum below the critical distance, Fresnel impulse response above.
    Auto,
    /// The angular-spectrum (transfer-function) method: exact scalar diffraction.
    AngularSpectrum,
    /// The one-FFT Fresnel impulse-response method (paraxial; tends to the far field).
    FresnelImpulse,
}

impl PropagationMethod {
    /// A short name (`"auto"`, `"angular-spectrum"`, `"fresnel-impulse"`).
    pub fn name(self) -> &'static str {
        match self {
            PropagationMethod::Auto => "auto",
            PropagationMethod::AngularSpectrum => "angular-spectrum",
            PropagationMethod::FresnelImpulse => "fresnel-impulse",
        }
    }
}

/// A sampling condition a propagation did not meet (the result is still computed).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SamplingWarning {
    /// Angular spectrum beyond the critical distance: the transfer function's phase
    /// changes by more than π between frequency samples (aliasing).
    TransferFunctionUndersampled {
        /// The distance asked for (m).
        distance: f64,
        /// The largest distance sampled correctly (m).
        critical_distance: f64,
    },
    /// Fresnel impulse response too close: the input chirp changes by more than π
    /// between aperture pixels at the open pixel farthest from the axis.
    ChirpUndersampled {
        /// The distance asked for (m).
        distance: f64,
        /// The smallest distance sampled correctly (m).
        minimum_distance: f64,
    },
    /// The padded window is too small for the light spread at this distance: light
    /// leaving the open region at the largest angle the samples carry (sin θ = λ/2p)
    /// crosses the window's border and wraps around (angular spectrum only).
    WrapAround {
        /// Lateral spread z·tan θ (m).
        spread: f64,
        /// Free margin between the open region and the window's border (m).
        margin: f64,
    },
}

impl std::fmt::Display for SamplingWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            SamplingWarning::TransferFunctionUndersampled {
                distance,
                critical_distance,
            } => write!(
                f,
                "angular spectrum at z = {distance:.4e} m is past its critical distance \
                 {critical_distance:.4e} m: the transfer function aliases (use the Fresnel \
                 impulse response or more padding)"
            ),
            SamplingWarning::ChirpUndersampled {
                distance,
                minimum_distance,
            } => write!(
                f,
                "Fresnel impulse response at z = {distance:.4e} m is closer than \
                 {minimum_distance:.4e} m: the aperture chirp aliases (use the angular spectrum)"
            ),
            SamplingWarning::WrapAround { spread, margin } => write!(
                f,
                "light spreads {spread:.4e} m sideways but the padding leaves {margin:.4e} m: \
                 the pattern wraps around (use more padding)"
            ),
        }
    }
}

/// The result of a propagation.
#[derive(Debug, Clone)]
pub struct NearFieldPattern {
    /// Intensity relative to the incident plane wave, corner-centred on the axis.
    pub intensity: Pattern,
    /// Spacing of the output samples (m).
    pub sample_pitch: f64,
    /// The propagator used (never `Auto`).
    pub method: PropagationMethod,
    /// Intensity on the aperture's axis relative to the incident plane wave, by direct
    /// summation of the Fresnel integral at the axis point (independent of the grid).
    pub on_axis: f64,
    /// Fresnel number N = a²/(λ z), a the radius of the disc of equal open area
    /// (a = R for a circle of radius R).
    pub fresnel_number: f64,
    /// Wavelength (m).
    pub wavelength: f64,
    /// Distance from the aperture (m).
    pub distance: f64,
    /// Sampling conditions not met (empty when the result is sampled correctly).
    pub warnings: Vec<SamplingWarning>,
}

impl NearFieldPattern {
    /// The direction sine per output sample seen from the aperture's centre, pitch / z
    /// (for the Fresnel impulse response this is λ/(M p), the far field's bin).
    pub fn sin_theta_per_sample(&self) -> f64 {
        self.sample_pitch / self.distance
    }
}

/// A planned near-field propagation for one aperture size and one padded size.
#[derive(Clone)]
pub struct NearField {
    width: usize,
    height: usize,
    padded_width: usize,
    padded_height: usize,
    row_fwd: Arc<dyn Fft<f32>>,
    row_inv: Arc<dyn Fft<f32>>,
    col_fwd: Arc<dyn Fft<f32>>,
    col_inv: Arc<dyn Fft<f32>>,
}

impl std::fmt::Debug for NearField {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("NearField")
            .field("width", &self.width)
            .field("height", &self.height)
            .field("padded_width", &self.padded_width)
            .field("padded_height", &self.padded_height)
            .finish()
    }
}

fn positive(name: &'static str, v: f64) -> Result<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(invalid(name, v, "must be finite and > 0"))
    }
}

/// Row-major transpose of a `w × h` buffer into `h × w`.
fn transpose(src: &[Complex32], w: usize, h: usize, dst: &mut [Complex32]) {
    dst.par_chunks_mut(h).enumerate().for_each(|(x, col)| {
        for (y, d) in col.iter_mut().enumerate() {
            *d = src[y * w + x];
        }
    });
}

fn fft_rows(buf: &mut [Complex32], n: usize, fft: &Arc<dyn Fft<f32>>) {
    let scratch_len = fft.get_inplace_scratch_len();
    buf.par_chunks_mut(n).for_each_init(
        || vec![Complex32::new(0.0, 0.0); scratch_len],
        |scratch, row| fft.process_with_scratch(row, scratch),
    );
}

impl NearField {
    /// Plans the propagation of a `width × height` aperture zero-padded by the factor
    /// `pad` (1 to 64).
    pub fn new(width: usize, height: usize, pad: usize) -> Result<Self> {
        if pad == 0 || pad > 64 {
            return Err(invalid(
                "pad",
                pad,
                "padding factor must be between 1 and 64",
            ));
        }
        let pw = width
            .checked_mul(pad)
            .ok_or_else(|| invalid("pad", pad, "padded size overflows"))?;
        let ph = height
            .checked_mul(pad)
            .ok_or_else(|| invalid("pad", pad, "padded size overflows"))?;
        NearField::with_padded_size(width, height, pw, ph)
    }

    /// Plans the propagation of a `width × height` aperture centred in a zero
    /// `padded_width × padded_height` window.
    pub fn with_padded_size(
        width: usize,
        height: usize,
        padded_width: usize,
        padded_height: usize,
    ) -> Result<Self> {
        if width == 0 || height == 0 {
            return Err(invalid(
                "aperture size",
                format!("{width}×{height}"),
                "width and height must be at least 1",
            ));
        }
        if padded_width < width || padded_height < height {
            return Err(invalid(
                "padded size",
                format!("{padded_width}×{padded_height}"),
                "must be at least the aperture size",
            ));
        }
        if padded_width
            .checked_mul(padded_height)
            .is_none_or(|n| n > (1 << 26))
        {
            return Err(invalid(
                "padded size",
                format!("{padded_width}×{padded_height}"),
                "at most 2^26 samples (the complex field is held in memory)",
            ));
        }
        let mut planner = FftPlanner::<f32>::new();
        Ok(NearField {
            width,
            height,
            padded_width,
            padded_height,
            row_fwd: planner.plan_fft_forward(padded_width),
            row_inv: planner.plan_fft_inverse(padded_width),
            col_fwd: planner.plan_fft_forward(padded_height),
            col_inv: planner.plan_fft_inverse(padded_height),
        })
    }

    /// The padded (FFT) size, width × height.
    pub fn padded_size(&self) -> (usize, usize) {
        (self.padded_width, self.padded_height)
    }

    /// The critical distance z_c = M p² √(1 − (λ/2p)²)/λ (M the smaller padded size):
    /// the angular spectrum is sampled correctly up to it, the Fresnel impulse response
    /// is used beyond it by [`PropagationMethod::Auto`].
    pub fn critical_distance(&self, pitch: f64, wavelength: f64) -> Result<f64> {
        let p = positive("pixel pitch", pitch)?;
        let l = positive("wavelength", wavelength)?;
        let m = self.padded_width.min(self.padded_height) as f64;
        let q = (l / (2.0 * p)).min(0.999);
        Ok(m * p * p * (1.0 - q * q).sqrt() / l)
    }

    /// The field intensity at `distance` (m) behind `aperture` lit by a unit plane wave
    /// of `wavelength` (m), by the method `Auto` picks.
    pub fn propagate(
        &self,
        aperture: &Aperture,
        wavelength: f64,
        distance: f64,
    ) -> Result<NearFieldPattern> {
        self.propagate_with(aperture, wavelength, distance, PropagationMethod::Auto)
    }

    /// As [`NearField::propagate`] with a chosen method; conditions it breaks are listed
    /// in the result's `warnings`.
    pub fn propagate_with(
        &self,
        aperture: &Aperture,
        wavelength: f64,
        distance: f64,
        method: PropagationMethod,
    ) -> Result<NearFieldPattern> {
        if (aperture.width(), aperture.height()) != (self.width, self.height) {
            return Err(FraunhoferError::PlanMismatch {
                got_w: aperture.width(),
                got_h: aperture.height(),
                want_w: self.width,
                want_h: self.height,
            });
        }
        let l = positive("wavelength", wavelength)?;
        let z = positive("distance", distance)?;
        let p = aperture.pitch();
        let zc = self.critical_distance(p, l)?;
        let geometry = OpenRegion::of(aperture);
        let method = match method {
            PropagationMethod::Auto if z <= zc => PropagationMethod::AngularSpectrum,
            PropagationMethod::Auto => PropagationMethod::FresnelImpulse,
            m => m,
        };
        let mut warnings = Vec::new();
        let (intensity, sample_pitch) = match method {
            PropagationMethod::AngularSpectrum => {
                if z > zc * (1.0 + 1e-9) {
                    warnings.push(SamplingWarning::TransferFunctionUndersampled {
                        distance: z,
                        critical_distance: zc,
                    });
                }
                let q = (l / (2.0 * p)).min(0.999);
                let spread = z * q / (1.0 - q * q).sqrt();
                let margin = geometry.margin(self.padded_width, self.padded_height) * p;
                if spread > margin {
                    warnings.push(SamplingWarning::WrapAround { spread, margin });
                }
                (self.angular_spectrum(aperture, l, z), p)
            }
            _ => {
                let zmin = 2.0 * geometry.rho * p * p / l;
                if z < zmin * (1.0 - 1e-9) {
                    warnings.push(SamplingWarning::ChirpUndersampled {
                        distance: z,
                        minimum_distance: zmin,
                    });
                }
                (
                    self.fresnel_impulse(aperture, l, z),
                    l * z / (self.padded_width as f64 * p),
                )
            }
        };
        let a2 = geometry.open_area * p * p / PI;
        Ok(NearFieldPattern {
            intensity,
            sample_pitch,
            method,
            on_axis: on_axis_intensity(aperture, l, z),
            fresnel_number: a2 / (l * z),
            wavelength: l,
            distance: z,
            warnings,
        })
    }

    /// Offset (in pixels) of the aperture's top-left corner inside the padded window.
    fn offset(&self) -> (usize, usize) {
        (
            (self.padded_width - self.width) / 2,
            (self.padded_height - self.height) / 2,
        )
    }

    /// The unnormalised forward 2D DFT of the row-major `padded_width × padded_height`
    /// buffer whose rows outside `rows` are zero (their row FFTs are skipped), returned
    /// transposed: `t[kx · padded_height + ky]` (the column pass works on it in place).
    fn forward_transposed(&self, buf: &mut [Complex32], rows: Range<usize>) -> Vec<Complex32> {
        let (pw, ph) = (self.padded_width, self.padded_height);
        fft_rows(&mut buf[rows.start * pw..rows.end * pw], pw, &self.row_fwd);
        let mut t = vec![Complex32::new(0.0, 0.0); pw * ph];
        transpose(buf, pw, ph, &mut t);
        fft_rows(&mut t, ph, &self.col_fwd);
        t
    }

    /// The unnormalised inverse of [`NearField::forward_transposed`]: inverse column FFTs
    /// on the transposed spectrum `t`, then inverse row FFTs into the row-major `buf`.
    fn inverse_from_transposed(&self, t: &mut [Complex32], buf: &mut [Complex32]) {
        let (pw, ph) = (self.padded_width, self.padded_height);
        fft_rows(t, ph, &self.col_inv);
        transpose(t, ph, pw, buf);
        fft_rows(buf, pw, &self.row_inv);
    }

    /// The aperture placed in the padded window.
    fn padded_field(&self, aperture: &Aperture) -> Vec<Complex32> {
        let (pw, ph) = (self.padded_width, self.padded_height);
        let (ox, oy) = self.offset();
        let mut buf = vec![Complex32::new(0.0, 0.0); pw * ph];
        let values = aperture.values();
        for y in 0..self.height {
            let src = &values[y * self.width..(y + 1) * self.width];
            let dst = &mut buf[(y + oy) * pw + ox..(y + oy) * pw + ox + self.width];
            for (d, &s) in dst.iter_mut().zip(src) {
                *d = Complex32::new(s, 0.0);
            }
        }
        buf
    }

    fn angular_spectrum(&self, aperture: &Aperture, l: f64, z: f64) -> Pattern {
        let (pw, ph) = (self.padded_width, self.padded_height);
        let p = aperture.pitch();
        let (ox, oy) = self.offset();
        // Output sample k must read the field at the axis + k p. Input sample n (padded
        // index) sits at (n − ox + ½) p from the aperture's corner, the axis at
        // (width/2) p: so output k is input index k + d, d = ox + width/2 − ½, a
        // (possibly fractional) shift applied as the phase e^{2πi q d / M} of bin q.
        let dx = ox as f64 + self.width as f64 / 2.0 - 0.5;
        let dy = oy as f64 + self.height as f64 / 2.0 - 0.5;
        let mut buf = self.padded_field(aperture);
        let mut spectrum = self.forward_transposed(&mut buf, oy..oy + self.height);
        let inv_l2 = 1.0 / (l * l);
        let norm = 1.0 / (pw as f64 * ph as f64);
        // The spectrum is transposed: one chunk per kx, ky along it.
        spectrum
            .par_chunks_mut(ph)
            .enumerate()
            .for_each(|(kx, col)| {
                let qx = frequency_of_index(kx, pw) as f64;
                let fx = qx / (pw as f64 * p);
                for (ky, v) in col.iter_mut().enumerate() {
                    let qy = frequency_of_index(ky, ph) as f64;
                    let fy = qy / (ph as f64 * p);
                    let arg = inv_l2 - fx * fx - fy * fy;
                    if arg <= 0.0 {
                        *v = Complex32::new(0.0, 0.0);
                        continue;
                    }
                    let phase =
                        2.0 * PI * (z * arg.sqrt() + qx * dx / pw as f64 + qy * dy / ph as f64);
                    let h = Complex64::from_polar(norm, phase);
                    let r = Complex64::new(v.re as f64, v.im as f64) * h;
                    *v = Complex32::new(r.re as f32, r.im as f32);
                }
            });
        self.inverse_from_transposed(&mut spectrum, &mut buf);
        // The carrier e^{ikz} is a common phase: the intensity is |U|².
        let data = buf.par_iter().map(|v| v.norm_sqr()).collect();
        Pattern::from_parts(pw, ph, Layout::Corner, data)
    }

    fn fresnel_impulse(&self, aperture: &Aperture, l: f64, z: f64) -> Pattern {
        let (pw, ph) = (self.padded_width, self.padded_height);
        let p = aperture.pitch();
        let (cx, cy) = (self.width as f64 / 2.0, self.height as f64 / 2.0);
        let (ox, oy) = self.offset();
        // Input pixels keep their DFT index n (corner of the window); their positions from
        // the axis are ξ = (n − ox + ½ − c) p. The offset only multiplies output k by a
        // phase (e^{−2πi k (ox − ½ + c)/M}), which the intensity does not see.
        let values = aperture.values();
        let mut buf = vec![Complex32::new(0.0, 0.0); pw * ph];
        let k = PI / (l * z);
        buf.par_chunks_mut(pw)
            .enumerate()
            .skip(oy)
            .take(self.height)
            .for_each(|(y, row)| {
                let ay = y - oy;
                let yy = (ay as f64 + 0.5 - cy) * p;
                let src = &values[ay * self.width..(ay + 1) * self.width];
                for (ax, &t) in src.iter().enumerate() {
                    if t == 0.0 {
                        continue;
                    }
                    let xx = (ax as f64 + 0.5 - cx) * p;
                    let c = Complex64::from_polar(t as f64, k * (xx * xx + yy * yy));
                    row[ax + ox] = Complex32::new(c.re as f32, c.im as f32);
                }
            });
        let t = self.forward_transposed(&mut buf, oy..oy + self.height);
        // |U|² = |Σ …|² p⁴ / (λz)², read back into row-major order.
        let scale = (p * p / (l * z)).powi(2) as f32;
        let mut data = vec![0.0f32; pw * ph];
        data.par_chunks_mut(pw).enumerate().for_each(|(ky, row)| {
            for (kx, d) in row.iter_mut().enumerate() {
                *d = t[kx * ph + ky].norm_sqr() * scale;
            }
        });
        Pattern::from_parts(pw, ph, Layout::Corner, data)
    }
}

/// Where the aperture is open: its area in pixels, the largest distance of an open pixel
/// from the axis, and its bounding box.
struct OpenRegion {
    open_area: f64,
    rho: f64,
    bbox: Option<(usize, usize, usize, usize)>,
}

impl OpenRegion {
    fn of(a: &Aperture) -> Self {
        let (w, h) = (a.width(), a.height());
        let (cx, cy) = (w as f64 / 2.0, h as f64 / 2.0);
        let mut area = 0.0;
        let mut rho2: f64 = 0.0;
        let mut bbox: Option<(usize, usize, usize, usize)> = None;
        for (i, &t) in a.values().iter().enumerate() {
            if t <= 0.0 {
                continue;
            }
            let (x, y) = (i % w, i / w);
            area += t as f64;
            let dx = (x as f64 + 0.5 - cx).abs() + 0.5;
            let dy = (y as f64 + 0.5 - cy).abs() + 0.5;
            rho2 = rho2.max(dx * dx + dy * dy);
            bbox = Some(match bbox {
                None => (x, y, x, y),
                Some((x0, y0, x1, y1)) => (x0.min(x), y0.min(y), x1.max(x), y1.max(y)),
            });
        }
        OpenRegion {
            open_area: area,
            rho: rho2.sqrt(),
            bbox,
        }
    }

    /// The free margin (pixels) between the open region and its periodic copy in the
    /// padded window: light leaving one side re-enters on the other.
    fn margin(&self, pw: usize, ph: usize) -> f64 {
        let Some((x0, y0, x1, y1)) = self.bbox else {
            return f64::INFINITY;
        };
        // Periodic window: light crossing the gap between the region and its copy
        // re-enters the region from the other side.
        let gap_x = pw as f64 - (x1 - x0 + 1) as f64;
        let gap_y = ph as f64 - (y1 - y0 + 1) as f64;
        gap_x.min(gap_y).max(0.0)
    }
}

/// Intensity on the aperture's axis at distance z relative to the incident unit plane
/// wave: |U|², U = (1/(iλz)) Σ T(ξ) e^{iπ|ξ|²/(λz)} p², the Fresnel integral summed with
/// each pixel integrated exactly over its square (so it holds however fast the chirp
/// turns: each pixel's factor is a product of two 1D integrals of the chirp).
pub fn on_axis_intensity(aperture: &Aperture, wavelength: f64, distance: f64) -> f64 {
    let (w, h) = (aperture.width(), aperture.height());
    let p = aperture.pitch();
    let (cx, cy) = (w as f64 / 2.0, h as f64 / 2.0);
    // ∫ over a pixel of e^{iπ x²/(λz)} dx = √(λz/2) [E(u₁) − E(u₀)], u = x √(2/(λz)),
    // E(u) = C(u) + i S(u) (Fresnel integrals).
    let s = (2.0 / (wavelength * distance)).sqrt();
    let edge = |i: usize, c: f64| fresnel_e((i as f64 - c) * p * s);
    let fx: Vec<Complex64> = (0..w).map(|x| edge(x + 1, cx) - edge(x, cx)).collect();
    let fy: Vec<Complex64> = (0..h).map(|y| edge(y + 1, cy) - edge(y, cy)).collect();
    let values = aperture.values();
    let sum: Complex64 = (0..h)
        .into_par_iter()
        .map(|y| {
            let row = &values[y * w..(y + 1) * w];
            let r: Complex64 = row
                .iter()
                .zip(&fx)
                .filter(|(t, _)| **t != 0.0)
                .map(|(&t, &f)| f * t as f64)
                .sum();
            r * fy[y]
        })
        .sum();
    // U = sum · (λz/2) / (iλz) = sum / (2i).
    (sum / Complex64::new(0.0, 2.0)).norm_sqr()
}

/// The Fresnel integrals E(u) = C(u) + i S(u) = ∫₀ᵘ e^{iπt²/2} dt (Abramowitz & Stegun
/// 7.3). For |u| < 1.5 the power series Σ (iπ/2)ⁿ u^{2n+1}/(n!(2n+1)); beyond, E is
/// (1+i)/2 · (1 − e^{iπu²/2} h) with h from the continued fraction of the complementary
/// error function (A&S 7.1.4, 7.3.22), evaluated by the modified Lentz method; both to
/// about 1e-13.
pub fn fresnel_e(u: f64) -> Complex64 {
    let a = u.abs();
    let e = if a < 1.5 {
        let z = Complex64::new(0.0, PI / 2.0 * a * a);
        let mut term = Complex64::new(a, 0.0); // (iπu²/2)ⁿ u / n!
        let mut sum = term;
        for n in 1..100 {
            term = term * z / n as f64;
            let add = term / (2 * n + 1) as f64;
            sum += add;
            if add.norm() < 1e-17 * sum.norm() {
                break;
            }
        }
        sum
    } else {
        // h = 1/(b₀ + a₁/(b₁ + a₂/(b₂ + …))), b_k = (1 + 4k) − iπu², a_k = −(2k−1)(2k).
        const TINY: f64 = 1e-300;
        let x2 = PI * a * a;
        let mut b = Complex64::new(1.0, -x2);
        let mut c = Complex64::new(1.0 / TINY, 0.0);
        let mut d = b.inv();
        let mut h = d;
        let mut n = -1.0;
        for _ in 0..200 {
            n += 2.0;
            let ak = -n * (n + 1.0);
            b += 4.0;
            d = (d * ak + b).inv();
            c = b + c.inv() * ak;
            let del = c * d;
            h *= del;
            if (del - 1.0).norm() < 1e-15 {
                break;
            }
        }
        h *= Complex64::new(a, -a);
        let (sn, cs) = (x2 / 2.0).sin_cos();
        Complex64::new(0.5, 0.5) * (Complex64::new(1.0, 0.0) - Complex64::new(cs, sn) * h)
    };
    if u < 0.0 { -e } else { e }
}

/// Convenience: plans a [`NearField`] for `aperture` padded by `pad` and propagates it
/// to `distance` (m) at `wavelength` (m) by the method [`PropagationMethod::Auto`] picks.
pub fn near_field(
    aperture: &Aperture,
    pad: usize,
    wavelength: f64,
    distance: f64,
) -> Result<NearFieldPattern> {
    NearField::new(aperture.width(), aperture.height(), pad)?
        .propagate(aperture, wavelength, distance)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fresnel_integrals_match_tabulated_values() {
        // Reference values (Abramowitz & Stegun table 7.7, to ten digits).
        let e = fresnel_e(1.0);
        assert!((e.re - 0.779_893_400_4).abs() < 1e-9 && (e.im - 0.438_259_147_4).abs() < 1e-9);
        let e = fresnel_e(3.0);
        assert!(
            (e.re - 0.605_720_789_3).abs() < 1e-9 && (e.im - 0.496_312_999_0).abs() < 1e-9,
            "{e}"
        );
        // Either side of the switch to the asymptotic series agrees.
        let (a, b) = (fresnel_e(1.5 - 1e-12), fresnel_e(1.5 + 1e-12));
        assert!((a - b).norm() < 1e-11, "{a} vs {b}");
        let e = fresnel_e(10.0);
        assert!(
            (e.re - 0.499_898_694_2).abs() < 1e-9 && (e.im - 0.468_169_978_6).abs() < 1e-9,
            "{e}"
        );
        let e = fresnel_e(-5.0);
        assert!((e.re + 0.563_631_188_7).abs() < 1e-9 && (e.im + 0.499_191_381_9).abs() < 1e-9);
    }

    #[test]
    fn critical_distance_is_m_p_squared_over_lambda() {
        let nf = NearField::new(64, 64, 4).unwrap();
        let z = nf.critical_distance(10e-6, 0.5e-6).unwrap();
        let q: f64 = 0.5 / 20.0;
        assert!((z - 256.0 * 1e-10 / 0.5e-6 * (1.0 - q * q).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn bad_values_are_named() {
        let a = Aperture::circle(32, 8.0, 1e-6, 2).unwrap();
        let nf = NearField::new(32, 32, 2).unwrap();
        let e = nf.propagate(&a, 0.5e-6, -1.0).unwrap_err();
        assert!(e.to_string().contains("distance"));
        let e = nf.propagate(&a, f64::NAN, 1e-3).unwrap_err();
        assert!(e.to_string().contains("wavelength"));
        let b = Aperture::circle(16, 4.0, 1e-6, 2).unwrap();
        assert!(nf.propagate(&b, 0.5e-6, 1e-3).is_err());
        assert!(NearField::new(32, 32, 0).is_err());
    }
}
