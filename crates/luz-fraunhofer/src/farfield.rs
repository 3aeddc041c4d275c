//! The far field by FFT (theory §6): intensity |F{T}|² of a zero-padded aperture.
//!
//! A [`FarField`] is planned once for an aperture size and a padded size and then applied
//! to any number of apertures. The 2D DFT is separable: a real-to-complex pass over the
//! aperture's rows (two real rows packed into one complex FFT, then split by Hermitian
//! symmetry; the zero rows of the padding are skipped), then complex FFTs down the
//! `M/2 + 1` non-redundant columns, then the full intensity by the symmetry
//! I(−k) = I(k) of a real aperture. Rows, columns and the intensity pass run in parallel
//! with rayon, each task on its own scratch buffer.
//!
//! Normalisation: I(k) = |Σ_x T(x) e^{−2πi k·x/M}|² / (M_w M_h), so that Σ_k I(k) = Σ_x T(x)²
//! (Parseval) and the energy ratio is 1 up to rounding.

use crate::aperture::Aperture;
use crate::error::{FraunhoferError, Result, invalid};
use crate::pattern::{Layout, Pattern};
use num_complex::Complex32;
use rayon::prelude::*;
use rustfft::{Fft, FftPlanner};
use std::sync::Arc;

/// Columns handled by one task of the column pass.
const COLUMN_BATCH: usize = 8;
/// Output rows handled by one task of the intensity pass.
const ROW_BAND: usize = 8;

/// A planned far-field transform for one aperture size and one padded size.
#[derive(Clone)]
pub struct FarField {
    width: usize,
    height: usize,
    padded_width: usize,
    padded_height: usize,
    row_fft: Arc<dyn Fft<f32>>,
    col_fft: Arc<dyn Fft<f32>>,
}

impl std::fmt::Debug for FarField {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FarField")
            .field("width", &self.width)
            .field("height", &self.height)
            .field("padded_width", &self.padded_width)
            .field("padded_height", &self.padded_height)
            .finish()
    }
}

impl FarField {
    /// Plans the transform of a `width × height` aperture zero-padded by the factor `pad`
    /// (`pad = 1`: no padding; `pad = 2`: the FFT is twice the size in each direction).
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
        FarField::with_padded_size(width, height, pw, ph)
    }

    /// Plans the transform of a `width × height` aperture placed in the top-left corner of
    /// a zero `padded_width × padded_height` array (the placement changes only the phase).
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
            .is_none_or(|n| n > (1 << 30))
        {
            return Err(invalid(
                "padded size",
                format!("{padded_width}×{padded_height}"),
                "at most 2^30 frequency bins",
            ));
        }
        let needed = FarField::memory_estimate(height, padded_width, padded_height);
        luz_io::check_memory(
            &format!(
                "far field of a {width} × {height} aperture padded to {padded_width} × {padded_height}"
            ),
            needed,
        )?;
        let mut planner = FftPlanner::<f32>::new();
        Ok(FarField {
            width,
            height,
            padded_width,
            padded_height,
            row_fft: planner.plan_fft_forward(padded_width),
            col_fft: planner.plan_fft_forward(padded_height),
        })
    }

    /// Peak bytes of [`FarField::intensity`] for these sizes: the row spectra
    /// (8·h·(M_w/2 + 1)), the column spectra (8·(M_w/2 + 1)·M_h) and the intensity
    /// (4·M_w·M_h), all alive at once. Checked against the available memory when a
    /// transform is planned and again before it runs; a caller that keeps more images of
    /// the pattern's size (colour composites: 12 bytes a bin) adds them to its own check.
    /// `height` is the aperture's (only its rows are transformed).
    pub fn memory_estimate(height: usize, padded_width: usize, padded_height: usize) -> u64 {
        let half = (padded_width / 2 + 1) as u128;
        let bytes = 8 * height as u128 * half
            + 8 * half * padded_height as u128
            + 4 * padded_width as u128 * padded_height as u128;
        u64::try_from(bytes).unwrap_or(u64::MAX)
    }

    /// Peak bytes of [`FarField::intensity`] for this plan ([`FarField::memory_estimate`]).
    pub fn memory_bytes(&self) -> u64 {
        FarField::memory_estimate(self.height, self.padded_width, self.padded_height)
    }

    /// A buffer of `len` copies of `value`, after the memory check, filled in parallel
    /// (crate::buffer: a buffer of this size is bound by the first touches of its pages).
    fn buffer<T: Copy + Send + Sync>(&self, what: &str, len: usize, value: T) -> Result<Vec<T>> {
        crate::buffer::filled(
            &format!(
                "far field {what} ({} × {} padded)",
                self.padded_width, self.padded_height
            ),
            len,
            value,
        )
    }

    /// The padded (FFT) size, width × height.
    pub fn padded_size(&self) -> (usize, usize) {
        (self.padded_width, self.padded_height)
    }

    /// The aperture size this transform was planned for.
    pub fn aperture_size(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    /// Far-field intensity of a real aperture, corner-centred (zero frequency at index
    /// (0, 0)), `padded_width × padded_height`, normalised so Σ I = Σ T².
    pub fn intensity(&self, aperture: &Aperture) -> Result<Pattern> {
        self.check(aperture.width(), aperture.height())?;
        luz_io::check_memory(
            &format!(
                "far field padded to {} × {}",
                self.padded_width, self.padded_height
            ),
            self.memory_bytes(),
        )?;
        let (nw, nh, pw) = (self.width, self.height, self.padded_width);
        let half = pw / 2 + 1;
        let values = aperture.values();
        let mut rows = self.buffer("row spectra", nh * half, Complex32::new(0.0, 0.0))?;
        let scratch_len = self.row_fft.get_inplace_scratch_len();
        rows.par_chunks_mut(2 * half).enumerate().for_each_init(
            || {
                (
                    vec![Complex32::new(0.0, 0.0); pw],
                    vec![Complex32::new(0.0, 0.0); scratch_len],
                )
            },
            |(buf, scratch), (pair, out)| {
                let y0 = 2 * pair;
                let second = out.len() > half;
                let r0 = &values[y0 * nw..(y0 + 1) * nw];
                if second {
                    let r1 = &values[(y0 + 1) * nw..(y0 + 2) * nw];
                    for ((b, &a), &c) in buf.iter_mut().zip(r0).zip(r1) {
                        *b = Complex32::new(a, c);
                    }
                } else {
                    for (b, &a) in buf.iter_mut().zip(r0) {
                        *b = Complex32::new(a, 0.0);
                    }
                }
                buf[nw..].fill(Complex32::new(0.0, 0.0));
                self.row_fft.process_with_scratch(buf, scratch);
                // Z = FFT(a + i b): A_k = (Z_k + conj Z_{−k}) / 2, B_k = (Z_k − conj Z_{−k}) / 2i.
                for k in 0..half {
                    let z = buf[k];
                    let zc = buf[(pw - k) % pw].conj();
                    out[k] = (z + zc) * 0.5;
                    if second {
                        let d = z - zc;
                        out[half + k] = Complex32::new(d.im * 0.5, -d.re * 0.5);
                    }
                }
            },
        );
        let cols = self.column_pass(&rows, half)?;
        self.assemble(&cols, half, true)
    }

    /// Far-field intensity of a complex field (amplitude and phase, e.g. a phase screen),
    /// row-major `width × height`, corner-centred, normalised so Σ I = Σ |field|².
    pub fn intensity_of_field(&self, field: &[Complex32]) -> Result<Pattern> {
        if field.len() != self.width * self.height {
            return Err(FraunhoferError::SizeMismatch {
                what: "complex field",
                got: field.len(),
                width: self.width,
                height: self.height,
                expected: self.width * self.height,
            });
        }
        let (nw, pw) = (self.width, self.padded_width);
        let mut rows = self.buffer("row spectra", self.height * pw, Complex32::new(0.0, 0.0))?;
        let scratch_len = self.row_fft.get_inplace_scratch_len();
        rows.par_chunks_mut(pw).enumerate().for_each_init(
            || vec![Complex32::new(0.0, 0.0); scratch_len],
            |scratch, (y, row)| {
                row[..nw].copy_from_slice(&field[y * nw..(y + 1) * nw]);
                self.row_fft.process_with_scratch(row, scratch);
            },
        );
        let cols = self.column_pass(&rows, pw)?;
        self.assemble(&cols, pw, false)
    }

    fn check(&self, w: usize, h: usize) -> Result<()> {
        if (w, h) != (self.width, self.height) {
            return Err(FraunhoferError::PlanMismatch {
                got_w: w,
                got_h: h,
                want_w: self.width,
                want_h: self.height,
            });
        }
        Ok(())
    }

    /// Transposes the `height × ncols` row spectra into zero-padded columns and runs the
    /// column FFTs; the result is column-major, `ncols × padded_height`.
    fn column_pass(&self, rows: &[Complex32], ncols: usize) -> Result<Vec<Complex32>> {
        let (nh, ph) = (self.height, self.padded_height);
        let mut cols = self.buffer("column spectra", ncols * ph, Complex32::new(0.0, 0.0))?;
        let scratch_len = self.col_fft.get_inplace_scratch_len();
        cols.par_chunks_mut(COLUMN_BATCH * ph)
            .enumerate()
            .for_each_init(
                || vec![Complex32::new(0.0, 0.0); scratch_len],
                |scratch, (batch, chunk)| {
                    let k0 = batch * COLUMN_BATCH;
                    let nk = chunk.len() / ph;
                    for y in 0..nh {
                        let src = &rows[y * ncols + k0..y * ncols + k0 + nk];
                        for (j, &v) in src.iter().enumerate() {
                            chunk[j * ph + y] = v;
                        }
                    }
                    self.col_fft.process_with_scratch(chunk, scratch);
                },
            );
        Ok(cols)
    }

    /// Builds the row-major corner-centred intensity from the column spectra; with
    /// `hermitian`, only columns 0..=M/2 are present and the rest follow from I(−k) = I(k).
    fn assemble(&self, cols: &[Complex32], ncols: usize, hermitian: bool) -> Result<Pattern> {
        let (pw, ph) = (self.padded_width, self.padded_height);
        let scale = 1.0 / (pw as f64 * ph as f64) as f32;
        let mut out = self.buffer("intensity", pw * ph, 0.0f32)?;
        out.par_chunks_mut(ROW_BAND * pw)
            .enumerate()
            .for_each(|(band, chunk)| {
                let ky0 = band * ROW_BAND;
                let nrows = chunk.len() / pw;
                for kx in 0..ncols {
                    let col = &cols[kx * ph..(kx + 1) * ph];
                    for r in 0..nrows {
                        chunk[r * pw + kx] = col[ky0 + r].norm_sqr() * scale;
                    }
                }
                if hermitian {
                    for kx in ncols..pw {
                        let col = &cols[(pw - kx) * ph..(pw - kx + 1) * ph];
                        for r in 0..nrows {
                            let ky = ky0 + r;
                            chunk[r * pw + kx] = col[(ph - ky) % ph].norm_sqr() * scale;
                        }
                    }
                }
            });
        Ok(Pattern::from_parts(pw, ph, Layout::Corner, out))
    }
}

/// Convenience: the corner-centred intensity of `aperture` padded by `pad` (plans and
/// runs a [`FarField`] once).
pub fn intensity(aperture: &Aperture, pad: usize) -> Result<Pattern> {
    FarField::new(aperture.width(), aperture.height(), pad)?.intensity(aperture)
}
