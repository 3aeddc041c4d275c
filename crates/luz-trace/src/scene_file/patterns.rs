//! Diffraction patterns of `[materials.NAME]`: files, analytic apertures and gratings.

use super::*;

/// A pattern source: an image file, or an analytic pattern.
#[derive(Debug, Clone)]
pub enum PatternDesc {
    /// PNG or EXR file (relative to the scene file), corner-centred.
    File(String),
    /// Airy pattern `(2J₁(x)/x)²` with its first dark ring at `airy` texture widths.
    Airy {
        /// Radius of the first dark ring, in texture widths.
        airy: f32,
        /// Texture size in texels (default 256).
        size: Option<usize>,
    },
    /// Gaussian peak of standard deviation `gaussian` texture widths.
    Gaussian {
        /// Standard deviation in texture widths.
        gaussian: f32,
        /// Texture size in texels (default 256).
        size: Option<usize>,
    },
    /// The far field of a line grating of period `grating` µm (CD tracks: 1.6), its lines
    /// across the frame's t axis; physical mapping implied (see [`grating_pattern`]).
    Grating {
        /// Period in µm.
        grating: f32,
        /// Texture size in texels (default 1024).
        size: Option<usize>,
        /// Open fraction of a period (default 0.3), which weights the orders.
        duty: Option<f32>,
        /// Width (standard deviation) of each order in texels (default 1.5).
        width: Option<f32>,
    },
    /// The Airy pattern of a disc of diameter `disc` µm; physical mapping implied.
    Disc {
        /// Aperture diameter in µm.
        disc: f32,
        /// Texture size in texels (default 1024).
        size: Option<usize>,
    },
}

impl PatternDesc {
    /// The aperture pitch (m) a built-in physical pattern implies, if any.
    pub(super) fn implied_pitch(&self) -> Option<f32> {
        match *self {
            PatternDesc::Grating { grating, .. } => Some(grating * 1e-6 / GRATING_PIXELS),
            PatternDesc::Disc { disc, .. } => Some(DISC_RING * disc * 1e-6 / AIRY_RING_SINE),
            _ => None,
        }
    }
}

/// Aperture pixels per period of the built-in grating pattern.
pub(super) const GRATING_PIXELS: f32 = 16.0;
/// Where the built-in disc pattern puts its first dark ring, in texture widths.
pub(super) const DISC_RING: f32 = 0.08;
/// sin θ of the Airy pattern's first dark ring times D/λ: 3.8317/π (theory §6).
pub(super) const AIRY_RING_SINE: f32 = 1.219_67;

/// The analytic patterns, by the key that names each, with the keys each also takes.
pub(super) const PATTERNS: [(&str, &[&str]); 4] = [
    ("airy", &["size"]),
    ("gaussian", &["size"]),
    ("grating", &["size", "duty", "width"]),
    ("disc", &["size"]),
];

impl PatternDesc {
    /// `pattern = "file.png"` or `pattern = { airy = … }` (one of [`PATTERNS`]).
    pub(super) fn read(v: toml::Value, field: &str) -> Result<Self> {
        let forms = "a PNG/EXR file name, or one of { airy = RING }, { gaussian = SIGMA }, \
                     { grating = PERIOD_UM }, { disc = DIAMETER_UM } (each with an optional \
                     size; grating also duty and width)";
        let mut k = match v {
            toml::Value::String(f) => return Ok(PatternDesc::File(f)),
            toml::Value::Table(t) => Keys::of(t, field),
            other => {
                return Err(schema_error(
                    field,
                    format!("expected {forms}; found {}", keys::kind_of(&other)),
                ));
            }
        };
        let named: Vec<&str> = PATTERNS
            .iter()
            .map(|(n, _)| *n)
            .filter(|n| k.has(n))
            .collect();
        let (name, extra) = match named.as_slice() {
            [one] => PATTERNS
                .iter()
                .find(|(n, _)| n == one)
                .copied()
                .unwrap_or(PATTERNS[0]),
            [] => {
                let given: Vec<&str> = k.remaining().collect();
                return Err(schema_error(
                    field,
                    format!(
                        "no pattern named by {{ {} }}: expected {forms}",
                        given.join(", ")
                    ),
                ));
            }
            several => {
                return Err(schema_error(
                    field,
                    format!(
                        "names several patterns ({}): give exactly one; accepted: {forms}",
                        several.join(", ")
                    ),
                ));
            }
        };
        for key in extra {
            k.accept(key);
        }
        let d = match name {
            "airy" => PatternDesc::Airy {
                airy: k.require("airy")?,
                size: k.get("size")?,
            },
            "gaussian" => PatternDesc::Gaussian {
                gaussian: k.require("gaussian")?,
                size: k.get("size")?,
            },
            "grating" => PatternDesc::Grating {
                grating: k.require("grating")?,
                size: k.get("size")?,
                duty: k.get("duty")?,
                width: k.get("width")?,
            },
            _ => PatternDesc::Disc {
                disc: k.require("disc")?,
                size: k.get("size")?,
            },
        };
        k.finish()?;
        Ok(d)
    }
}

/// Makes the pattern texture of a [`PatternDesc`].
pub fn load_pattern(p: &PatternDesc, base: &Path, field: &str) -> Result<PatternTexture> {
    match p {
        PatternDesc::File(f) => Ok(PatternTexture::load(&base.join(f), field)?.normalized()),
        PatternDesc::Airy { airy, size } => {
            let n = check_size(size.unwrap_or(256), field)?;
            within_texels(&format!("{field}.airy"), *airy, n)?;
            airy_pattern(n, *airy, field)
        }
        PatternDesc::Grating {
            grating,
            size,
            duty,
            width,
        } => {
            within(
                &format!("{field}.grating"),
                *grating,
                0.016,
                1e5,
                "a period in µm",
            )?;
            grating_pattern(
                size.unwrap_or(1024),
                duty.unwrap_or(0.3),
                width.unwrap_or(1.5),
                field,
            )
        }
        PatternDesc::Disc { disc, size } => {
            within(
                &format!("{field}.disc"),
                *disc,
                0.01,
                1e5,
                "a diameter in µm",
            )?;
            airy_pattern(size.unwrap_or(1024), DISC_RING, field)
        }
        PatternDesc::Gaussian { gaussian, size } => {
            let n = check_size(size.unwrap_or(256), field)?;
            within_texels(&format!("{field}.gaussian"), *gaussian, n)?;
            let s = gaussian * n as f32;
            PatternTexture::from_fn(n, n, |x, y| {
                Vec3::splat((-(x * x + y * y) / (2.0 * s * s)).exp())
            })
        }
    }
}

/// A length in texture widths that is at least half a texel of an `n`-texel texture (so
/// that the pattern is sampled, and nothing divides by zero) and at most 10⁶ widths.
pub(super) fn within_texels(field: &str, value: f32, n: usize) -> Result<()> {
    within(
        field,
        value,
        0.5 / n as f32,
        1e6,
        &format!("in texture widths: at least half a texel of the {n}-texel texture"),
    )
}

pub(super) fn check_size(n: usize, field: &str) -> Result<usize> {
    if (2..=8192).contains(&n) {
        Ok(n)
    } else {
        Err(TraceError::invalid(
            format!("{field}.size"),
            n,
            "must be between 2 and 8192",
        ))
    }
}

/// The far-field intensity of a line grating sampled with 16 aperture pixels per period
/// (so with pitch p = d/16 its order m sits at m·size/16 texels, sin θ = m λ/d), its lines
/// along the texture's v axis: orders m = ±1, ±2, … up to the texture's edge with the
/// weights of a rectangular profile of open fraction `duty`,
/// (sinc(π m duty)/sinc(π duty))² (1 for the first order), each a Gaussian of `width`
/// texels in both directions (a finite coherent patch). The zero order, the specular
/// reflection, is left to the base material. White, corner-centred, `size × size`.
pub fn grating_pattern(size: usize, duty: f32, width: f32, field: &str) -> Result<PatternTexture> {
    let n = check_size(size, field)?;
    if !(duty > 0.0 && duty < 1.0) {
        return Err(TraceError::invalid(
            format!("{field}.duty"),
            duty,
            "must lie in (0, 1)",
        ));
    }
    within(
        &format!("{field}.width"),
        width,
        0.1,
        n as f32,
        "a width in texels",
    )?;
    let spacing = n as f32 / GRATING_PIXELS;
    let sinc = |x: f32| if x.abs() < 1e-6 { 1.0 } else { x.sin() / x };
    let first = sinc(PI * duty);
    let orders = ((n as f32 / 2.0) / spacing).floor() as i32;
    let weights: Vec<(f32, f32)> = (1..=orders)
        .map(|m| {
            let w = sinc(PI * m as f32 * duty) / first;
            (m as f32 * spacing, w * w)
        })
        .collect();
    let s2 = 2.0 * width * width;
    PatternTexture::from_fn(n, n, |x, y| {
        let across = (-(y * y) / s2).exp();
        if across < 1e-6 {
            return Vec3::ZERO;
        }
        let along: f32 = weights
            .iter()
            .map(|&(k, w)| w * ((-(x - k) * (x - k) / s2).exp() + (-(x + k) * (x + k) / s2).exp()))
            .sum();
        Vec3::splat(along * across)
    })
}

/// An Airy pattern `(2J₁(x)/x)²`, white, with the first dark ring (x = 3.8317, theory §6)
/// at `ring` texture widths from the centre, corner-centred, `size × size` texels.
pub fn airy_pattern(size: usize, ring: f32, field: &str) -> Result<PatternTexture> {
    let n = check_size(size, field)?;
    let k = 3.831_706 / (ring * n as f32);
    PatternTexture::from_fn(n, n, |x, y| {
        let r = (x * x + y * y).sqrt() * k;
        let a = if r < 1e-6 {
            1.0
        } else {
            2.0 * bessel_j1(r) / r
        };
        Vec3::splat(a * a)
    })
}

/// J₁(x) by the trapezoidal rule on Bessel's integral (1/π)∫₀^π cos(τ − x sin τ) dτ,
/// which converges geometrically for this periodic integrand (64 nodes: ~1e-7 for x < 40).
pub fn bessel_j1(x: f32) -> f32 {
    let n = 64;
    let h = std::f64::consts::PI / n as f64;
    let x = x as f64;
    let mut s = 0.0;
    for i in 0..=n {
        let tau = i as f64 * h;
        let w = if i == 0 || i == n { 0.5 } else { 1.0 };
        s += w * (tau - x * tau.sin()).cos();
    }
    (s * h / std::f64::consts::PI) as f32
}
