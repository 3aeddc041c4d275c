//! Apertures: transmittance images T(x) ∈ [0, 1] with a physical pixel pitch (theory §6).
//!
//! Pixel (x, y) covers the square [x, x+1) × [y, y+1) in pixel units; row y = 0 is the top.
//! Built-in shapes are anti-aliased: each pixel gets the fraction of its area inside the
//! shape, estimated with s × s sub-samples. A signed distance bound decides which pixels
//! are wholly inside or outside, so only pixels on the edge are sub-sampled.

use crate::error::{FraunhoferError, Result, invalid};
use rayon::prelude::*;
use std::path::Path;

/// Geometry of the compact disc (Red Book): pit width, shortest pit (3T) and track pitch,
/// in metres.
pub mod cd {
    /// Pit width, about 0.5 µm.
    pub const PIT_WIDTH: f64 = 0.5e-6;
    /// Shortest pit (3T), 0.833 µm.
    pub const SHORTEST_PIT: f64 = 0.833e-6;
    /// Longest pit (11T), 11/3 of the shortest.
    pub const LONGEST_PIT: f64 = SHORTEST_PIT * 11.0 / 3.0;
    /// Track pitch, 1.6 µm.
    pub const TRACK_PITCH: f64 = 1.6e-6;
}

/// Most sides of a [`ApertureShape::Polygon`]: a regular n-gon of circumradius r pixels
/// departs from its circle by r(1 − cos π/n) ≈ 4.9 r / n² pixels, below 10⁻⁶ pixel for n =
/// 10⁶ and any aperture up to [`MAX_APERTURE_SIDE`] pixels.
pub const MAX_POLYGON_SIDES: usize = 1_000_000;

/// Largest width or height of an aperture image file, in pixels (2¹⁵): with the minimum
/// padding of 1 its far field is 2³⁰ bins, the transform's bound.
pub const MAX_APERTURE_SIDE: u32 = 1 << 15;

/// A shape in pixel coordinates that can be painted into an [`Aperture`].
#[derive(Debug, Clone, PartialEq)]
pub enum ApertureShape {
    /// Disc of centre (cx, cy) and radius r.
    Circle {
        /// Centre x.
        cx: f64,
        /// Centre y.
        cy: f64,
        /// Radius.
        r: f64,
    },
    /// Regular polygon with `n` vertices on a circle of radius r, first vertex at angle
    /// `rotation` (radians, counter-clockwise from +x).
    Polygon {
        /// Centre x.
        cx: f64,
        /// Centre y.
        cy: f64,
        /// Circumradius.
        r: f64,
        /// Number of vertices (≥ 3).
        n: usize,
        /// Angle of the first vertex.
        rotation: f64,
    },
    /// Axis-aligned rectangle of centre (cx, cy) and half sizes (hw, hh).
    Rect {
        /// Centre x.
        cx: f64,
        /// Centre y.
        cy: f64,
        /// Half width.
        hw: f64,
        /// Half height.
        hh: f64,
    },
    /// Stadium (a rectangle with semicircular ends, the shape of a CD pit): all points
    /// within `radius` of the horizontal segment from (x0, y) to (x1, y).
    Stadium {
        /// Segment start x.
        x0: f64,
        /// Segment end x.
        x1: f64,
        /// Segment y.
        y: f64,
        /// Half width of the stadium.
        radius: f64,
    },
}

impl ApertureShape {
    /// A lower bound of the signed distance to the boundary, positive inside: exact for
    /// circles and stadiums, a half-plane bound for polygons and rectangles (enough to
    /// classify a pixel as wholly inside or outside).
    pub fn signed_distance(&self, x: f64, y: f64) -> f64 {
        match *self {
            ApertureShape::Circle { cx, cy, r } => r - (x - cx).hypot(y - cy),
            ApertureShape::Polygon {
                cx,
                cy,
                r,
                n,
                rotation,
            } => {
                // The smallest half-plane distance belongs to the edge whose outward
                // normal is nearest in angle to the point's direction: edge k has its
                // normal at rotation + π(2k + 1)/n, so k follows from the angle in O(1)
                // whatever n is (the neighbours guard against rounding).
                let apothem = r * (std::f64::consts::PI / n as f64).cos();
                let (dx, dy) = (x - cx, y - cy);
                let turn = std::f64::consts::TAU;
                let theta = (dy.atan2(dx) - rotation).rem_euclid(turn);
                let k = (theta * n as f64 / turn - 0.5).round() as i64;
                let edge = |k: i64| {
                    let a = rotation + std::f64::consts::PI * (2 * k + 1) as f64 / n as f64;
                    apothem - (dx * a.cos() + dy * a.sin())
                };
                edge(k - 1).min(edge(k)).min(edge(k + 1))
            }
            ApertureShape::Rect { cx, cy, hw, hh } => {
                (hw - (x - cx).abs()).min(hh - (y - cy).abs())
            }
            ApertureShape::Stadium {
                x0,
                x1,
                y: sy,
                radius,
            } => {
                let px = x.clamp(x0.min(x1), x0.max(x1));
                radius - (x - px).hypot(y - sy)
            }
        }
    }

    /// Bounding box (x_min, y_min, x_max, y_max) in pixel units.
    pub fn bounds(&self) -> (f64, f64, f64, f64) {
        match *self {
            ApertureShape::Circle { cx, cy, r } | ApertureShape::Polygon { cx, cy, r, .. } => {
                (cx - r, cy - r, cx + r, cy + r)
            }
            ApertureShape::Rect { cx, cy, hw, hh } => (cx - hw, cy - hh, cx + hw, cy + hh),
            ApertureShape::Stadium { x0, x1, y, radius } => (
                x0.min(x1) - radius,
                y - radius,
                x0.max(x1) + radius,
                y + radius,
            ),
        }
    }

    fn validate(&self) -> Result<()> {
        let finite = |name: &'static str, v: f64| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(invalid(name, v, "must be finite"))
            }
        };
        let positive = |name: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(invalid(name, v, "must be finite and > 0"))
            }
        };
        match *self {
            ApertureShape::Circle { cx, cy, r } => {
                finite("cx", cx)?;
                finite("cy", cy)?;
                positive("radius", r)
            }
            ApertureShape::Polygon {
                cx,
                cy,
                r,
                n,
                rotation,
            } => {
                finite("cx", cx)?;
                finite("cy", cy)?;
                finite("rotation", rotation)?;
                if n < 3 {
                    return Err(invalid(
                        "polygon sides",
                        n,
                        "a polygon needs at least 3 sides",
                    ));
                }
                if n > MAX_POLYGON_SIDES {
                    return Err(invalid(
                        "polygon sides",
                        n,
                        "at most 1000000 sides (past that a polygon of any aperture size is a circle to 10^-6 pixel)",
                    ));
                }
                positive("radius", r)
            }
            ApertureShape::Rect { cx, cy, hw, hh } => {
                finite("cx", cx)?;
                finite("cy", cy)?;
                positive("half width", hw)?;
                positive("half height", hh)
            }
            ApertureShape::Stadium { x0, x1, y, radius } => {
                finite("x0", x0)?;
                finite("x1", x1)?;
                finite("y", y)?;
                positive("stadium radius", radius)
            }
        }
    }
}

/// A transmittance image: `width × height` values in [0, 1], row-major, row 0 at the
/// top, with a physical pixel pitch in metres (used only by the physical axes).
#[derive(Debug, Clone, PartialEq)]
pub struct Aperture {
    width: usize,
    height: usize,
    pitch: f64,
    data: Vec<f32>,
}

fn check_size(width: usize, height: usize) -> Result<()> {
    if width == 0 || height == 0 {
        return Err(invalid(
            "aperture size",
            format!("{width}×{height}"),
            "width and height must be at least 1",
        ));
    }
    if width.checked_mul(height).is_none_or(|n| n > (1 << 30)) {
        return Err(invalid(
            "aperture size",
            format!("{width}×{height}"),
            "at most 2^30 pixels",
        ));
    }
    Ok(())
}

fn check_pitch(pitch: f64) -> Result<()> {
    if pitch.is_finite() && pitch > 0.0 {
        Ok(())
    } else {
        Err(invalid(
            "pixel pitch",
            pitch,
            "must be finite and > 0 (metres)",
        ))
    }
}

fn check_supersample(s: usize) -> Result<()> {
    if (1..=64).contains(&s) {
        Ok(())
    } else {
        Err(invalid("supersampling", s, "must be between 1 and 64"))
    }
}

impl Aperture {
    /// An opaque (all-zero) aperture.
    pub fn opaque(width: usize, height: usize, pitch: f64) -> Result<Self> {
        check_size(width, height)?;
        check_pitch(pitch)?;
        let data = luz_io::try_vec(
            &format!("aperture of {width} × {height} pixels"),
            width * height,
            0.0f32,
        )?;
        Ok(Aperture {
            width,
            height,
            pitch,
            data,
        })
    }

    /// An aperture from row-major values, each in [0, 1].
    pub fn from_values(width: usize, height: usize, pitch: f64, data: Vec<f32>) -> Result<Self> {
        check_size(width, height)?;
        check_pitch(pitch)?;
        if data.len() != width * height {
            return Err(FraunhoferError::SizeMismatch {
                what: "aperture data",
                got: data.len(),
                width,
                height,
                expected: width * height,
            });
        }
        if let Some((i, v)) = data
            .iter()
            .enumerate()
            .find(|(_, v)| !(0.0..=1.0).contains(*v))
        {
            return Err(invalid(
                "transmittance",
                format!("{v} at pixel ({}, {})", i % width, i / width),
                "must lie in [0, 1]",
            ));
        }
        Ok(Aperture {
            width,
            height,
            pitch,
            data,
        })
    }

    /// Reads a grayscale (or colour, converted to luma) PNG or TGA file; white = 1.
    /// The image is bounded before it is decoded: at most [`MAX_APERTURE_SIDE`] pixels a
    /// side, and its decoded size must fit the available memory
    /// ([`luz_io::check_memory`]). A directory is reported as such.
    pub fn from_image_file(path: &Path, pitch: f64) -> Result<Self> {
        check_pitch(pitch)?;
        // Read through luz-io (a regular file only, bounded by the memory as it is read),
        // then decoded from memory.
        let bytes = luz_io::read(path)?;
        let image_err = |source| FraunhoferError::Image {
            path: path.display().to_string(),
            source,
        };
        let reader = || -> Result<image::ImageReader<std::io::Cursor<&[u8]>>> {
            let mut r = image::ImageReader::new(std::io::Cursor::new(&bytes[..]))
                .with_guessed_format()
                .map_err(|e| FraunhoferError::from(luz_io::IoError::io("read", path, e)))?;
            if r.format().is_none()
                && let Ok(format) = image::ImageFormat::from_path(path)
            {
                r.set_format(format);
            }
            Ok(r)
        };
        let (w, h) = reader()?.into_dimensions().map_err(image_err)?;
        if w > MAX_APERTURE_SIDE || h > MAX_APERTURE_SIDE {
            return Err(invalid(
                "aperture image size",
                format!("{w}×{h} in {}", path.display()),
                "at most 32768 pixels a side",
            ));
        }
        check_size(w as usize, h as usize)?;
        // The decoded image (up to 16 bytes a pixel, RGBA float), its luma copy and the
        // aperture's values.
        let pixels = u64::from(w) * u64::from(h);
        let needed = pixels * (16 + 4 + 4);
        luz_io::check_memory(
            &format!("aperture image {} of {w} × {h} pixels", path.display()),
            needed,
        )?;
        let mut r = reader()?;
        let mut limits = image::Limits::default();
        limits.max_image_width = Some(MAX_APERTURE_SIDE);
        limits.max_image_height = Some(MAX_APERTURE_SIDE);
        limits.max_alloc = Some(needed);
        r.limits(limits);
        let img = r.decode().map_err(image_err)?;
        let luma = img.to_luma32f();
        drop(img);
        let (w, h) = (luma.width() as usize, luma.height() as usize);
        let mut data = luma.into_raw();
        for v in &mut data {
            *v = v.clamp(0.0, 1.0);
        }
        Aperture::from_values(w, h, pitch, data)
    }

    /// Width in pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Pixel pitch in metres.
    pub fn pitch(&self) -> f64 {
        self.pitch
    }

    /// Row-major transmittance values.
    pub fn values(&self) -> &[f32] {
        &self.data
    }

    /// Transmittance of pixel (x, y).
    pub fn get(&self, x: usize, y: usize) -> Option<f32> {
        (x < self.width && y < self.height).then(|| self.data[y * self.width + x])
    }

    /// Energy Σ T² (what the far field carries, by Parseval).
    pub fn energy(&self) -> f64 {
        self.data.iter().map(|&t| f64::from(t) * f64::from(t)).sum()
    }

    /// Paints `shape` with anti-aliased coverage (s × s sub-samples per edge pixel),
    /// combining with what is there by the maximum (a union of shapes).
    pub fn paint(&mut self, shape: &ApertureShape, supersample: usize) -> Result<()> {
        shape.validate()?;
        check_supersample(supersample)?;
        let (x0, y0, x1, y1) = shape.bounds();
        let clampi = |v: f64, n: usize| v.floor().clamp(0.0, n as f64) as usize;
        let (ix0, ix1) = (clampi(x0, self.width), clampi(x1 + 1.0, self.width));
        let (iy0, iy1) = (clampi(y0, self.height), clampi(y1 + 1.0, self.height));
        if ix0 >= ix1 || iy0 >= iy1 {
            return Ok(());
        }
        let half_diag = std::f64::consts::FRAC_1_SQRT_2;
        let s = supersample;
        let inv = 1.0 / s as f64;
        let w = self.width;
        self.data
            .par_chunks_mut(w)
            .enumerate()
            .skip(iy0)
            .take(iy1 - iy0)
            .for_each(|(y, row)| {
                for (x, t) in row.iter_mut().enumerate().take(ix1).skip(ix0) {
                    let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
                    let d = shape.signed_distance(px, py);
                    let cover = if d >= half_diag {
                        1.0
                    } else if d <= -half_diag {
                        0.0
                    } else {
                        let mut inside = 0usize;
                        for j in 0..s {
                            let sy = y as f64 + (j as f64 + 0.5) * inv;
                            for i in 0..s {
                                let sx = x as f64 + (i as f64 + 0.5) * inv;
                                if shape.signed_distance(sx, sy) > 0.0 {
                                    inside += 1;
                                }
                            }
                        }
                        inside as f32 / (s * s) as f32
                    };
                    *t = t.max(cover);
                }
            });
        Ok(())
    }

    /// A `size × size` aperture holding a disc of `radius` pixels at the image centre.
    pub fn circle(size: usize, radius: f64, pitch: f64, supersample: usize) -> Result<Self> {
        let mut a = Aperture::opaque(size, size, pitch)?;
        let c = size as f64 / 2.0;
        a.paint(
            &ApertureShape::Circle {
                cx: c,
                cy: c,
                r: radius,
            },
            supersample,
        )?;
        Ok(a)
    }

    /// A regular `n`-gon of circumradius `radius` pixels at the centre, one vertex up.
    pub fn polygon(
        size: usize,
        n: usize,
        radius: f64,
        pitch: f64,
        supersample: usize,
    ) -> Result<Self> {
        let mut a = Aperture::opaque(size, size, pitch)?;
        let c = size as f64 / 2.0;
        let shape = ApertureShape::Polygon {
            cx: c,
            cy: c,
            r: radius,
            n,
            rotation: -std::f64::consts::FRAC_PI_2,
        };
        a.paint(&shape, supersample)?;
        Ok(a)
    }

    /// A regular hexagon (see [`Aperture::polygon`]).
    pub fn hexagon(size: usize, radius: f64, pitch: f64, supersample: usize) -> Result<Self> {
        Aperture::polygon(size, 6, radius, pitch, supersample)
    }

    /// A vertical slit of `width` pixels spanning the full height, centred.
    pub fn slit(size: usize, width: f64, pitch: f64, supersample: usize) -> Result<Self> {
        Aperture::grating(size, 1, width, width, pitch, supersample)
    }

    /// `n` vertical slits of `width` pixels, centre-to-centre `spacing` pixels, spanning the
    /// full height, centred (theory §6: N slits of width b, spacing a).
    pub fn grating(
        size: usize,
        n: usize,
        width: f64,
        spacing: f64,
        pitch: f64,
        supersample: usize,
    ) -> Result<Self> {
        if n == 0 || n > size {
            return Err(invalid(
                "slit count",
                n,
                "must lie in 1..=N for an N-pixel aperture (at most one slit per pixel column)",
            ));
        }
        if !(spacing.is_finite() && spacing >= width) {
            return Err(invalid(
                "slit spacing",
                spacing,
                "must be finite and ≥ the slit width",
            ));
        }
        let mut a = Aperture::opaque(size, size, pitch)?;
        let c = size as f64 / 2.0;
        let first = c - spacing * (n as f64 - 1.0) / 2.0;
        for k in 0..n {
            let shape = ApertureShape::Rect {
                cx: first + spacing * k as f64,
                cy: c,
                hw: width / 2.0,
                hh: size as f64,
            };
            a.paint(&shape, supersample)?;
        }
        Ok(a)
    }

    /// A 2D grating: `nx × ny` square holes of side `hole` pixels on a square lattice of
    /// period `spacing` pixels, centred.
    pub fn grating_2d(
        size: usize,
        nx: usize,
        ny: usize,
        hole: f64,
        spacing: f64,
        pitch: f64,
        supersample: usize,
    ) -> Result<Self> {
        if nx == 0 || ny == 0 || nx > size || ny > size {
            return Err(invalid(
                "hole count",
                format!("{nx}×{ny}"),
                "must lie in 1×1..=N×N for an N-pixel aperture (at most one hole per pixel)",
            ));
        }
        if !(spacing.is_finite() && spacing >= hole) {
            return Err(invalid(
                "hole spacing",
                spacing,
                "must be finite and ≥ the hole size",
            ));
        }
        let mut a = Aperture::opaque(size, size, pitch)?;
        let c = size as f64 / 2.0;
        let fx = c - spacing * (nx as f64 - 1.0) / 2.0;
        let fy = c - spacing * (ny as f64 - 1.0) / 2.0;
        for j in 0..ny {
            for i in 0..nx {
                let shape = ApertureShape::Rect {
                    cx: fx + spacing * i as f64,
                    cy: fy + spacing * j as f64,
                    hw: hole / 2.0,
                    hh: hole / 2.0,
                };
                a.paint(&shape, supersample)?;
            }
        }
        Ok(a)
    }

    /// One CD pit (a stadium [`cd::PIT_WIDTH`] wide and [`cd::SHORTEST_PIT`] long, along x)
    /// at the centre of a `size × size` image of pixel pitch `pitch` metres.
    pub fn cd_pit(size: usize, pitch: f64, supersample: usize) -> Result<Self> {
        check_pitch(pitch)?;
        let mut a = Aperture::opaque(size, size, pitch)?;
        let c = size as f64 / 2.0;
        let radius = cd::PIT_WIDTH / 2.0 / pitch;
        let half_seg = (cd::SHORTEST_PIT - cd::PIT_WIDTH).max(0.0) / 2.0 / pitch;
        a.paint(
            &ApertureShape::Stadium {
                x0: c - half_seg,
                x1: c + half_seg,
                y: c,
                radius,
            },
            supersample,
        )?;
        Ok(a)
    }

    /// A patch of CD tracks: horizontal tracks [`cd::TRACK_PITCH`] apart, each a sequence
    /// of pits and lands whose lengths are whole multiples of T = 0.833 µm / 3 between 3T
    /// and 11T, drawn from a seeded generator (the pattern of real data is unknown here).
    pub fn cd_tracks(size: usize, pitch: f64, seed: u64, supersample: usize) -> Result<Self> {
        check_pitch(pitch)?;
        let mut a = Aperture::opaque(size, size, pitch)?;
        let t = cd::SHORTEST_PIT / 3.0 / pitch;
        let radius = cd::PIT_WIDTH / 2.0 / pitch;
        let track = cd::TRACK_PITCH / pitch;
        let mut rng = crate::rng::SplitMix64::new(seed);
        let extent = size as f64;
        let mut y = track / 2.0;
        while y < extent {
            let mut x = -(rng.below(11) as f64) * t;
            let mut pit = rng.below(2) == 0;
            while x < extent {
                let len = (3 + rng.below(9)) as f64 * t;
                if pit {
                    let shape = ApertureShape::Stadium {
                        x0: x + radius,
                        x1: (x + len - radius).max(x + radius),
                        y,
                        radius,
                    };
                    a.paint(&shape, supersample)?;
                }
                x += len;
                pit = !pit;
            }
            y += track;
        }
        Ok(a)
    }
}
