//! Parallel-beam projection geometry: view directions spread over the sphere, a detector of
//! W×H pixels per view and one ray through every pixel centre (theory §5).

use crate::error::{ArtError, positive};
use glam::DVec3;

/// A line `origin + t·direction`, t ∈ ℝ, with a unit direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Line {
    /// A point of the line (on the detector plane through the geometry's centre).
    pub origin: DVec3,
    /// Unit direction.
    pub direction: DVec3,
}

/// `n` unit directions spread quasi-uniformly over the upper hemisphere z ≥ 0 (a
/// Fibonacci spiral with equal-area rings). A parallel-beam projection along d equals the
/// one along −d, so the hemisphere holds every distinct view once; over the whole sphere
/// nearly antipodal pairs would repeat data.
pub fn hemisphere_directions(n: usize) -> Result<Vec<DVec3>, ArtError> {
    if n == 0 || n > 1 << 20 {
        return Err(ArtError::BadParameter {
            name: "directions",
            value: n.to_string(),
            rule: "the number of projection directions must be between 1 and 2^20",
        });
    }
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    Ok((0..n)
        .map(|i| {
            // z uniform in (0, 1]: equal areas on the hemisphere.
            let z = 1.0 - (i as f64 + 0.5) / n as f64;
            let r = (1.0 - z * z).max(0.0).sqrt();
            let phi = golden * i as f64;
            DVec3::new(r * phi.cos(), r * phi.sin(), z)
        })
        .collect())
}

/// A right-handed orthonormal pair (u, v) perpendicular to the unit vector `d`, continuous
/// everywhere except across d_z = 0 (Duff et al. 2017, "Building an orthonormal basis,
/// revisited").
pub fn orthonormal_basis(d: DVec3) -> (DVec3, DVec3) {
    let sign = 1f64.copysign(d.z);
    let a = -1.0 / (sign + d.z);
    let b = d.x * d.y * a;
    (
        DVec3::new(1.0 + sign * d.x * d.x * a, sign * b, -sign * d.x),
        DVec3::new(b, sign + d.y * d.y * a, -d.y),
    )
}

/// Parallel-beam geometry: for every view direction d, a detector of `width × height`
/// square pixels of edge `pixel` on the plane through `centre` perpendicular to d, with
/// axes (u, v) from [`orthonormal_basis`]; ray (i, j) passes through the pixel centre
/// `centre + (i − (W−1)/2)·pixel·u + (j − (H−1)/2)·pixel·v` along d.
///
/// Rays are numbered view by view, `i + W·j` inside a view.
#[derive(Debug, Clone, PartialEq)]
pub struct ParallelBeam {
    directions: Vec<DVec3>,
    frames: Vec<(DVec3, DVec3)>,
    width: usize,
    height: usize,
    pixel: f64,
    centre: DVec3,
}

impl ParallelBeam {
    /// The geometry; directions are normalised (each must be finite and non-zero), the
    /// detector must have at least one pixel, `pixel` > 0 and `centre` finite.
    pub fn new(
        directions: Vec<DVec3>,
        width: usize,
        height: usize,
        pixel: f64,
        centre: DVec3,
    ) -> Result<Self, ArtError> {
        let pixel = positive("pixel size", pixel)?;
        if width == 0 || height == 0 || width.saturating_mul(height) > 1 << 26 {
            return Err(ArtError::BadParameter {
                name: "detector",
                value: format!("{width}x{height}"),
                rule: "the detector needs between 1 and 2^26 pixels",
            });
        }
        if directions.is_empty() {
            return Err(ArtError::Empty("no projection direction was given"));
        }
        if !centre.is_finite() {
            return Err(ArtError::BadParameter {
                name: "centre",
                value: centre.to_string(),
                rule: "must be finite",
            });
        }
        let mut unit = Vec::with_capacity(directions.len());
        for d in directions {
            match d.try_normalize() {
                Some(u) => unit.push(u),
                None => {
                    return Err(ArtError::BadParameter {
                        name: "direction",
                        value: d.to_string(),
                        rule: "must be finite and non-zero",
                    });
                }
            }
        }
        let frames = unit.iter().map(|&d| orthonormal_basis(d)).collect();
        Ok(ParallelBeam {
            directions: unit,
            frames,
            width,
            height,
            pixel,
            centre,
        })
    }

    /// Number of views.
    pub fn views(&self) -> usize {
        self.directions.len()
    }

    /// Direction of `view`.
    pub fn direction(&self, view: usize) -> DVec3 {
        self.directions[view]
    }

    /// Detector axes (u, v) of `view`.
    pub fn frame(&self, view: usize) -> (DVec3, DVec3) {
        self.frames[view]
    }

    /// Detector width W (pixels along u).
    pub fn width(&self) -> usize {
        self.width
    }

    /// Detector height H (pixels along v).
    pub fn height(&self) -> usize {
        self.height
    }

    /// Pixel edge length.
    pub fn pixel(&self) -> f64 {
        self.pixel
    }

    /// The point every detector plane passes through.
    pub fn centre(&self) -> DVec3 {
        self.centre
    }

    /// Rays per view, W·H.
    pub fn rays_per_view(&self) -> usize {
        self.width * self.height
    }

    /// All rays, views·W·H.
    pub fn ray_count(&self) -> usize {
        self.views() * self.rays_per_view()
    }

    /// The ray through pixel `(i, j)` of `view`.
    pub fn ray(&self, view: usize, i: usize, j: usize) -> Line {
        let (u, v) = self.frames[view];
        let cu = (i as f64 - (self.width as f64 - 1.0) / 2.0) * self.pixel;
        let cv = (j as f64 - (self.height as f64 - 1.0) / 2.0) * self.pixel;
        Line {
            origin: self.centre + cu * u + cv * v,
            direction: self.directions[view],
        }
    }

    /// Continuous detector coordinates (in pixels; pixel centre (i, j) at (i, j)) of the
    /// projection of world point `p` in `view`.
    #[inline]
    pub fn detector_coordinates(&self, view: usize, p: DVec3) -> (f64, f64) {
        let (u, v) = self.frames[view];
        let q = p - self.centre;
        (
            q.dot(u) / self.pixel + (self.width as f64 - 1.0) / 2.0,
            q.dot(v) / self.pixel + (self.height as f64 - 1.0) / 2.0,
        )
    }
}
