//! Stokes vectors with their frame, and Mueller operators with input and output frames
//! (theory §7). Mixing frames is an explicit rotation or an error, never silent.

use crate::error::Result;
use crate::frame::Frame;
use crate::mueller::Mueller;
use crate::stokes::Stokes;

/// A Stokes vector together with the frame it is expressed in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Polarized {
    /// The Stokes vector.
    pub stokes: Stokes,
    /// Its reference frame.
    pub frame: Frame,
}

impl Polarized {
    /// Pairs a Stokes vector with its frame.
    pub const fn new(stokes: Stokes, frame: Frame) -> Self {
        Polarized { stokes, frame }
    }

    /// The same light expressed in `target` (which must share the direction):
    /// s' = M_rot(θ)·s, θ = angle from this frame's x to the target's. Unpolarized light
    /// skips the rotation.
    pub fn rotate_to(&self, target: &Frame) -> Result<Polarized> {
        let angle = self.frame.angle_to(target)?;
        let stokes = if self.stokes.is_unpolarized() {
            self.stokes
        } else {
            Mueller::rotator(angle) * self.stokes
        };
        Ok(Polarized {
            stokes,
            frame: *target,
        })
    }

    /// The sum of two values in the same frame; errors when the frames differ (use
    /// [`Polarized::add_rotated`] to rotate first).
    pub fn try_add(&self, other: &Polarized) -> Result<Polarized> {
        other.frame.check_same(&self.frame)?;
        Ok(Polarized {
            stokes: self.stokes + other.stokes,
            frame: self.frame,
        })
    }

    /// The sum after rotating `other` into this value's frame (the directions must
    /// agree).
    pub fn add_rotated(&self, other: &Polarized) -> Result<Polarized> {
        let o = other.rotate_to(&self.frame)?;
        Ok(Polarized {
            stokes: self.stokes + o.stokes,
            frame: self.frame,
        })
    }

    /// The value scaled by `k` (same frame).
    pub fn scaled(&self, k: f64) -> Polarized {
        Polarized {
            stokes: self.stokes * k,
            frame: self.frame,
        }
    }
}

/// A Mueller matrix that maps Stokes vectors in `input` to Stokes vectors in `output`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Operator {
    /// The matrix.
    pub matrix: Mueller,
    /// Frame the input must be expressed in.
    pub input: Frame,
    /// Frame of the result.
    pub output: Frame,
}

impl Operator {
    /// An operator from its matrix and frames.
    pub const fn new(matrix: Mueller, input: Frame, output: Frame) -> Self {
        Operator {
            matrix,
            input,
            output,
        }
    }

    /// An element that does not change the direction (a filter, a retarder) with its
    /// matrix given in `frame`.
    pub const fn in_frame(matrix: Mueller, frame: Frame) -> Self {
        Operator::new(matrix, frame, frame)
    }

    /// `M·s`: errors unless `p` is expressed in [`Operator::input`].
    pub fn apply(&self, p: &Polarized) -> Result<Polarized> {
        p.frame.check_same(&self.input)?;
        Ok(Polarized {
            stokes: self.matrix * p.stokes,
            frame: self.output,
        })
    }

    /// Rotates `p` into the input frame first (same direction required), then applies.
    pub fn apply_rotated(&self, p: &Polarized) -> Result<Polarized> {
        let q = p.rotate_to(&self.input)?;
        Ok(Polarized {
            stokes: self.matrix * q.stokes,
            frame: self.output,
        })
    }

    /// The chain "`self`, then `next`" (matrix `next · self`); errors unless `self`'s
    /// output frame is `next`'s input frame.
    pub fn then(&self, next: &Operator) -> Result<Operator> {
        self.output.check_same(&next.input)?;
        Ok(Operator {
            matrix: next.matrix * self.matrix,
            input: self.input,
            output: next.output,
        })
    }

    /// The same physical operator re-expressed between `input` and `output` (each must
    /// share the direction of the current one): R(θ_out) · M · R(θ_in).
    pub fn expressed_in(&self, input: &Frame, output: &Frame) -> Result<Operator> {
        let a_in = input.angle_to(&self.input)?;
        let a_out = self.output.angle_to(output)?;
        Ok(Operator {
            matrix: Mueller::rotator(a_out) * self.matrix * Mueller::rotator(a_in),
            input: *input,
            output: *output,
        })
    }
}
