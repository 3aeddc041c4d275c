//! Corner-centred RGB pattern textures for the diffraction material (theory §6, §8).
//!
//! The texel (0, 0) holds the zero frequency and the image wraps around (natural DFT
//! order), so a lookup at texture coordinates near (0, 0) — on either side — reads the
//! pattern's centre. Lookups are bilinear with wrapped indices.

use crate::error::{Result, TraceError};
use glam::Vec3;
use std::path::Path;

/// A linear RGB texture laid out with its centre at the corners (wrapped lookup).
#[derive(Debug, Clone, PartialEq)]
pub struct PatternTexture {
    width: usize,
    height: usize,
    texels: Vec<Vec3>,
}

impl PatternTexture {
    /// A texture of `width × height` texels (row-major, row 0 first). Texels must be
    /// finite and non-negative.
    pub fn new(width: usize, height: usize, texels: Vec<Vec3>) -> Result<Self> {
        if width == 0 || height == 0 || texels.len() != width * height {
            return Err(TraceError::invalid(
                "pattern",
                format!("{width}x{height} with {} texels", texels.len()),
                "needs width, height >= 1 and width*height texels",
            ));
        }
        if let Some(i) = texels
            .iter()
            .position(|t| !t.is_finite() || t.min_element() < 0.0)
        {
            return Err(TraceError::invalid(
                format!("pattern.texels[{i}]"),
                format!("{:?}", texels[i]),
                "must be finite and >= 0",
            ));
        }
        Ok(PatternTexture {
            width,
            height,
            texels,
        })
    }

    /// A texture filled by `f(fx, fy)` where `(fx, fy)` are the signed frequencies of the
    /// texel in cycles per image, in `[-w/2, w/2)` — the centre is at the corners.
    pub fn from_fn(width: usize, height: usize, f: impl Fn(f32, f32) -> Vec3) -> Result<Self> {
        let mut texels = Vec::with_capacity(width * height);
        for y in 0..height {
            for x in 0..width {
                texels.push(f(signed_index(x, width), signed_index(y, height)));
            }
        }
        PatternTexture::new(width, height, texels)
    }

    /// Loads a PNG (8 or 16 bit; sRGB decoded to linear) or an EXR (linear) file, read
    /// through luz-io (a regular file, bounded by the memory as it is read) and decoded
    /// from memory.
    pub fn load(path: &Path, field: &str) -> Result<Self> {
        let err = |message: String| TraceError::Image {
            field: field.into(),
            path: path.into(),
            message,
        };
        let bytes = luz_io::read(path).map_err(|e| TraceError::read(field, path, e))?;
        let is_exr = bytes.starts_with(&[0x76, 0x2f, 0x31, 0x01])
            || path
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("exr"));
        if is_exr {
            crate::film::exr_rgb_from_bytes(&bytes).map_err(err)
        } else {
            let mut reader = image::ImageReader::new(std::io::Cursor::new(&bytes[..]))
                .with_guessed_format()
                .map_err(|e| err(e.to_string()))?;
            if reader.format().is_none() {
                reader.set_format(
                    image::ImageFormat::from_path(path).map_err(|e| err(e.to_string()))?,
                );
            }
            let img = reader.decode().map_err(|e| err(e.to_string()))?.to_rgb32f();
            let (w, h) = img.dimensions();
            let texels = img
                .pixels()
                .map(|p| {
                    Vec3::new(
                        srgb_to_linear(p[0]),
                        srgb_to_linear(p[1]),
                        srgb_to_linear(p[2]),
                    )
                })
                .collect();
            PatternTexture::new(w as usize, h as usize, texels).map_err(|e| err(e.to_string()))
        }
    }

    /// Width in texels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in texels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// The texels, row-major.
    pub fn texels(&self) -> &[Vec3] {
        &self.texels
    }

    /// The largest channel value (for normalisation).
    pub fn max_value(&self) -> f32 {
        self.texels
            .iter()
            .map(|t| t.max_element())
            .fold(0.0, f32::max)
    }

    /// Returns the texture scaled so that its largest channel value is 1.
    pub fn normalized(mut self) -> Self {
        let m = self.max_value();
        if m > 0.0 {
            for t in &mut self.texels {
                *t /= m;
            }
        }
        self
    }

    /// Bilinear, wrapped lookup at texture coordinates `(u, v)` measured in image
    /// widths/heights from the centre: `(0, 0)` is the centre, `(±0.5, ·)` the edge.
    #[inline]
    pub fn lookup(&self, u: f32, v: f32) -> Vec3 {
        let x = u * self.width as f32;
        let y = v * self.height as f32;
        let x0 = x.floor();
        let y0 = y.floor();
        let fx = x - x0;
        let fy = y - y0;
        let xi = wrap(x0, self.width);
        let yi = wrap(y0, self.height);
        let xj = if xi + 1 == self.width { 0 } else { xi + 1 };
        let yj = if yi + 1 == self.height { 0 } else { yi + 1 };
        let t = |x: usize, y: usize| self.texels[y * self.width + x];
        let top = t(xi, yi) * (1.0 - fx) + t(xj, yi) * fx;
        let bottom = t(xi, yj) * (1.0 - fx) + t(xj, yj) * fx;
        top * (1.0 - fy) + bottom * fy
    }

    /// One channel (0 = red, 1 = green, 2 = blue) of [`lookup`](Self::lookup).
    #[inline]
    pub fn lookup_channel(&self, u: f32, v: f32, c: usize) -> f32 {
        self.lookup(u, v)[c]
    }
}

/// Wraps a (floored) texel coordinate into `0..n`.
#[inline]
fn wrap(x: f32, n: usize) -> usize {
    let n_f = n as f32;
    let r = x - (x / n_f).floor() * n_f;
    // Guard against r == n from rounding of large negative values.
    let i = r as usize;
    if i >= n { 0 } else { i }
}

/// The signed frequency of index `i` in an `n`-point DFT ordering.
fn signed_index(i: usize, n: usize) -> f32 {
    if i < n.div_ceil(2) {
        i as f32
    } else {
        i as f32 - n as f32
    }
}

fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn gaussian(w: usize, sigma: f32) -> PatternTexture {
        PatternTexture::from_fn(w, w, |fx, fy| {
            Vec3::splat((-(fx * fx + fy * fy) / (2.0 * sigma * sigma)).exp())
        })
        .unwrap()
    }

    #[test]
    fn centre_is_at_the_corners() {
        let p = gaussian(64, 3.0);
        assert!((p.lookup(0.0, 0.0).x - 1.0).abs() < 1e-6);
        assert!((p.texels()[63].x - (-1.0f32 / 18.0).exp()).abs() < 1e-6);
        // Half a texel to the left of the centre wraps onto the last column.
        let left = p.lookup(-0.5 / 64.0, 0.0).x;
        let right = p.lookup(0.5 / 64.0, 0.0).x;
        assert!((left - right).abs() < 1e-6);
        assert!(left < 1.0 && left > 0.9);
    }

    proptest! {
        #[test]
        fn lookup_wraps_with_period_one(u in -3.0f32..3.0, v in -3.0f32..3.0, k in -3i32..3, l in -3i32..3) {
            let p = gaussian(32, 4.0);
            let a = p.lookup(u, v);
            let b = p.lookup(u + k as f32, v + l as f32);
            prop_assert!((a - b).abs().max_element() < 1e-3);
        }

        #[test]
        fn symmetric_pattern_gives_symmetric_lookup(u in -0.45f32..0.45, v in -0.45f32..0.45) {
            let p = gaussian(32, 4.0);
            let a = p.lookup(u, v);
            let b = p.lookup(-u, -v);
            prop_assert!((a - b).abs().max_element() < 1e-4);
        }
    }

    #[test]
    fn bad_texels_are_rejected() {
        let e = PatternTexture::new(2, 1, vec![Vec3::ONE, Vec3::new(-1.0, 0.0, 0.0)]).unwrap_err();
        assert!(e.to_string().contains("pattern.texels[1]"));
        assert!(PatternTexture::new(2, 2, vec![Vec3::ONE]).is_err());
    }
}
