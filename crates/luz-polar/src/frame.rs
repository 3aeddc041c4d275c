//! Reference frames of polarized beams (theory §7).
//!
//! A [`Frame`] is a propagation direction **k** and a unit "horizontal" axis **x** ⟂ **k**;
//! the vertical axis is **y** = **k** × **x**, so (**x**, **y**, **k**) is right-handed.
//! For an observer facing the source (**k** pointing at the eye) **x** points right and
//! **y** up, and positive angles turn **x** towards **y** (counter-clockwise).

use glam::DVec3;

use crate::error::{PolarError, Result};

/// Two frames whose directions (or x axes) differ by less than this (Euclidean distance
/// of the unit vectors) count as the same.
pub const FRAME_TOLERANCE: f64 = 1e-6;

/// A propagation direction and a horizontal axis perpendicular to it (both unit).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    dir: DVec3,
    x: DVec3,
}

fn arr(v: DVec3) -> [f64; 3] {
    v.to_array()
}

pub(crate) fn unit(name: &'static str, v: DVec3) -> Result<DVec3> {
    let len = v.length();
    if !v.is_finite() || len <= 1e-300 {
        return Err(PolarError::InvalidVector {
            name,
            value: arr(v),
            rule: "must be finite and nonzero",
        });
    }
    Ok(v / len)
}

impl Frame {
    /// A frame with direction `dir` and horizontal axis `x`. Both are normalised and the
    /// part of `x` along `dir` is removed (Gram–Schmidt), so nearly orthogonal input is
    /// fine; errors when a vector is zero or not finite, or `x` is parallel to `dir`.
    pub fn new(dir: DVec3, x: DVec3) -> Result<Self> {
        let d = unit("direction", dir)?;
        let xs = unit("horizontal axis", x)?;
        let xp = xs - d * xs.dot(d);
        if xp.length() < 1e-9 {
            return Err(PolarError::InvalidVector {
                name: "horizontal axis",
                value: arr(x),
                rule: "must not be parallel to the direction",
            });
        }
        Ok(Frame {
            dir: d,
            x: xp.normalize(),
        })
    }

    /// A frame from vectors the caller guarantees to be unit length and orthogonal (no
    /// checks: for hot loops that built them that way).
    pub const fn from_unit(dir: DVec3, x: DVec3) -> Self {
        Frame { dir, x }
    }

    /// The canonical frame of a direction: x from the branchless orthonormal basis of
    /// Duff et al. (2017), continuous except across dir.z = 0⁻/0⁺. Errors on a zero or
    /// non-finite direction.
    pub fn from_direction(dir: DVec3) -> Result<Self> {
        let d = unit("direction", dir)?;
        Ok(Frame {
            dir: d,
            x: basis_x(d),
        })
    }

    /// Propagation direction **k** (unit).
    pub const fn dir(&self) -> DVec3 {
        self.dir
    }

    /// Horizontal axis **x** (unit, ⟂ **k**).
    pub const fn x(&self) -> DVec3 {
        self.x
    }

    /// Vertical axis **y** = **k** × **x**.
    pub fn y(&self) -> DVec3 {
        self.dir.cross(self.x)
    }

    /// The frame with the same direction and x turned by `angle` radians towards y.
    pub fn rotated(&self, angle: f64) -> Self {
        let (s, c) = angle.sin_cos();
        Frame {
            dir: self.dir,
            x: self.x * c + self.y() * s,
        }
    }

    /// True when both frames share their direction within [`FRAME_TOLERANCE`].
    pub fn same_direction(&self, other: &Frame) -> bool {
        (self.dir - other.dir).length() <= FRAME_TOLERANCE
    }

    /// True when direction and x axis agree within [`FRAME_TOLERANCE`].
    pub fn same_frame(&self, other: &Frame) -> bool {
        self.same_direction(other) && (self.x - other.x).length() <= FRAME_TOLERANCE
    }

    /// The signed angle θ from this frame's x axis to `target`'s, about the common
    /// direction (positive towards this frame's y). `Mueller::rotator(θ)` re-expresses a
    /// Stokes vector from `self` into `target`. Errors when the directions differ.
    pub fn angle_to(&self, target: &Frame) -> Result<f64> {
        if !self.same_direction(target) {
            return Err(PolarError::DirectionMismatch {
                expected: arr(target.dir),
                found: arr(self.dir),
            });
        }
        Ok(self
            .dir
            .dot(self.x.cross(target.x))
            .atan2(self.x.dot(target.x)))
    }

    /// Error unless `self` and `expected` are the same frame.
    pub fn check_same(&self, expected: &Frame) -> Result<()> {
        if self.same_frame(expected) {
            Ok(())
        } else {
            Err(PolarError::FrameMismatch {
                expected_dir: arr(expected.dir),
                expected_x: arr(expected.x),
                found_dir: arr(self.dir),
                found_x: arr(self.x),
            })
        }
    }
}

/// x of the Duff et al. orthonormal basis of a unit vector.
fn basis_x(n: DVec3) -> DVec3 {
    let sign = 1.0_f64.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    DVec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x)
}
