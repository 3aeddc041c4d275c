//! Analytic solids with exact chord lengths, for projections of phantoms (theory §5): the
//! line integral of a solid's indicator along a ray is the total length of the ray inside.
//!
//! These mirror the phantoms of the surface crate (same parameters: ball of radius ρ, torus
//! with axis z, tube-centre radius R, tube radius r) without depending on it.

use crate::beam::Line;
use crate::error::{ArtError, positive};
use crate::roots::{eval, roots_in};
use glam::DVec3;

/// A solid whose indicator can be integrated exactly along a line.
pub trait Solid: Sync {
    /// Length of the part of `ray`'s line (t ∈ ℝ) inside the solid.
    fn chord(&self, ray: &Line) -> f64;

    /// Whether `p` is inside (closed solid).
    fn contains(&self, p: DVec3) -> bool;
}

/// A ball of radius `radius` centred at `centre`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ball {
    /// Centre.
    pub centre: DVec3,
    /// Radius.
    pub radius: f64,
}

impl Ball {
    /// A ball; radius finite and > 0, centre finite.
    pub fn new(centre: DVec3, radius: f64) -> Result<Self, ArtError> {
        finite_centre(centre)?;
        Ok(Ball {
            centre,
            radius: positive("ball radius", radius)?,
        })
    }
}

impl Solid for Ball {
    /// `2√(ρ² − s²)` for a line at distance s < ρ from the centre.
    fn chord(&self, ray: &Line) -> f64 {
        let q = ray.origin - self.centre;
        let b = q.dot(ray.direction);
        let s2 = (q - b * ray.direction).length_squared();
        let h = self.radius * self.radius - s2;
        if h > 0.0 { 2.0 * h.sqrt() } else { 0.0 }
    }

    fn contains(&self, p: DVec3) -> bool {
        (p - self.centre).length_squared() <= self.radius * self.radius
    }
}

/// A torus with axis parallel to z through `centre`, tube-centre radius `major` (R) and
/// tube radius `minor` (r), 0 < r < R.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Torus {
    /// Centre.
    pub centre: DVec3,
    /// R.
    pub major: f64,
    /// r.
    pub minor: f64,
}

impl Torus {
    /// A torus; requires finite `0 < minor < major` and a finite centre.
    pub fn new(centre: DVec3, major: f64, minor: f64) -> Result<Self, ArtError> {
        finite_centre(centre)?;
        let minor = positive("tube radius", minor)?;
        if !(major.is_finite() && major > minor) {
            return Err(ArtError::BadParameter {
                name: "major radius",
                value: major.to_string(),
                rule: "must be finite and greater than the tube radius",
            });
        }
        Ok(Torus {
            centre,
            major,
            minor,
        })
    }
}

impl Solid for Torus {
    /// Points `q = o + t d` (relative to the centre) are inside iff
    /// `f = (|q|² + R² − r²)² − 4R²(q_x² + q_y²) ≤ 0`, a quartic in t. The line is moved to
    /// its point nearest the centre and scaled by R + r so t stays in [−1, 1]; the quartic's
    /// real roots in the bounding sphere are isolated through its derivatives and refined
    /// by bracketed Newton steps ([`roots_in`]), which stays accurate for grazing rays and double roots.
    /// The chord is the total length of the pieces where f < 0.
    fn chord(&self, ray: &Line) -> f64 {
        let scale = self.major + self.minor;
        let d = ray.direction;
        let q = ray.origin - self.centre;
        let q0 = (q - q.dot(d) * d) / scale;
        let rho2 = q0.length_squared();
        if rho2 >= 1.0 {
            return 0.0;
        }
        let big = self.major / scale;
        let small = self.minor / scale;
        let k = rho2 + big * big - small * small;
        let r4 = 4.0 * big * big;
        let c = [
            k * k - r4 * (q0.x * q0.x + q0.y * q0.y),
            -2.0 * r4 * (q0.x * d.x + q0.y * d.y),
            2.0 * k - r4 * (d.x * d.x + d.y * d.y),
            0.0,
            1.0,
        ];
        let half = (1.0 - rho2).sqrt();
        let mut knots = vec![-half];
        knots.extend(roots_in(&c, -half, half));
        knots.push(half);
        let mut length = 0.0;
        for w in knots.windows(2) {
            if w[1] > w[0] && eval(&c, 0.5 * (w[0] + w[1])) < 0.0 {
                length += w[1] - w[0];
            }
        }
        length * scale
    }

    fn contains(&self, p: DVec3) -> bool {
        let q = p - self.centre;
        let rho = (q.x * q.x + q.y * q.y).sqrt() - self.major;
        rho * rho + q.z * q.z <= self.minor * self.minor
    }
}

fn finite_centre(centre: DVec3) -> Result<(), ArtError> {
    if centre.is_finite() {
        Ok(())
    } else {
        Err(ArtError::BadParameter {
            name: "centre",
            value: centre.to_string(),
            rule: "must be finite",
        })
    }
}
