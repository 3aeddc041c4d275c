//! Stokes vectors (theory §7) and their derived quantities.
//!
//! Conventions (see `docs/polarization.md`): in a frame with horizontal axis **x**,
//! vertical axis **y** = **k** × **x** and propagation direction **k**, a field
//! E = Eₓ**x** + E_y**y** (time dependence e^{i(kz−ωt)}) has
//! s₀ = |Eₓ|²+|E_y|², s₁ = |Eₓ|²−|E_y|², s₂ = 2 Re(Eₓ E_y*), s₃ = 2 Im(Eₓ E_y*).
//! Angles of linear polarization are measured from **x** towards **y**; s₃ > 0 is right
//! circular: the field turns clockwise for an observer facing the source.

use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

use num_complex::Complex64;

use crate::error::{PolarError, Result};
use crate::jones::JonesVector;

/// Default relative tolerance for physical-validity checks.
pub const PHYSICAL_TOLERANCE: f64 = 1e-9;

/// Handedness of circular (or elliptical) polarization.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Handedness {
    /// s₃ > 0: clockwise for an observer facing the source.
    Right,
    /// s₃ < 0: counter-clockwise for an observer facing the source.
    Left,
}

/// A Stokes vector (s₀, s₁, s₂, s₃) (theory §7). It only has a meaning in a reference
/// frame; [`crate::Polarized`] pairs the two.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Stokes {
    /// Total intensity.
    pub s0: f64,
    /// Horizontal (+) versus vertical (−) linear polarization.
    pub s1: f64,
    /// +45° (+) versus −45° (−) linear polarization.
    pub s2: f64,
    /// Right (+) versus left (−) circular polarization.
    pub s3: f64,
}

/// The result of [`Stokes::project_physical`]: the repaired vector and how far it moved.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Repaired {
    /// The nearest physical Stokes vector (Euclidean distance in R⁴).
    pub stokes: Stokes,
    /// Euclidean distance between the input and [`Repaired::stokes`] (0 if it was physical).
    pub moved: f64,
}

impl Stokes {
    /// The zero vector (no light).
    pub const ZERO: Stokes = Stokes::new(0.0, 0.0, 0.0, 0.0);

    /// A Stokes vector from its four components.
    pub const fn new(s0: f64, s1: f64, s2: f64, s3: f64) -> Self {
        Stokes { s0, s1, s2, s3 }
    }

    /// From an array `[s0, s1, s2, s3]`.
    pub const fn from_array(s: [f64; 4]) -> Self {
        Stokes::new(s[0], s[1], s[2], s[3])
    }

    /// As an array `[s0, s1, s2, s3]`.
    pub const fn to_array(self) -> [f64; 4] {
        [self.s0, self.s1, self.s2, self.s3]
    }

    /// Unpolarized light of intensity `intensity`: (I, 0, 0, 0).
    pub const fn unpolarized(intensity: f64) -> Self {
        Stokes::new(intensity, 0.0, 0.0, 0.0)
    }

    /// Fully linearly polarized light at `angle` radians from the frame's x axis towards
    /// its y axis: I(1, cos 2ψ, sin 2ψ, 0).
    pub fn linear(intensity: f64, angle: f64) -> Self {
        let (s, c) = crate::angle::sin_cos(2.0 * angle);
        Stokes::new(intensity, intensity * c, intensity * s, 0.0)
    }

    /// Fully circularly polarized light: I(1, 0, 0, ±1), + for [`Handedness::Right`].
    pub fn circular(intensity: f64, hand: Handedness) -> Self {
        let sign = match hand {
            Handedness::Right => 1.0,
            Handedness::Left => -1.0,
        };
        Stokes::new(intensity, 0.0, 0.0, sign * intensity)
    }

    /// Fully polarized elliptical light with azimuth ψ (radians, from x towards y) and
    /// ellipticity angle χ ∈ [−π/4, π/4] (tan χ = ratio of the ellipse's axes, χ > 0 right
    /// handed): I(1, cos 2χ cos 2ψ, cos 2χ sin 2ψ, sin 2χ).
    pub fn elliptical(intensity: f64, azimuth: f64, ellipticity: f64) -> Self {
        let (s2x, c2x) = crate::angle::sin_cos(2.0 * ellipticity);
        let (s2p, c2p) = crate::angle::sin_cos(2.0 * azimuth);
        Stokes::new(
            intensity,
            intensity * c2x * c2p,
            intensity * c2x * s2p,
            intensity * s2x,
        )
    }

    /// Partially polarized light: a fraction `dop` ∈ [0, 1] of fully polarized
    /// elliptical light (see [`Stokes::elliptical`]) plus unpolarized light.
    pub fn partially_polarized(
        intensity: f64,
        dop: f64,
        azimuth: f64,
        ellipticity: f64,
    ) -> Result<Self> {
        if !(0.0..=1.0).contains(&dop) {
            return Err(PolarError::BadParameter {
                name: "dop",
                value: dop,
                rule: "degree of polarization must lie in [0, 1]",
            });
        }
        let p = Stokes::elliptical(intensity, azimuth, ellipticity);
        Ok(Stokes::new(intensity, dop * p.s1, dop * p.s2, dop * p.s3))
    }

    /// The Stokes vector of a Jones vector (Eₓ, E_y), using the conventions of the module
    /// doc: s₂ = 2 Re(Eₓ E_y*), s₃ = 2 Im(Eₓ E_y*).
    pub fn from_jones(e: JonesVector) -> Self {
        let [ex, ey] = e;
        let cross: Complex64 = ex * ey.conj();
        Stokes::new(
            ex.norm_sqr() + ey.norm_sqr(),
            ex.norm_sqr() - ey.norm_sqr(),
            2.0 * cross.re,
            2.0 * cross.im,
        )
    }

    /// Total intensity s₀.
    pub fn intensity(self) -> f64 {
        self.s0
    }

    /// Intensity of the polarized part, |s⃗| = √(s₁²+s₂²+s₃²).
    pub fn polarized_intensity(self) -> f64 {
        (self.s1 * self.s1 + self.s2 * self.s2 + self.s3 * self.s3).sqrt()
    }

    /// Degree of polarization |s⃗|/s₀ (0 when s₀ ≤ 0).
    pub fn dop(self) -> f64 {
        ratio(self.polarized_intensity(), self.s0)
    }

    /// Degree of linear polarization √(s₁²+s₂²)/s₀ (0 when s₀ ≤ 0).
    pub fn dolp(self) -> f64 {
        ratio(self.s1.hypot(self.s2), self.s0)
    }

    /// Degree of circular polarization |s₃|/s₀ (0 when s₀ ≤ 0); the sign is in
    /// [`Stokes::handedness`].
    pub fn docp(self) -> f64 {
        ratio(self.s3.abs(), self.s0)
    }

    /// Angle of linear polarization ψ = ½ atan2(s₂, s₁) ∈ (−π/2, π/2], radians from the
    /// frame's x axis towards its y axis (0 for light with no linear part).
    pub fn aolp(self) -> f64 {
        0.5 * self.s2.atan2(self.s1)
    }

    /// Ellipticity angle χ = ½ asin(s₃/|s⃗|) ∈ [−π/4, π/4] of the polarized part (0 for
    /// unpolarized light).
    pub fn ellipticity(self) -> f64 {
        let p = self.polarized_intensity();
        if p > 0.0 {
            0.5 * (self.s3 / p).clamp(-1.0, 1.0).asin()
        } else {
            0.0
        }
    }

    /// Handedness of the circular part, `None` when s₃ = 0.
    pub fn handedness(self) -> Option<Handedness> {
        if self.s3 > 0.0 {
            Some(Handedness::Right)
        } else if self.s3 < 0.0 {
            Some(Handedness::Left)
        } else {
            None
        }
    }

    /// True when s₁ = s₂ = s₃ = 0 exactly (a frame rotation leaves it unchanged).
    pub fn is_unpolarized(self) -> bool {
        self.s1 == 0.0 && self.s2 == 0.0 && self.s3 == 0.0
    }

    /// By how much |s⃗| exceeds s₀ (≤ 0 for a physical vector).
    pub fn excess(self) -> f64 {
        self.polarized_intensity() - self.s0
    }

    /// True when the components are finite and s₀ ≥ |s⃗| − `tolerance`·max(|s₀|, |s⃗|)
    /// (a relative tolerance; [`PHYSICAL_TOLERANCE`] is a good default).
    pub fn is_physical(self, tolerance: f64) -> bool {
        let finite = self.to_array().iter().all(|v| v.is_finite());
        let p = self.polarized_intensity();
        finite && self.s0 >= p - tolerance * self.s0.abs().max(p)
    }

    /// [`Stokes::is_physical`] as a `Result` naming the excess.
    pub fn check_physical(self, tolerance: f64) -> Result<Self> {
        if self.is_physical(tolerance) {
            Ok(self)
        } else {
            Err(PolarError::NonPhysicalStokes {
                value: self.to_array(),
                excess: self.excess(),
            })
        }
    }

    /// The nearest physical Stokes vector (Euclidean projection onto the cone
    /// s₀ ≥ |s⃗|) and the distance moved. Use it to repair small round-off violations and
    /// check `moved` to detect real errors.
    pub fn project_physical(self) -> Repaired {
        let p = self.polarized_intensity();
        if p <= self.s0 {
            return Repaired {
                stokes: self,
                moved: 0.0,
            };
        }
        let stokes = if p <= -self.s0 {
            Stokes::ZERO
        } else {
            let t = 0.5 * (self.s0 + p);
            let f = t / p;
            Stokes::new(t, self.s1 * f, self.s2 * f, self.s3 * f)
        };
        let moved = (self - stokes).norm();
        Repaired { stokes, moved }
    }

    /// Euclidean norm in R⁴ (for comparisons, not a physical quantity).
    pub fn norm(self) -> f64 {
        (self.s0 * self.s0 + self.s1 * self.s1 + self.s2 * self.s2 + self.s3 * self.s3).sqrt()
    }

    /// Largest absolute component difference to `other`.
    pub fn max_abs_diff(self, other: Stokes) -> f64 {
        let d = self - other;
        d.s0.abs().max(d.s1.abs()).max(d.s2.abs()).max(d.s3.abs())
    }
}

fn ratio(num: f64, den: f64) -> f64 {
    if den > 0.0 { num / den } else { 0.0 }
}

impl Add for Stokes {
    type Output = Stokes;
    fn add(self, o: Stokes) -> Stokes {
        Stokes::new(
            self.s0 + o.s0,
            self.s1 + o.s1,
            self.s2 + o.s2,
            self.s3 + o.s3,
        )
    }
}

impl AddAssign for Stokes {
    fn add_assign(&mut self, o: Stokes) {
        *self = *self + o;
    }
}

impl Sub for Stokes {
    type Output = Stokes;
    fn sub(self, o: Stokes) -> Stokes {
        Stokes::new(
            self.s0 - o.s0,
            self.s1 - o.s1,
            self.s2 - o.s2,
            self.s3 - o.s3,
        )
    }
}

impl SubAssign for Stokes {
    fn sub_assign(&mut self, o: Stokes) {
        *self = *self - o;
    }
}

impl Neg for Stokes {
    type Output = Stokes;
    fn neg(self) -> Stokes {
        Stokes::new(-self.s0, -self.s1, -self.s2, -self.s3)
    }
}

impl Mul<f64> for Stokes {
    type Output = Stokes;
    fn mul(self, k: f64) -> Stokes {
        Stokes::new(self.s0 * k, self.s1 * k, self.s2 * k, self.s3 * k)
    }
}

impl Mul<Stokes> for f64 {
    type Output = Stokes;
    fn mul(self, s: Stokes) -> Stokes {
        s * self
    }
}

impl MulAssign<f64> for Stokes {
    fn mul_assign(&mut self, k: f64) {
        *self = *self * k;
    }
}

impl Div<f64> for Stokes {
    type Output = Stokes;
    fn div(self, k: f64) -> Stokes {
        Stokes::new(self.s0 / k, self.s1 / k, self.s2 / k, self.s3 / k)
    }
}

impl std::iter::Sum for Stokes {
    fn sum<I: Iterator<Item = Stokes>>(iter: I) -> Stokes {
        iter.fold(Stokes::ZERO, |a, b| a + b)
    }
}

impl From<[f64; 4]> for Stokes {
    fn from(s: [f64; 4]) -> Self {
        Stokes::from_array(s)
    }
}

impl From<Stokes> for [f64; 4] {
    fn from(s: Stokes) -> Self {
        s.to_array()
    }
}
