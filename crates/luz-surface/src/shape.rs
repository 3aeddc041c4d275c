//! Analytic solids for phantoms: the [`AnalyticShape`] trait, [`Ball`] and [`Torus`].
//!
//! Shapes live in world coordinates. The by-size constructors ([`Ball::of_size`],
//! [`Torus::of_size`]) centre the solid at the world origin; [`crate::PhantomGrid`] then
//! places the grid so that the origin falls on the grid centre (theory §1, docs/surface.md).

use crate::error::{Result, SurfaceError};
use glam::DVec3;

/// An analytic solid with a known outward unit normal.
pub trait AnalyticShape: Sync {
    /// Signed Euclidean distance to the boundary: negative inside, positive outside. Must be
    /// exact or at least 1-Lipschitz with `|sd| ≤` the true distance (the gray-level
    /// voxeliser relies on this to skip voxels far from the surface).
    fn signed_distance(&self, p: DVec3) -> f64;

    /// Whether `p` belongs to the closed solid (boundary included).
    fn contains(&self, p: DVec3) -> bool {
        self.signed_distance(p) <= 0.0
    }

    /// Analytic outward unit normal at (or near) `p`: the gradient direction of the
    /// distance (theory §4). Points where it is undefined (the centre of a ball, the axis of
    /// a torus) give an arbitrary unit vector.
    fn normal(&self, p: DVec3) -> DVec3;
}

/// A ball of radius `radius` centred at `centre`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ball {
    /// Centre (world coordinates).
    pub centre: DVec3,
    /// Radius (> 0).
    pub radius: f64,
}

impl Ball {
    /// A ball; the radius must be finite and > 0, the centre finite.
    pub fn new(centre: DVec3, radius: f64) -> Result<Self> {
        if !(radius.is_finite() && radius > 0.0) {
            return Err(SurfaceError::BadParameter {
                name: "radius",
                value: radius.to_string(),
                rule: "must be finite and > 0",
            });
        }
        if !centre.is_finite() {
            return Err(SurfaceError::BadOrigin {
                origin: centre.to_array(),
            });
        }
        Ok(Ball { centre, radius })
    }

    /// The ball of size `d` (theory §1): centred at the world origin with radius `d / 2`.
    /// Voxelised on [`crate::PhantomGrid::for_size`]`(d, margin)`, exactly `d` voxel centres lie
    /// along an axis diameter (for odd `d` through the centre voxel; for even `d` the centre
    /// is a voxel corner and the count holds on the lines next to the axis).
    pub fn of_size(d: usize) -> Result<Self> {
        check_size(d, 1)?;
        Ball::new(DVec3::ZERO, d as f64 / 2.0)
    }
}

impl AnalyticShape for Ball {
    fn signed_distance(&self, p: DVec3) -> f64 {
        (p - self.centre).length() - self.radius
    }

    fn contains(&self, p: DVec3) -> bool {
        (p - self.centre).length_squared() <= self.radius * self.radius
    }

    fn normal(&self, p: DVec3) -> DVec3 {
        (p - self.centre).try_normalize().unwrap_or(DVec3::Z)
    }
}

/// A torus with axis parallel to z through `centre`: tube-centre circle of radius `major`
/// (R), tube radius `minor` (r), `0 < r < R`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Torus {
    /// Centre (world coordinates).
    pub centre: DVec3,
    /// Distance R from the centre to the tube-centre circle.
    pub major: f64,
    /// Tube radius r.
    pub minor: f64,
}

impl Torus {
    /// A torus; requires finite `0 < minor < major` and a finite centre.
    pub fn new(centre: DVec3, major: f64, minor: f64) -> Result<Self> {
        if !(minor.is_finite() && minor > 0.0) {
            return Err(SurfaceError::BadParameter {
                name: "tube radius",
                value: minor.to_string(),
                rule: "must be finite and > 0",
            });
        }
        if !(major.is_finite() && major > minor) {
            return Err(SurfaceError::BadParameter {
                name: "major radius",
                value: major.to_string(),
                rule: "must be finite and greater than the tube radius (no self-intersection)",
            });
        }
        if !centre.is_finite() {
            return Err(SurfaceError::BadOrigin {
                origin: centre.to_array(),
            });
        }
        Ok(Torus {
            centre,
            major,
            minor,
        })
    }

    /// The torus of size `d` (theory §4): centred at the world origin, R = d/3, r = d/6, so
    /// its outer diameter 2(R + r) = d fits a d³ grid.
    pub fn of_size(d: usize) -> Result<Self> {
        check_size(d, 3)?;
        let d = d as f64;
        Torus::new(DVec3::ZERO, d / 3.0, d / 6.0)
    }

    /// The torus of size `d` with tube radius `tube`: R = d/2 − r (outer diameter d).
    /// Requires `0 < tube < d/4`.
    pub fn of_size_with_tube(d: usize, tube: f64) -> Result<Self> {
        check_size(d, 3)?;
        let d = d as f64;
        if !(tube.is_finite() && tube > 0.0 && tube < d / 4.0) {
            return Err(SurfaceError::BadParameter {
                name: "tube",
                value: tube.to_string(),
                rule: "must satisfy 0 < tube < size/4 so that R = size/2 - tube exceeds tube",
            });
        }
        Torus::new(DVec3::ZERO, d / 2.0 - tube, tube)
    }

    /// The point of the tube-centre circle nearest to `p` (relative to nothing: world).
    fn ring_point(&self, p: DVec3) -> DVec3 {
        let q = p - self.centre;
        let rho = (q.x * q.x + q.y * q.y).sqrt();
        if rho > 0.0 {
            self.centre + DVec3::new(q.x / rho * self.major, q.y / rho * self.major, 0.0)
        } else {
            self.centre + DVec3::new(self.major, 0.0, 0.0)
        }
    }
}

impl AnalyticShape for Torus {
    fn signed_distance(&self, p: DVec3) -> f64 {
        let q = p - self.centre;
        let rho = (q.x * q.x + q.y * q.y).sqrt() - self.major;
        (rho * rho + q.z * q.z).sqrt() - self.minor
    }

    fn contains(&self, p: DVec3) -> bool {
        let q = p - self.centre;
        let rho = (q.x * q.x + q.y * q.y).sqrt() - self.major;
        rho * rho + q.z * q.z <= self.minor * self.minor
    }

    /// theory §4: (c − R·(c_x, c_y, 0)/|(c_x, c_y)|) normalised, c relative to the centre.
    fn normal(&self, p: DVec3) -> DVec3 {
        (p - self.ring_point(p)).try_normalize().unwrap_or(DVec3::Z)
    }
}

fn check_size(d: usize, min: usize) -> Result<()> {
    if d < min || d > 1 << 20 {
        return Err(SurfaceError::BadParameter {
            name: "size",
            value: d.to_string(),
            rule: "phantom size must be between 1 (3 for a torus) and 2^20 voxels",
        });
    }
    Ok(())
}
