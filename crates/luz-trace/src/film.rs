//! The film: a linear RGB image (plus Stokes layers for polarized renders) and its
//! output as PNG (sRGB, tone-mapped) and EXR (linear).

use crate::error::{Result, TraceError};
use crate::pattern::PatternTexture;
use glam::{Vec3, Vec4};
use std::path::Path;

/// A rendered image: linear radiance per pixel, row-major from the top-left.
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Linear RGB radiance (s₀ per channel for polarized renders).
    pub rgb: Vec<Vec3>,
    /// Stokes vectors per pixel and channel, in the camera frame (x = image right,
    /// y = image up, light travelling towards the camera), for polarized renders.
    pub stokes: Option<Vec<[Vec4; 3]>>,
}

/// How linear radiance maps to display values before the sRGB curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ToneMap {
    /// `clamp(exposure · L)`.
    Clamp {
        /// Multiplier before clamping.
        exposure: f32,
    },
    /// Reinhard `x / (1 + x)` of `exposure · L`.
    Reinhard {
        /// Multiplier before the curve.
        exposure: f32,
    },
}

impl Default for ToneMap {
    fn default() -> Self {
        ToneMap::Clamp { exposure: 1.0 }
    }
}

impl ToneMap {
    /// The display value in [0, 1] of a linear value.
    pub fn apply(&self, x: f32) -> f32 {
        match *self {
            ToneMap::Clamp { exposure } => (x * exposure).clamp(0.0, 1.0),
            ToneMap::Reinhard { exposure } => {
                let y = (x * exposure).max(0.0);
                y / (1.0 + y)
            }
        }
    }
}

/// The sRGB transfer curve of a linear value in [0, 1].
pub fn linear_to_srgb(c: f32) -> f32 {
    if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

impl Image {
    /// Peak bytes of a film of `width × height` pixels from rendering to file output: the
    /// linear RGB (12 bytes a pixel), the Stokes layers of a polarized render (48), and
    /// the largest output buffer (EXR channel copies, 4 bytes per channel: 12, or 60 with
    /// the Stokes layers). Check it with [`luz_io::check_memory`] before rendering.
    pub fn memory_estimate(width: u32, height: u32, polarized: bool) -> u64 {
        let per_pixel: u64 = if polarized { 12 + 48 + 60 } else { 12 + 12 };
        u64::from(width) * u64::from(height) * per_pixel
    }

    /// The radiance at pixel `(x, y)`.
    pub fn pixel(&self, x: u32, y: u32) -> Vec3 {
        self.rgb[(y * self.width + x) as usize]
    }

    /// Mean radiance of the image.
    pub fn mean(&self) -> Vec3 {
        self.rgb.iter().copied().sum::<Vec3>() / self.rgb.len().max(1) as f32
    }

    /// 8-bit sRGB pixels after `tone`.
    pub fn to_srgb8(&self, tone: ToneMap) -> Vec<u8> {
        let mut out = Vec::with_capacity(self.rgb.len() * 3);
        for p in &self.rgb {
            for c in p.to_array() {
                out.push((linear_to_srgb(tone.apply(c)) * 255.0 + 0.5) as u8);
            }
        }
        out
    }

    /// Writes an sRGB PNG after `tone`, atomically ([`luz_io::AtomicFile`]: the file
    /// appears whole or not at all, and a previous file survives a failed write).
    pub fn write_png(&self, path: &Path, tone: ToneMap) -> Result<()> {
        use image::ImageEncoder;
        let err = |message: String| TraceError::Image {
            field: "output".into(),
            path: path.into(),
            message,
        };
        let n = self.rgb.len();
        if n != self.width as usize * self.height as usize {
            return Err(err("pixel buffer does not match the size".into()));
        }
        let mut bytes = luz_io::try_with_capacity(
            &format!("PNG of {} × {} pixels", self.width, self.height),
            n * 3,
        )
        .map_err(|e| err(e.to_string()))?;
        for p in &self.rgb {
            for c in p.to_array() {
                bytes.push((linear_to_srgb(tone.apply(c)) * 255.0 + 0.5) as u8);
            }
        }
        let mut file = luz_io::AtomicFile::create(path).map_err(|e| err(e.to_string()))?;
        image::codecs::png::PngEncoder::new(&mut file)
            .write_image(
                &bytes,
                self.width,
                self.height,
                image::ExtendedColorType::Rgb8,
            )
            .map_err(|e| err(e.to_string()))?;
        file.commit().map_err(|e| err(e.to_string()))
    }

    /// Writes a linear EXR with R, G, B channels; a polarized render also gets the layers
    /// `s0`…`s3`, each with R, G, B channels (channel names `s1.R` etc.). Written
    /// atomically like [`Image::write_png`], after a memory check of the channel copies.
    pub fn write_exr(&self, path: &Path) -> Result<()> {
        use exr::prelude::*;
        let err = |message: String| TraceError::Image {
            field: "output".into(),
            path: path.into(),
            message,
        };
        let channels_n: u64 = if self.stokes.is_some() { 15 } else { 3 };
        luz_io::check_memory(
            &format!("EXR of {} × {} pixels", self.width, self.height),
            self.rgb.len() as u64 * 4 * channels_n,
        )
        .map_err(|e| err(e.to_string()))?;
        let size = (self.width as usize, self.height as usize);
        let flat = |f: &dyn Fn(usize) -> f32| -> FlatSamples {
            FlatSamples::F32((0..self.rgb.len()).map(f).collect())
        };
        let mut channels: Vec<AnyChannel<FlatSamples>> = Vec::new();
        for (c, name) in ["R", "G", "B"].iter().enumerate() {
            channels.push(AnyChannel::new(*name, flat(&|i| self.rgb[i][c])));
        }
        if let Some(st) = &self.stokes {
            for (k, layer) in ["s0", "s1", "s2", "s3"].iter().enumerate() {
                for (c, name) in ["R", "G", "B"].iter().enumerate() {
                    channels.push(AnyChannel::new(
                        format!("{layer}.{name}").as_str(),
                        flat(&|i| st[i][c][k]),
                    ));
                }
            }
        }
        let image = Image::from_channels(size, AnyChannels::sort(channels.into()));
        let mut file = luz_io::AtomicFile::create(path).map_err(|e| err(e.to_string()))?;
        image
            .write()
            .to_buffered(&mut file)
            .map_err(|e| err(e.to_string()))?;
        file.commit().map_err(|e| err(e.to_string()))
    }

    /// Writes PNG or EXR by the file extension (`.exr` → EXR, anything else → PNG),
    /// atomically.
    pub fn write(&self, path: &Path, tone: ToneMap) -> Result<()> {
        if path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("exr"))
        {
            self.write_exr(path)
        } else {
            self.write_png(path, tone)
        }
    }
}

/// Largest side of an EXR pattern texture, in texels (the scene reader's analytic
/// patterns stop at 8192; a file gets twice that).
pub const MAX_EXR_SIDE: usize = 16384;

/// Reads the R, G, B channels of the first layer of an EXR file as a pattern texture.
/// The header is read first: a layer over [`MAX_EXR_SIDE`] texels a side, or one whose
/// texels do not fit the available memory, is refused before any pixel is decoded.
pub fn read_exr_rgb(path: &Path) -> std::result::Result<PatternTexture, String> {
    let bytes = luz_io::read(path).map_err(|e| e.to_string())?;
    exr_rgb_from_bytes(&bytes)
}

/// [`read_exr_rgb`] of an EXR file's bytes already in memory.
pub fn exr_rgb_from_bytes(bytes: &[u8]) -> std::result::Result<PatternTexture, String> {
    use exr::prelude::*;
    let meta = exr::meta::MetaData::read_from_buffered(std::io::Cursor::new(bytes), false)
        .map_err(|e| e.to_string())?;
    for h in &meta.headers {
        let (w, hh) = (h.layer_size.width(), h.layer_size.height());
        if w > MAX_EXR_SIDE || hh > MAX_EXR_SIDE {
            return Err(format!(
                "layer of {w} × {hh} texels is over the limit of {MAX_EXR_SIDE} texels a side"
            ));
        }
        // The decoded texels (Vec3) and the channel buffers of the decoder.
        luz_io::check_memory(
            &format!("EXR texture of {w} × {hh} texels"),
            (w * hh) as u64 * (12 + 16),
        )
        .map_err(|e| e.to_string())?;
    }
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .rgba_channels(
            |res: Vec2<usize>, _: &RgbaChannels| {
                (res, vec![Vec3::ZERO; res.width() * res.height()])
            },
            |(res, px): &mut (Vec2<usize>, Vec<Vec3>),
             pos: Vec2<usize>,
             (r, g, b, _a): (f32, f32, f32, f32)| {
                px[pos.y() * res.width() + pos.x()] = Vec3::new(r, g, b);
            },
        )
        .first_valid_layer()
        .all_attributes()
        .from_buffered(std::io::Cursor::new(bytes))
        .map_err(|e| e.to_string())?;
    let (res, px) = image.layer_data.channel_data.pixels;
    PatternTexture::new(res.width(), res.height(), px).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_curve_endpoints_and_midtone() {
        assert_eq!(linear_to_srgb(0.0), 0.0);
        assert!((linear_to_srgb(1.0) - 1.0).abs() < 1e-6);
        assert!((linear_to_srgb(0.214_041) - 0.5).abs() < 1e-3);
    }

    #[test]
    fn exr_round_trip_keeps_linear_values() {
        let img = Image {
            width: 3,
            height: 2,
            rgb: (0..6)
                .map(|i| Vec3::new(i as f32, 0.5, 2.0 * i as f32))
                .collect(),
            stokes: Some(vec![[Vec4::new(1.0, 0.5, -0.25, 0.0); 3]; 6]),
        };
        let dir = std::env::temp_dir().join(format!("luz-trace-film-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("t.exr");
        img.write_exr(&path).unwrap();
        let back = read_exr_rgb(&path).unwrap();
        assert_eq!(back.width(), 3);
        for (a, b) in img.rgb.iter().zip(back.texels()) {
            assert!((*a - *b).length() < 1e-6);
        }
        let png = dir.join("t.png");
        img.write_png(&png, ToneMap::default()).unwrap();
        assert!(png.is_file());
        std::fs::remove_dir_all(&dir).ok();
    }
}
