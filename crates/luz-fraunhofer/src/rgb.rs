//! RGB float images (colour composites) and file output: 8-bit sRGB PNG/TGA, float EXR.
//!
//! Layout of an [`RgbImage`], the form other crates (the ray tracer) consume as a plain
//! texture: `width × height` pixels, row-major (`pixels()[y * width + x]`), row 0 at the
//! top, each pixel `[r, g, b]` in linear sRGB primaries as `f32`. In the corner layout the
//! zero frequency (the specular peak) is pixel (0, 0) and a texture coordinate
//! (u, v) ∈ [0, 1)², wrapped, addresses frequency (u·width, v·height): the pattern centre
//! sits at (0, 0) and its negative frequencies at u, v near 1.

use crate::error::{FraunhoferError, Result, invalid};
use crate::pattern::{Form, Layout, Normalisation, Pattern, apply_display, convert_layout};
use rayon::prelude::*;
use std::path::Path;
use std::sync::Arc;

/// A linear RGB float image over frequency bins (see the module doc for the layout).
///
/// Its pixels are shared between clones until one of them changes them, so a clone, or
/// [`RgbImage::to_layout`] into the layout it already has, copies nothing.
#[derive(Debug, Clone, PartialEq)]
pub struct RgbImage {
    width: usize,
    height: usize,
    layout: Layout,
    data: Arc<Vec<[f32; 3]>>,
}

/// The sRGB transfer function (IEC 61966-2-1) of a linear value clamped to [0, 1].
pub fn srgb_encode(v: f32) -> f32 {
    let v = v.clamp(0.0, 1.0);
    if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

/// Entries of the linear → 8-bit sRGB table: linear steps of 1/65536, fine enough that
/// the steepest part of the curve (slope 12.92 near 0) never skips a code.
const SRGB_TABLE_LEN: usize = 1 << 16;

/// Linear [0, 1] → 8-bit sRGB by table (built once per file; `powf` per value costs more
/// than the whole FFT).
struct SrgbTable(Vec<u8>);

impl SrgbTable {
    fn new() -> Self {
        SrgbTable(
            (0..=SRGB_TABLE_LEN)
                .into_par_iter()
                .map(|i| (srgb_encode(i as f32 / SRGB_TABLE_LEN as f32) * 255.0 + 0.5) as u8)
                .collect(),
        )
    }

    fn encode(&self, v: f32) -> u8 {
        // NaN and negatives map to 0, values above 1 to the last entry.
        let i = (v.clamp(0.0, 1.0) * SRGB_TABLE_LEN as f32 + 0.5) as usize;
        self.0[i.min(SRGB_TABLE_LEN)]
    }
}

/// The 8-bit sRGB codes of `values`, encoded in parallel straight into the new buffer
/// (no fill pass before: its pages are first touched by the threads that encode them).
fn to_bytes(values: &[f32]) -> Result<Vec<u8>> {
    let table = SrgbTable::new();
    crate::buffer::collect(
        "8-bit image for output",
        values.par_iter().map(|&x| table.encode(x)),
    )
}

enum Kind {
    Png,
    Tga,
    Exr,
}

fn kind_of(path: &Path) -> Result<Kind> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("png") => Ok(Kind::Png),
        Some("tga") => Ok(Kind::Tga),
        Some("exr") => Ok(Kind::Exr),
        _ => Err(FraunhoferError::UnsupportedExtension(
            path.display().to_string(),
        )),
    }
}

/// Writes 8-bit PNG or TGA atomically ([`luz_io::AtomicFile`]): the file appears whole
/// or not at all, and a previous file survives a failed write.
fn save_8bit(path: &Path, bytes: &[u8], w: usize, h: usize, rgb: bool, kind: &Kind) -> Result<()> {
    use image::ImageEncoder;
    use image::codecs::png::{CompressionType, FilterType, PngEncoder};
    let color = if rgb {
        image::ExtendedColorType::Rgb8
    } else {
        image::ExtendedColorType::L8
    };
    let image_err = |source| FraunhoferError::Image {
        path: path.display().to_string(),
        source,
    };
    let (w32, h32) = (side_u32(w)?, side_u32(h)?);
    let mut file = luz_io::AtomicFile::create(path)?;
    match kind {
        Kind::Tga => image::codecs::tga::TgaEncoder::new(&mut file)
            .write_image(bytes, w32, h32, color)
            .map_err(image_err)?,
        _ => {
            // Patterns are mostly dark and smooth: the fast deflate with the Sub/Up/Paeth
            // adaptive filter compresses them well at a fraction of the default's cost.
            PngEncoder::new_with_quality(&mut file, CompressionType::Fast, FilterType::Adaptive)
                .write_image(bytes, w32, h32, color)
                .map_err(image_err)?
        }
    }
    Ok(file.commit()?)
}

fn side_u32(n: usize) -> Result<u32> {
    u32::try_from(n).map_err(|_| {
        invalid(
            "image side",
            n,
            "image files hold at most 2^32 - 1 pixels a side",
        )
    })
}

/// Writes linear float RGB as OpenEXR, atomically.
fn save_exr(
    path: &Path,
    w: usize,
    h: usize,
    px: impl Sync + Fn(usize, usize) -> [f32; 3],
) -> Result<()> {
    use exr::prelude::{Image, SpecificChannels, Vec2, WritableImage};
    let mut file = luz_io::AtomicFile::create(path)?;
    let channels = SpecificChannels::rgb(|Vec2(x, y): Vec2<usize>| {
        let p = px(x, y);
        (p[0], p[1], p[2])
    });
    Image::from_channels((w, h), channels)
        .write()
        .to_buffered(&mut file)
        .map_err(|source| FraunhoferError::Exr {
            path: path.display().to_string(),
            source,
        })?;
    Ok(file.commit()?)
}

impl RgbImage {
    /// An image from row-major pixels.
    pub fn from_pixels(
        width: usize,
        height: usize,
        layout: Layout,
        data: Vec<[f32; 3]>,
    ) -> Result<Self> {
        if width == 0 || height == 0 || data.len() != width * height {
            return Err(FraunhoferError::SizeMismatch {
                what: "RGB image",
                got: data.len(),
                width,
                height,
                expected: width * height,
            });
        }
        Ok(RgbImage {
            width,
            height,
            layout,
            data: Arc::new(data),
        })
    }

    /// A grey image with the pattern's values in all three channels.
    pub fn from_pattern(p: &Pattern) -> Self {
        RgbImage {
            width: p.width(),
            height: p.height(),
            layout: p.layout(),
            data: Arc::new(p.values().par_iter().map(|&v| [v, v, v]).collect()),
        }
    }

    /// Width in pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// The layout.
    pub fn layout(&self) -> Layout {
        self.layout
    }

    /// Row-major pixels, `[r, g, b]` linear.
    pub fn pixels(&self) -> &[[f32; 3]] {
        &self.data
    }

    /// Consumes the image, returning its row-major pixels (copied only if a clone still
    /// shares them).
    pub fn into_pixels(self) -> Vec<[f32; 3]> {
        Arc::try_unwrap(self.data).unwrap_or_else(|shared| (*shared).clone())
    }

    /// Pixel (x, y).
    pub fn get(&self, x: usize, y: usize) -> Option<[f32; 3]> {
        (x < self.width && y < self.height).then(|| self.data[y * self.width + x])
    }

    /// The same image in another layout (an exact cyclic shift; in its own layout, a clone
    /// that shares the pixels).
    pub fn to_layout(&self, layout: Layout) -> RgbImage {
        if layout == self.layout {
            return self.clone();
        }
        RgbImage {
            width: self.width,
            height: self.height,
            layout,
            data: Arc::new(convert_layout(
                &self.data,
                self.width,
                self.height,
                self.layout,
                layout,
            )),
        }
    }

    /// Applies a display form and normalisation to all channels with one common scale.
    pub fn display(&mut self, form: Form, normalisation: Normalisation) -> Result<()> {
        apply_display(
            Arc::make_mut(&mut self.data).as_flattened_mut(),
            3,
            (self.width, self.height),
            self.layout,
            form,
            normalisation,
        )
    }

    /// Sum of each channel.
    pub fn channel_totals(&self) -> [f64; 3] {
        self.data.iter().fold([0.0; 3], |mut a, p| {
            for c in 0..3 {
                a[c] += f64::from(p[c]);
            }
            a
        })
    }

    /// Writes the image: `.png`/`.tga` as 8-bit sRGB (values clamped to [0, 1]),
    /// `.exr` as linear 32-bit float RGB. The file is written atomically (complete or not
    /// at all; a previous file at `path` survives a failed write).
    pub fn write(&self, path: &Path) -> Result<()> {
        let kind = kind_of(path)?;
        match kind {
            Kind::Exr => save_exr(path, self.width, self.height, |x, y| {
                self.data[y * self.width + x]
            }),
            _ => {
                let bytes = to_bytes(self.data.as_flattened())?;
                save_8bit(path, &bytes, self.width, self.height, true, &kind)
            }
        }
    }
}

/// Writes a single-channel pattern: `.png`/`.tga` as 8-bit sRGB grey (clamped to [0, 1]),
/// `.exr` as linear float RGB with equal channels. Written atomically like
/// [`RgbImage::write`].
pub fn write_pattern(pattern: &Pattern, path: &Path) -> Result<()> {
    let kind = kind_of(path)?;
    let (w, h) = (pattern.width(), pattern.height());
    let v = pattern.values();
    match kind {
        Kind::Exr => save_exr(path, w, h, |x, y| {
            let s = v[y * w + x];
            [s, s, s]
        }),
        _ => {
            let bytes = to_bytes(v)?;
            save_8bit(path, &bytes, w, h, false, &kind)
        }
    }
}
