//! Polarized radiance: a Stokes vector per colour channel (luz-polar) with its reference
//! frame (theory §7).
//!
//! The frame of a beam is its propagation direction `dir` and a unit "horizontal" axis
//! `x ⟂ dir`; `y = dir × x`, so `(x, y, dir)` is right-handed and angles run from `x`
//! towards `y` — counter-clockwise for an observer looking into the beam, as in luz-polar.
//! Every interaction first rotates the Stokes vectors into the frame the element is
//! defined in (the s-axis `k × n / |k × n|` for Fresnel interfaces, the transmission axis
//! for polarizers); sums rotate the second beam into the first's frame. Nothing combines
//! values in different frames silently.

use crate::radiance::{Radiance, Specular};
use crate::ray::{orthonormal_basis, perpendicular};
use glam::{Vec3, Vec4};
use luz_polar::Mueller;
use num_complex::Complex64;

/// Stokes vectors `(s₀, s₁, s₂, s₃)` of the red, green and blue channels in one frame,
/// in f32 (the interaction matrices come from luz-polar in f64 and are applied in f32).
///
/// Unpolarized light (`polarized == false`: `s₁ = s₂ = s₃ = 0` in every channel) reads
/// the same in every frame, so it carries no frame (`x` is unused) and no element has to
/// rotate it; only a polarizing interaction (a filter, a Fresnel surface with Rₛ ≠ Rₚ, a
/// polarized light) gives a beam its frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PolarizedRgb {
    /// Propagation direction (unit; zero for "no light").
    pub dir: Vec3,
    /// Horizontal axis of the frame (unit, ⟂ `dir`) when `polarized`; unused otherwise.
    pub x: Vec3,
    /// Stokes vector per channel.
    pub s: [Vec4; 3],
    /// False if every channel is unpolarized (then `s₁ = s₂ = s₃ = 0`).
    pub polarized: bool,
}

/// `(cos 2θ, sin 2θ)` of the angle θ that turns the unit axis `x` onto the unit axis
/// `new_x` about `dir` (towards `y = dir × x`), from a dot and a triple product — no
/// trigonometry: with `c = ⟨x, x'⟩`, `s = ⟨dir, x × x'⟩`, `cos 2θ = (c² − s²)/(c² + s²)`,
/// `sin 2θ = 2cs/(c² + s²)`.
#[inline]
pub fn double_angle(dir: Vec3, x: Vec3, new_x: Vec3) -> (f32, f32) {
    let c = x.dot(new_x);
    let s = dir.dot(x.cross(new_x));
    let n = c * c + s * s;
    if n <= 0.0 || !n.is_finite() {
        return (1.0, 0.0);
    }
    ((c * c - s * s) / n, 2.0 * c * s / n)
}

/// The frame rotation M_rot(θ) of theory §7 (luz-polar's `Mueller::rotator`) applied to one
/// Stokes vector, given `(cos 2θ, sin 2θ)`.
#[inline]
fn rotate(v: Vec4, c2: f32, s2: f32) -> Vec4 {
    Vec4::new(v.x, c2 * v.y + s2 * v.z, -s2 * v.y + c2 * v.z, v.w)
}

/// An element of the s/p form `[[a,b,0,0],[b,a,0,0],[0,0,c,−d],[0,0,d,c]]`
/// (luz-polar's `Mueller::from_sp_cross`: Fresnel reflection and transmission).
#[derive(Debug, Clone, Copy, PartialEq)]
struct SpElement {
    a: f32,
    b: f32,
    c: f32,
    d: f32,
}

impl SpElement {
    /// The element's entries read from a luz-polar matrix of that form.
    fn from_mueller(m: &Mueller) -> Self {
        let r = m.rows();
        SpElement {
            a: r[0][0] as f32,
            b: r[0][1] as f32,
            c: r[2][2] as f32,
            d: r[3][2] as f32,
        }
    }

    #[inline]
    fn apply(&self, v: Vec4) -> Vec4 {
        Vec4::new(
            self.a * v.x + self.b * v.y,
            self.b * v.x + self.a * v.y,
            self.c * v.z - self.d * v.w,
            self.d * v.z + self.c * v.w,
        )
    }
}

impl PolarizedRgb {
    #[inline]
    fn is_black(&self) -> bool {
        self.s[0].x == 0.0 && self.s[1].x == 0.0 && self.s[2].x == 0.0
    }

    /// The same light expressed in the frame with horizontal axis `new_x` (unit, ⟂ `dir`).
    #[inline]
    pub fn in_frame(self, new_x: Vec3) -> Self {
        if !self.polarized {
            return PolarizedRgb { x: new_x, ..self };
        }
        let (c2, s2) = double_angle(self.dir, self.x, new_x);
        PolarizedRgb {
            x: new_x,
            s: self.s.map(|v| rotate(v, c2, s2)),
            ..self
        }
    }

    /// The Stokes vector of channel `c` as a luz-polar value (f64).
    pub fn stokes_of(&self, c: usize) -> luz_polar::Stokes {
        let v = self.s[c];
        luz_polar::Stokes::new(v.x as f64, v.y as f64, v.z as f64, v.w as f64)
    }

    /// Degree of polarization per channel.
    pub fn dop(&self) -> Vec3 {
        let d = |v: Vec4| {
            if v.x > 0.0 {
                (v.y * v.y + v.z * v.z + v.w * v.w).sqrt() / v.x
            } else {
                0.0
            }
        };
        Vec3::new(d(self.s[0]), d(self.s[1]), d(self.s[2]))
    }
}

impl Radiance for PolarizedRgb {
    const POLARIZED: bool = true;

    fn zero() -> Self {
        PolarizedRgb {
            dir: Vec3::ZERO,
            x: Vec3::ZERO,
            s: [Vec4::ZERO; 3],
            polarized: false,
        }
    }

    #[inline]
    fn unpolarized(rgb: Vec3, dir: Vec3) -> Self {
        PolarizedRgb {
            dir,
            x: Vec3::ZERO,
            s: [
                Vec4::new(rgb.x, 0.0, 0.0, 0.0),
                Vec4::new(rgb.y, 0.0, 0.0, 0.0),
                Vec4::new(rgb.z, 0.0, 0.0, 0.0),
            ],
            polarized: false,
        }
    }

    fn linear(rgb: Vec3, dir: Vec3, field: Vec3) -> Self {
        PolarizedRgb {
            dir,
            x: perpendicular(field, dir),
            s: [
                Vec4::new(rgb.x, rgb.x, 0.0, 0.0),
                Vec4::new(rgb.y, rgb.y, 0.0, 0.0),
                Vec4::new(rgb.z, rgb.z, 0.0, 0.0),
            ],
            polarized: true,
        }
    }

    #[inline]
    fn intensity(&self) -> Vec3 {
        Vec3::new(self.s[0].x, self.s[1].x, self.s[2].x)
    }

    fn scaled(self, k: Vec3) -> Self {
        PolarizedRgb {
            s: [self.s[0] * k.x, self.s[1] * k.y, self.s[2] * k.z],
            ..self
        }
    }

    fn plus(self, other: Self) -> Self {
        if other.is_black() {
            return self;
        }
        if self.is_black() {
            return other;
        }
        // Unpolarized light reads the same in every frame: no rotation needed.
        let (base, add) = if self.polarized || !other.polarized {
            (self, other.in_frame(self.x))
        } else {
            (other, self)
        };
        PolarizedRgb {
            s: [
                base.s[0] + add.s[0],
                base.s[1] + add.s[1],
                base.s[2] + add.s[2],
            ],
            ..base
        }
    }

    #[inline]
    fn polarizer(self, axis: Vec3, mask: [bool; 3], t: f32) -> Self {
        if self.is_black() || mask == [false; 3] {
            return self;
        }
        // The ideal polarizer along the frame's x axis (theory §7, corrected, φ = 0):
        // luz-polar's `Mueller::linear_polarizer(0)` = ½[[1,1,0,0],[1,1,0,0],0,0] times t,
        // so a channel leaves as ½ t (s₀ + s₁) (1, 1, 0, 0).
        let h = 0.5 * t;
        let pass = |v: Vec4, m: bool| {
            if m {
                let i = h * (v.x + v.y);
                Vec4::new(i, i, 0.0, 0.0)
            } else {
                v
            }
        };
        // `axis` is unit and ⟂ the beam (the trait's contract): it is the new frame's x.
        // Unpolarized light needs no rotation into it (s₁ = s₂ = s₃ = 0 in every frame).
        let s = if self.polarized {
            self.in_frame(axis).s
        } else {
            self.s
        };
        PolarizedRgb {
            dir: self.dir,
            x: axis,
            s: [
                pass(s[0], mask[0]),
                pass(s[1], mask[1]),
                pass(s[2], mask[2]),
            ],
            polarized: true,
        }
    }

    fn element(self, axis: Vec3, m: &[[f32; 4]; 4]) -> Self {
        if self.is_black() {
            return self;
        }
        // An element whose first column is (m₀₀, 0, 0, 0) leaves unpolarized light
        // unpolarized (retarders): no frame, a scale.
        let polarizes = m[1][0] != 0.0 || m[2][0] != 0.0 || m[3][0] != 0.0;
        if !self.polarized && !polarizes {
            return PolarizedRgb {
                s: self.s.map(|v| v * m[0][0]),
                ..self
            };
        }
        let s = if self.polarized {
            self.in_frame(axis).s
        } else {
            self.s
        };
        let row = |r: &[f32; 4]| Vec4::from_array(*r);
        let (r0, r1, r2, r3) = (row(&m[0]), row(&m[1]), row(&m[2]), row(&m[3]));
        let apply = |v: Vec4| Vec4::new(r0.dot(v), r1.dot(v), r2.dot(v), r3.dot(v));
        PolarizedRgb {
            dir: self.dir,
            x: axis,
            s: s.map(apply),
            polarized: true,
        }
    }

    fn specular(self, g: &Specular) -> Self {
        if self.is_black() {
            return PolarizedRgb::zero();
        }
        // s-axis of the plane of incidence; at normal incidence keep the current axis.
        let k = g.dir_in.cross(g.normal);
        let s_axis = if k.length_squared() > 1e-12 {
            k.normalize()
        } else if self.polarized {
            perpendicular(self.x, g.dir_in)
        } else {
            orthonormal_basis(g.dir_in).0
        };
        let v = self.in_frame(s_axis);
        let cos_i = (-(g.dir_in.dot(g.normal)) as f64).clamp(-1.0, 1.0);
        let element = |c: usize| -> SpElement {
            match g.eta {
                // The perfect conductor: Rₛ = Rₚ = 1, rₛrₚ* = −1.
                None => SpElement::from_mueller(&Mueller::from_sp_cross(
                    1.0,
                    1.0,
                    Complex64::new(-1.0, 0.0),
                )),
                Some(eta) => match luz_polar::fresnel::fresnel(cos_i, eta[c]) {
                    Ok(f) if g.transmit => SpElement::from_mueller(&f.transmission()),
                    Ok(f) => SpElement::from_mueller(&f.reflection()),
                    Err(_) => SpElement {
                        a: 0.0,
                        b: 0.0,
                        c: 0.0,
                        d: 0.0,
                    },
                },
            }
        };
        let m0 = element(0);
        let m1 = if g.eta.is_some_and(|e| e[1] != e[0]) {
            element(1)
        } else {
            m0
        };
        let m2 = if g.eta.is_some_and(|e| e[2] != e[1]) {
            element(2)
        } else {
            m1
        };
        let tint = g.tint;
        // Unpolarized light stays unpolarized unless Rₛ ≠ Rₚ (b ≠ 0).
        let polarized = v.polarized || m0.b != 0.0 || m1.b != 0.0 || m2.b != 0.0;
        PolarizedRgb {
            dir: g.dir_out,
            x: s_axis,
            s: [
                m0.apply(v.s[0]) * tint.x,
                m1.apply(v.s[1]) * tint.y,
                m2.apply(v.s[2]) * tint.z,
            ],
            polarized,
        }
    }

    fn stokes(&self, x: Vec3) -> [Vec4; 3] {
        if !self.polarized {
            return self.s;
        }
        // The rotation angle needs neither a unit axis nor a new frame (`double_angle`
        // is scale-invariant): only the Stokes vectors are asked for.
        let (c2, s2) = double_angle(self.dir, self.x, x);
        self.s.map(|v| rotate(v, c2, s2))
    }

    #[inline]
    fn stokes_with(&self, x: impl FnOnce() -> Vec3) -> [Vec4; 3] {
        if !self.polarized {
            return self.s;
        }
        self.stokes(x())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crossed_polarizers_block_and_45_degrees_halves() {
        let dir = Vec3::new(0.3, -0.2, 1.0).normalize();
        let e = perpendicular(Vec3::X, dir);
        let l = PolarizedRgb::linear(Vec3::ONE, dir, e);
        let crossed = l.polarizer(dir.cross(e), [true; 3], 1.0);
        assert!(crossed.intensity().max_element() < 1e-7);
        let diag = crate::light::rotate_about(e, dir, std::f32::consts::FRAC_PI_4);
        let half = l.polarizer(diag, [true; 3], 1.0);
        assert!((half.intensity() - Vec3::splat(0.5)).abs().max_element() < 1e-6);
        let red_only = l.polarizer(dir.cross(e), [true, false, false], 1.0);
        assert!(red_only.intensity().x < 1e-7);
        assert!((red_only.intensity().y - 1.0).abs() < 1e-6);
    }

    #[test]
    fn frame_rotation_preserves_the_physical_state() {
        let dir = Vec3::Z;
        let l = PolarizedRgb::linear(Vec3::ONE, dir, Vec3::X);
        // Seen in a frame turned by 45°, horizontal light reads (1, 0, -1, 0).
        let r = l.in_frame(Vec3::new(1.0, 1.0, 0.0).normalize());
        assert!((r.s[0].z + 1.0).abs() < 1e-6 && r.s[0].y.abs() < 1e-6);
        // Adding two beams in different frames rotates, never mixes frames.
        let sum = l.plus(r);
        assert!((sum.s[0].y - 2.0).abs() < 1e-6 && sum.s[0].z.abs() < 1e-6);
    }

    #[test]
    fn conductor_reflection_agrees_with_luz_polar_surface_step() {
        use glam::DVec3;
        use luz_polar::{Frame, Polarized};
        let n = Vec3::new(0.1, 1.0, -0.2).normalize();
        let dir_in = Vec3::new(0.6, -0.7, 0.2).normalize();
        let x0 = perpendicular(Vec3::Z, dir_in);
        let field = crate::light::rotate_about(x0, dir_in, 0.4);
        let beam = PolarizedRgb::linear(Vec3::ONE, dir_in, field);
        let eta = Complex64::new(0.18, 3.42);
        let out_dir = crate::ray::reflect(-dir_in, n);
        let ours = beam.specular(&Specular {
            normal: n,
            dir_in,
            dir_out: out_dir,
            eta: Some([eta; 3]),
            transmit: false,
            tint: Vec3::ONE,
        });
        let d = |v: Vec3| DVec3::new(v.x as f64, v.y as f64, v.z as f64);
        let frame = Frame::new(d(dir_in), d(beam.x)).unwrap();
        let theirs =
            luz_polar::reflect(&Polarized::new(beam.stokes_of(0), frame), d(n), eta).unwrap();
        let target = Frame::new(d(ours.dir), d(ours.x)).unwrap();
        let theirs = theirs.rotate_to(&target).unwrap().stokes;
        assert!(
            ours.stokes_of(0).max_abs_diff(theirs) < 1e-5,
            "{:?} vs {theirs:?}",
            ours.s[0]
        );
    }
}
