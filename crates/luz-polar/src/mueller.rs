//! Mueller matrices (theory §7): the 4×4 type with a non-polarizing fast path, and the
//! elementary optical elements as associated functions (names follow Mitsuba 3's
//! `mueller.h`; the conventions are in `docs/polarization.md`).
//!
//! All angles are radians, measured from the frame's x axis towards its y axis
//! (counter-clockwise for an observer facing the source).

use std::ops::{Add, Mul};

use num_complex::Complex64;

use crate::error::{PolarError, Result, check_finite};
use crate::jones::JonesMatrix;
use crate::stokes::Stokes;

/// Which structure a [`Mueller`] matrix is known to have. Products and `M·s` use it to
/// skip the full 4×4 arithmetic.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MuellerKind {
    /// σ·Id: scales every Stokes component alike (an attenuator; non-polarizing).
    Scalar,
    /// diag(σ, 0, 0, 0): an ideal depolarizer (Lambertian surfaces).
    Depolarizer,
    /// Anything else.
    General,
}

/// A 4×4 Mueller matrix, row-major, f64, with a [`MuellerKind`] tag.
///
/// The full matrix is always stored (so [`Mueller::rows`] is free); the tag is exact:
/// constructors set it only when the structure holds, and [`Mueller::from_rows`] detects
/// it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mueller {
    m: [[f64; 4]; 4],
    kind: MuellerKind,
}

impl Default for Mueller {
    fn default() -> Self {
        Mueller::IDENTITY
    }
}

const fn scalar_rows(s: f64) -> [[f64; 4]; 4] {
    [
        [s, 0.0, 0.0, 0.0],
        [0.0, s, 0.0, 0.0],
        [0.0, 0.0, s, 0.0],
        [0.0, 0.0, 0.0, s],
    ]
}

const fn depolarizer_rows(s: f64) -> [[f64; 4]; 4] {
    [
        [s, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0],
    ]
}

fn classify(m: &[[f64; 4]; 4]) -> MuellerKind {
    let s = m[0][0];
    let mut scalar = true;
    let mut depol = true;
    for (i, row) in m.iter().enumerate() {
        for (j, &v) in row.iter().enumerate() {
            if i == 0 && j == 0 {
                continue;
            }
            let expected_scalar = if i == j { s } else { 0.0 };
            if v != expected_scalar {
                scalar = false;
            }
            if v != 0.0 {
                depol = false;
            }
        }
    }
    if scalar {
        MuellerKind::Scalar
    } else if depol {
        MuellerKind::Depolarizer
    } else {
        MuellerKind::General
    }
}

impl Mueller {
    /// The identity (free space, a perfect non-polarizing window).
    pub const IDENTITY: Mueller = Mueller {
        m: scalar_rows(1.0),
        kind: MuellerKind::Scalar,
    };

    /// The zero matrix (an opaque element).
    pub const ZERO: Mueller = Mueller {
        m: scalar_rows(0.0),
        kind: MuellerKind::Scalar,
    };

    /// A matrix from its rows; the [`MuellerKind`] is detected exactly.
    pub fn from_rows(m: [[f64; 4]; 4]) -> Self {
        Mueller {
            kind: classify(&m),
            m,
        }
    }

    /// The rows, `rows()[i][j]` = mᵢⱼ.
    pub const fn rows(&self) -> &[[f64; 4]; 4] {
        &self.m
    }

    /// Element mᵢⱼ (row `i`, column `j`, both in 0..4).
    pub fn get(&self, i: usize, j: usize) -> Option<f64> {
        self.m.get(i).and_then(|r| r.get(j)).copied()
    }

    /// The structure tag (see [`MuellerKind`]).
    pub const fn kind(&self) -> MuellerKind {
        self.kind
    }

    /// True for σ·Id (attenuators): such elements commute with frame rotations, so a
    /// chain of them needs no frame bookkeeping.
    pub const fn is_non_polarizing(&self) -> bool {
        matches!(self.kind, MuellerKind::Scalar)
    }

    /// The transpose.
    pub fn transpose(&self) -> Self {
        let mut t = [[0.0; 4]; 4];
        for (i, row) in self.m.iter().enumerate() {
            for (j, &v) in row.iter().enumerate() {
                t[j][i] = v;
            }
        }
        Mueller {
            m: t,
            kind: self.kind,
        }
    }

    /// Largest absolute element difference to `other`.
    pub fn max_abs_diff(&self, other: &Mueller) -> f64 {
        let mut d: f64 = 0.0;
        for i in 0..4 {
            for j in 0..4 {
                d = d.max((self.m[i][j] - other.m[i][j]).abs());
            }
        }
        d
    }

    /// An attenuator σ·Id (theory §7): non-polarizing, tagged [`MuellerKind::Scalar`].
    pub const fn attenuator(sigma: f64) -> Self {
        Mueller {
            m: scalar_rows(sigma),
            kind: MuellerKind::Scalar,
        }
    }

    /// An ideal depolarizer diag(σ, 0, 0, 0) (theory §7; Lambertian surfaces), tagged
    /// [`MuellerKind::Depolarizer`].
    pub const fn depolarizer(sigma: f64) -> Self {
        Mueller {
            m: depolarizer_rows(sigma),
            kind: MuellerKind::Depolarizer,
        }
    }

    /// An ideal linear polarizer transmitting linear polarization at `angle` (theory §7,
    /// corrected form), with c = cos 2φ, s = sin 2φ:
    /// ½`[[1,c,s,0],[c,c²,cs,0],[s,cs,s²,0],[0,0,0,0]]`.
    pub fn linear_polarizer(angle: f64) -> Self {
        let (s, c) = crate::angle::sin_cos(2.0 * angle);
        Mueller::from_rows([
            [0.5, 0.5 * c, 0.5 * s, 0.0],
            [0.5 * c, 0.5 * c * c, 0.5 * c * s, 0.0],
            [0.5 * s, 0.5 * c * s, 0.5 * s * s, 0.0],
            [0.0, 0.0, 0.0, 0.0],
        ])
    }

    /// A linear diattenuator with intensity transmittances `t_x` along the frame's x axis
    /// and `t_y` along y, both in [0, 1] for a passive element:
    /// `[[a,b,0,0],[b,a,0,0],[0,0,c,0],[0,0,0,c]]`, a = (tₓ+t_y)/2, b = (tₓ−t_y)/2,
    /// c = √(tₓ t_y). Errors when a transmittance is negative or not finite.
    pub fn diattenuator(t_x: f64, t_y: f64) -> Result<Self> {
        for (name, t) in [("t_x", t_x), ("t_y", t_y)] {
            if !(t.is_finite() && t >= 0.0) {
                return Err(PolarError::BadParameter {
                    name,
                    value: t,
                    rule: "intensity transmittance must be finite and >= 0",
                });
            }
        }
        Ok(Mueller::from_sp(t_x, t_y, 0.0))
    }

    /// A linear retarder with its fast axis at `angle` and retardance `phase` (the slow
    /// axis is delayed by `phase`; Goldstein, Polarized Light 3rd ed., eq. 6.43, as in
    /// Mitsuba 3). With the fast axis along x:
    /// `[[1,0,0,0],[0,1,0,0],[0,0,cos δ,sin δ],[0,0,−sin δ,cos δ]]`.
    pub fn linear_retarder(angle: f64, phase: f64) -> Self {
        let (s, c) = crate::angle::sin_cos(phase);
        let m = Mueller::from_rows([
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, c, s],
            [0.0, 0.0, -s, c],
        ]);
        Mueller::rotated_element(angle, &m)
    }

    /// A quarter-wave plate with its fast axis at `angle` (retardance π/2).
    pub fn quarter_wave(angle: f64) -> Self {
        Mueller::linear_retarder(angle, std::f64::consts::FRAC_PI_2)
    }

    /// A half-wave plate with its fast axis at `angle` (retardance π).
    pub fn half_wave(angle: f64) -> Self {
        Mueller::linear_retarder(angle, std::f64::consts::PI)
    }

    /// The frame rotation M_rot(θ) (theory §7, corrected): re-expresses a Stokes vector in
    /// the frame whose x axis is the old one turned by θ towards y:
    /// `[[1,0,0,0],[0,cos 2θ,sin 2θ,0],[0,−sin 2θ,cos 2θ,0],[0,0,0,1]]`.
    /// (Mitsuba 3's `rotator(θ)`: horizontal light (1,1,0,0) reads (1,0,−1,0) after
    /// `rotator(π/4)`.)
    pub fn rotator(angle: f64) -> Self {
        let (s, c) = crate::angle::sin_cos(2.0 * angle);
        Mueller {
            m: [
                [1.0, 0.0, 0.0, 0.0],
                [0.0, c, s, 0.0],
                [0.0, -s, c, 0.0],
                [0.0, 0.0, 0.0, 1.0],
            ],
            kind: if s == 0.0 && c == 1.0 {
                MuellerKind::Scalar
            } else {
                MuellerKind::General
            },
        }
    }

    /// An element `m` (given in its own frame) turned by `angle` about the beam:
    /// M_rot(−θ) · m · M_rot(θ).
    pub fn rotated_element(angle: f64, m: &Mueller) -> Self {
        if m.is_non_polarizing() || m.kind == MuellerKind::Depolarizer {
            return *m;
        }
        Mueller::rotator(-angle) * *m * Mueller::rotator(angle)
    }

    /// The Mueller matrix of a Jones matrix J: mᵢⱼ = ½ tr(σᵢ J σⱼ J†) with the Pauli
    /// basis matching the Stokes conventions (σ₀ = I, σ₁ = diag(1,−1),
    /// σ₂ = `[[0,1],[1,0]]`, σ₃ = `[[0,i],[−i,0]]`).
    pub fn from_jones(j: JonesMatrix) -> Self {
        let sigma = pauli();
        let jh = adjoint(j);
        let mut m = [[0.0; 4]; 4];
        for (i, si) in sigma.iter().enumerate() {
            for (k, sk) in sigma.iter().enumerate() {
                let prod = mul2(mul2(mul2(*si, j), *sk), jh);
                m[i][k] = 0.5 * (prod[0][0] + prod[1][1]).re;
            }
        }
        Mueller::from_rows(m)
    }

    /// The s/p form shared by diattenuators and Fresnel interfaces: intensity factors
    /// `f_s` (frame x) and `f_p` (frame y) and phase difference `delta` = φₛ − φₚ of the
    /// amplitudes: `[[a,b,0,0],[b,a,0,0],[0,0,C,−D],[0,0,D,C]]` with a = (fₛ+fₚ)/2,
    /// b = (fₛ−fₚ)/2, C = √(fₛfₚ) cos Δ, D = √(fₛfₚ) sin Δ. This is `from_jones` of
    /// diag(√fₛ e^{iφₛ}, √fₚ e^{iφₚ}).
    pub fn from_sp(f_s: f64, f_p: f64, delta: f64) -> Self {
        let g = (f_s * f_p).max(0.0).sqrt();
        Mueller::from_sp_cross(f_s, f_p, Complex64::from_polar(g, delta))
    }

    /// [`Mueller::from_sp`] with the coherent term given as the complex number
    /// `cross` = √(fₛfₚ) e^{iΔ} (for Fresnel: rₛ rₚ*), which avoids computing phases.
    pub fn from_sp_cross(f_s: f64, f_p: f64, cross: Complex64) -> Self {
        let a = 0.5 * (f_s + f_p);
        let b = 0.5 * (f_s - f_p);
        let (c, d) = (cross.re, cross.im);
        Mueller::from_rows([
            [a, b, 0.0, 0.0],
            [b, a, 0.0, 0.0],
            [0.0, 0.0, c, -d],
            [0.0, 0.0, d, c],
        ])
    }

    /// Checks that every element is finite.
    pub fn check_finite(&self) -> Result<Self> {
        for row in &self.m {
            for &v in row {
                check_finite("Mueller element", v)?;
            }
        }
        Ok(*self)
    }

    /// Determinant (by cofactor expansion of the 4×4).
    pub fn determinant(&self) -> f64 {
        nalgebra::Matrix4::from(*self).determinant()
    }

    /// The inverse, or `None` when the matrix is singular.
    pub fn try_inverse(&self) -> Option<Mueller> {
        let inv = nalgebra::Matrix4::from(*self).try_inverse()?;
        Some(Mueller::from(inv))
    }
}

fn pauli() -> [JonesMatrix; 4] {
    let o = Complex64::new(0.0, 0.0);
    let one = Complex64::new(1.0, 0.0);
    let i = Complex64::new(0.0, 1.0);
    [
        [[one, o], [o, one]],
        [[one, o], [o, -one]],
        [[o, one], [one, o]],
        [[o, i], [-i, o]],
    ]
}

fn mul2(a: JonesMatrix, b: JonesMatrix) -> JonesMatrix {
    [
        [
            a[0][0] * b[0][0] + a[0][1] * b[1][0],
            a[0][0] * b[0][1] + a[0][1] * b[1][1],
        ],
        [
            a[1][0] * b[0][0] + a[1][1] * b[1][0],
            a[1][0] * b[0][1] + a[1][1] * b[1][1],
        ],
    ]
}

fn adjoint(a: JonesMatrix) -> JonesMatrix {
    [
        [a[0][0].conj(), a[1][0].conj()],
        [a[0][1].conj(), a[1][1].conj()],
    ]
}

fn mul_general(a: &[[f64; 4]; 4], b: &[[f64; 4]; 4]) -> [[f64; 4]; 4] {
    let mut r = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            r[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j] + a[i][3] * b[3][j];
        }
    }
    r
}

fn scale_rows(a: &[[f64; 4]; 4], k: f64) -> [[f64; 4]; 4] {
    let mut r = *a;
    for row in &mut r {
        for v in row {
            *v *= k;
        }
    }
    r
}

impl Mul for Mueller {
    type Output = Mueller;
    /// The product `self · rhs` (apply `rhs` first). Scalar and depolarizer factors take
    /// short paths.
    fn mul(self, rhs: Mueller) -> Mueller {
        use MuellerKind::*;
        match (self.kind, rhs.kind) {
            (Scalar, Scalar) => Mueller::attenuator(self.m[0][0] * rhs.m[0][0]),
            (Scalar, Depolarizer) | (Depolarizer, Scalar) | (Depolarizer, Depolarizer) => {
                Mueller::depolarizer(self.m[0][0] * rhs.m[0][0])
            }
            (Scalar, General) => Mueller {
                m: scale_rows(&rhs.m, self.m[0][0]),
                kind: General,
            },
            (General, Scalar) => Mueller {
                m: scale_rows(&self.m, rhs.m[0][0]),
                kind: General,
            },
            (Depolarizer, General) => {
                let s = self.m[0][0];
                let mut m = [[0.0; 4]; 4];
                for (j, v) in m[0].iter_mut().enumerate() {
                    *v = s * rhs.m[0][j];
                }
                Mueller::from_rows(m)
            }
            (General, Depolarizer) => {
                let s = rhs.m[0][0];
                let mut m = [[0.0; 4]; 4];
                for (i, row) in m.iter_mut().enumerate() {
                    row[0] = self.m[i][0] * s;
                }
                Mueller::from_rows(m)
            }
            (General, General) => Mueller {
                m: mul_general(&self.m, &rhs.m),
                kind: General,
            },
        }
    }
}

impl Mul<Stokes> for Mueller {
    type Output = Stokes;
    /// `M · s`. Scalar matrices scale, depolarizers keep only s₀.
    #[inline]
    fn mul(self, s: Stokes) -> Stokes {
        match self.kind {
            MuellerKind::Scalar => s * self.m[0][0],
            MuellerKind::Depolarizer => Stokes::unpolarized(self.m[0][0] * s.s0),
            MuellerKind::General => {
                let m = &self.m;
                let v = [s.s0, s.s1, s.s2, s.s3];
                let row =
                    |i: usize| m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2] + m[i][3] * v[3];
                Stokes::new(row(0), row(1), row(2), row(3))
            }
        }
    }
}

impl Mul<f64> for Mueller {
    type Output = Mueller;
    fn mul(self, k: f64) -> Mueller {
        Mueller {
            m: scale_rows(&self.m, k),
            kind: self.kind,
        }
    }
}

impl Add for Mueller {
    type Output = Mueller;
    /// Sum of two matrices (incoherent mixture of two paths in the same frames).
    fn add(self, o: Mueller) -> Mueller {
        let mut m = self.m;
        for (i, row) in m.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v += o.m[i][j];
            }
        }
        let kind = if self.kind == o.kind {
            self.kind
        } else {
            classify(&m)
        };
        Mueller { m, kind }
    }
}

impl From<Mueller> for nalgebra::Matrix4<f64> {
    fn from(m: Mueller) -> Self {
        let r = m.m;
        nalgebra::Matrix4::from_fn(|i, j| r[i][j])
    }
}

impl From<nalgebra::Matrix4<f64>> for Mueller {
    fn from(m: nalgebra::Matrix4<f64>) -> Self {
        let mut r = [[0.0; 4]; 4];
        for (i, row) in r.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = m[(i, j)];
            }
        }
        Mueller::from_rows(r)
    }
}
