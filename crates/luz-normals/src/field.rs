//! The blob expansion of a source's voxels, evaluated anywhere: value, gradient and
//! Hessian of `v(x) = Σ_j c_j b(|x − p_j|)` with one blob on every voxel centre p_j and c_j
//! the normalised voxel value (theory §4, GMAN's expansion).
//!
//! [`crate::Gman`] evaluates this expansion only at voxel corners, where it is a fixed
//! kernel. A vertex moved off its corner ([`crate::SubVoxel`]) needs it at any point, so
//! here the sum runs over the voxels inside the blob's support around the point, with the
//! radial factors read from a table in the squared distance t = r²:
//!
//! * value `b(t)`;
//! * gradient `g(t) · o` with `g = (∂b/∂r)/r` and `o = x − p_j`;
//! * Hessian `g(t) · I + 2 g′(t) · o oᵀ` (the derivative of `g(t) o` with `dt/do = 2o`).
//!
//! The table holds b, g and g′ at 4,096 nodes over [0, a²] and interpolates linearly; its
//! largest error is measured when it is built ([`BlobField::table_error`]). Value and
//! gradient read a single-precision copy of b and g (32 KiB, so it stays in the first-level
//! cache; relative error below 10⁻⁶), summed in double precision.

use crate::error::NormalsError;
use crate::source::{Field, Source};
use glam::{DMat3, DVec3};
use luz_blob::Blob;

/// Number of table intervals over t = r² ∈ [0, a²].
const INTERVALS: usize = 4096;

/// The value, gradient and (when asked for) Hessian of a field at one point, in voxel
/// coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// v(x).
    pub value: f64,
    /// ∇v(x).
    pub gradient: DVec3,
    /// The Hessian of v at x (zero unless it was asked for).
    pub hessian: DMat3,
}

/// GMAN's blob expansion of a [`Source`], evaluated at any point (module docs).
#[derive(Debug, Clone)]
pub struct BlobField<'a> {
    field: Field<'a>,
    dims: [usize; 3],
    blob: Blob,
    a2: f64,
    inv_h: f64,
    /// Per node: b, g, g′.
    table: Vec<[f64; 3]>,
    /// Per node: b and g in single precision, for the value-and-gradient sums (a table
    /// that fits the first-level cache).
    narrow: Vec<[f32; 2]>,
    table_error: f64,
}

impl<'a> BlobField<'a> {
    /// The expansion of `source`'s normalised values ([`Source::field`]) with `blob`.
    /// Fails if the blob is wider than 64 voxels.
    pub fn new(source: &Source<'a>, blob: Blob) -> Result<Self, NormalsError> {
        crate::kernel::check_blob_radius(&blob)?;
        let a2 = blob.a() * blob.a();
        let h = a2 / INTERVALS as f64;
        let node = |t: f64| {
            [
                blob.value_r2(t),
                blob.derivative_over_r(t),
                g_slope(&blob, t),
            ]
        };
        let table: Vec<[f64; 3]> = (0..=INTERVALS).map(|i| node(i as f64 * h)).collect();
        let narrow = table.iter().map(|n| [n[0] as f32, n[1] as f32]).collect();
        let mut field = BlobField {
            field: source.field(),
            dims: source.dims(),
            blob,
            a2,
            inv_h: 1.0 / h,
            table,
            narrow,
            table_error: 0.0,
        };
        field.table_error = (0..INTERVALS)
            .map(|i| {
                let t = (i as f64 + 0.5) * h;
                let (b, g, _) = field.radial(t);
                (b - blob.value_r2(t))
                    .abs()
                    .max((g - blob.derivative_over_r(t)).abs() * blob.a())
            })
            .fold(0.0, f64::max);
        Ok(field)
    }

    /// The blob.
    pub fn blob(&self) -> &Blob {
        &self.blob
    }

    /// The largest error of the tabulated b and of a·g against the exact blob, at the
    /// middle of every table interval.
    pub fn table_error(&self) -> f64 {
        self.table_error
    }

    /// What a constant field of 1 expands to: ∫ b over space (theory §2), the value the
    /// expansion of the indicator takes deep inside the object, up to the lattice ripple.
    pub fn unit_level(&self) -> f64 {
        self.blob.integral()
    }

    /// The per-axis second moment of the blob, `σ² = ∫ r² b / (3 ∫ b)`: how far it spreads
    /// a step, the factor of the curvature shift of its level sets.
    pub fn spread(&self) -> f64 {
        spread(&self.blob)
    }

    /// `(b, g)` at squared distance `t` from the single-precision table (linear; zero
    /// past a²).
    #[inline(always)]
    fn radial_narrow(&self, t: f64) -> (f64, f64) {
        if t >= self.a2 {
            return (0.0, 0.0);
        }
        let s = t * self.inv_h;
        let i = s as usize;
        let f = (s - i as f64) as f32;
        let (p, q) = (self.narrow[i], self.narrow[i + 1]);
        (
            f64::from(p[0] + f * (q[0] - p[0])),
            f64::from(p[1] + f * (q[1] - p[1])),
        )
    }

    /// `(b, g, g′)` at squared distance `t` (linear in the table; zero past a²).
    #[inline(always)]
    fn radial(&self, t: f64) -> (f64, f64, f64) {
        if t >= self.a2 {
            return (0.0, 0.0, 0.0);
        }
        let s = t * self.inv_h;
        let i = s as usize;
        let f = s - i as f64;
        let (p, q) = (self.table[i], self.table[i + 1]);
        (
            p[0] + f * (q[0] - p[0]),
            p[1] + f * (q[1] - p[1]),
            p[2] + f * (q[2] - p[2]),
        )
    }

    /// Value and gradient at `x` (voxel coordinates).
    pub fn value_gradient(&self, x: DVec3) -> Sample {
        self.sum::<false>(x)
    }

    /// Value, gradient and Hessian at `x` (voxel coordinates).
    pub fn value_gradient_hessian(&self, x: DVec3) -> Sample {
        self.sum::<true>(x)
    }

    /// The sum over the voxels within the blob's support around `x`; voxels outside the
    /// volume are background (normalised value 0).
    fn sum<const HESSIAN: bool>(&self, x: DVec3) -> Sample {
        let a = self.blob.a();
        let [nx, ny, nz] = self.dims.map(|n| n as i64);
        let span = |c: f64, n: i64, half: f64| -> (i64, i64) {
            (
                ((c - half).ceil() as i64).max(0),
                ((c + half).floor() as i64).min(n - 1),
            )
        };
        let (z0, z1) = span(x.z, nz, a);
        let (mut v, mut g) = (0.0, DVec3::ZERO);
        let (mut hxx, mut hyy, mut hzz, mut hxy, mut hxz, mut hyz) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        for z in z0..=z1 {
            let oz = x.z - z as f64;
            let rz = self.a2 - oz * oz;
            if rz < 0.0 {
                continue;
            }
            let (y0, y1) = span(x.y, ny, rz.sqrt());
            for y in y0..=y1 {
                let oy = x.y - y as f64;
                let ryz = rz - oy * oy;
                if ryz < 0.0 {
                    continue;
                }
                let (x0, x1) = span(x.x, nx, ryz.sqrt());
                if x0 > x1 {
                    continue;
                }
                let row = (nx * (y + ny * z)) as usize;
                let tyz = oy * oy + oz * oz;
                // Row sums: Σc·b, Σc·g, Σc·g·ox, and for the Hessian Σc·g′·(1, ox, ox²).
                let (mut sb, mut sg, mut sgx) = (0.0, 0.0, 0.0);
                let (mut sp, mut spx, mut spxx) = (0.0, 0.0, 0.0);
                for i in x0..=x1 {
                    let c = self.coefficient(row + i as usize);
                    if c == 0.0 {
                        continue;
                    }
                    let ox = x.x - i as f64;
                    if HESSIAN {
                        let (b, gr, gp) = self.radial(ox * ox + tyz);
                        sb += c * b;
                        sg += c * gr;
                        sgx += c * gr * ox;
                        let p = c * gp;
                        sp += p;
                        spx += p * ox;
                        spxx += p * ox * ox;
                    } else {
                        let (b, gr) = self.radial_narrow(ox * ox + tyz);
                        sb += c * b;
                        sg += c * gr;
                        sgx += c * gr * ox;
                    }
                }
                v += sb;
                g += DVec3::new(sgx, sg * oy, sg * oz);
                if HESSIAN {
                    // H = Σ c (g I + 2 g′ o oᵀ).
                    hxx += sg + 2.0 * spxx;
                    hyy += sg + 2.0 * sp * oy * oy;
                    hzz += sg + 2.0 * sp * oz * oz;
                    hxy += 2.0 * spx * oy;
                    hxz += 2.0 * spx * oz;
                    hyz += 2.0 * sp * oy * oz;
                }
            }
        }
        let hessian = if HESSIAN {
            DMat3::from_cols(
                DVec3::new(hxx, hxy, hxz),
                DVec3::new(hxy, hyy, hyz),
                DVec3::new(hxz, hyz, hzz),
            )
        } else {
            DMat3::ZERO
        };
        Sample {
            value: v,
            gradient: g,
            hessian,
        }
    }

    /// The normalised value of the voxel at linear index `i` (inside the volume).
    #[inline(always)]
    fn coefficient(&self, i: usize) -> f64 {
        match self.field {
            Field::Binary(data) => f64::from(u8::from(data[i])),
            Field::Gray { data, lo, scale } => f64::from((data[i] - lo) * scale),
        }
    }
}

/// `g′(t)`, the derivative of `g = (∂b/∂r)/r` in t = r², by a central difference of the
/// exact g (one-sided at the ends of [0, a²]).
pub(crate) fn g_slope(blob: &Blob, t: f64) -> f64 {
    let a2 = blob.a() * blob.a();
    let e = 1e-6 * a2;
    let (lo, hi) = ((t - e).max(0.0), (t + e).min(a2));
    (blob.derivative_over_r(hi) - blob.derivative_over_r(lo)) / (hi - lo)
}

/// The per-axis second moment `σ² = ∫ r² b / (3 ∫ b)` of `blob` (theory §4.6): how far
/// it spreads a step.
pub fn spread(blob: &Blob) -> f64 {
    let n = 2048;
    let a = blob.a();
    let (mut m0, mut m2) = (0.0, 0.0);
    for i in 0..n {
        let r = (i as f64 + 0.5) * a / n as f64;
        let b = blob.value(r) * r * r;
        m0 += b;
        m2 += b * r * r;
    }
    m2 / (3.0 * m0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use luz_blob::{BlobExpansion, Lattice};
    use luz_surface::{BinaryVolume, Volume};
    use ndarray::Array3;

    fn small_volume() -> BinaryVolume {
        let data = Array3::from_shape_fn((9, 10, 11), |(z, y, x)| {
            let (dx, dy, dz) = (x as f64 - 5.2, y as f64 - 4.6, z as f64 - 4.1);
            dx * dx + 0.8 * dy * dy + 1.3 * dz * dz < 10.0
        });
        Volume::new(data).unwrap()
    }

    #[test]
    fn the_field_is_the_blob_expansion_with_its_derivatives() {
        let volume = small_volume();
        let source = Source::binary(&volume);
        let blob = Blob::new(2, 10.0, 3.1).unwrap();
        let field = BlobField::new(&source, blob).unwrap();
        assert!(field.table_error() < 1e-6, "{}", field.table_error());
        let [nx, ny, nz] = volume.dims();
        let mut coefficients = Vec::new();
        for z in 0..nz {
            for y in 0..ny {
                for x in 0..nx {
                    if volume.is_object(x as i64, y as i64, z as i64) {
                        coefficients.push((glam::IVec3::new(x as i32, y as i32, z as i32), 1.0));
                    }
                }
            }
        }
        let expansion =
            BlobExpansion::new(Lattice::cubic(1.0).unwrap(), blob, coefficients).unwrap();
        for x in [
            DVec3::new(5.3, 4.1, 3.7),
            DVec3::new(1.5, 2.25, 7.9),
            DVec3::new(8.9, 0.2, 4.0),
        ] {
            let s = field.value_gradient_hessian(x);
            let (v, g) = expansion.value_and_gradient(x);
            assert!((s.value - v).abs() < 1e-5, "{} {}", s.value, v);
            assert!((s.gradient - g).length() < 1e-5, "{} {}", s.gradient, g);
            // The Hessian against central differences of the exact gradient.
            let e = 1e-4;
            for (axis, column) in [DVec3::X, DVec3::Y, DVec3::Z].into_iter().enumerate() {
                let d = (expansion.gradient(x + e * column) - expansion.gradient(x - e * column))
                    / (2.0 * e);
                assert!(
                    (s.hessian.col(axis) - d).length() < 1e-4,
                    "{axis}: {} {}",
                    s.hessian.col(axis),
                    d
                );
            }
        }
    }

    #[test]
    fn a_constant_field_expands_to_the_blob_integral() {
        let volume = Volume::new(Array3::from_elem((24, 24, 24), true)).unwrap();
        let source = Source::binary(&volume);
        let field = BlobField::new(&source, Blob::new(2, 30.2523, 4.9416).unwrap()).unwrap();
        let s = field.value_gradient(DVec3::new(11.3, 12.1, 11.7));
        // The value sum reads the single-precision table: a few parts in 10⁷ per term.
        let relative = s.value / field.unit_level() - 1.0;
        assert!(relative.abs() < 1e-5, "{relative}");
        assert!(
            s.gradient.length() < 1e-5 * field.unit_level(),
            "{}",
            s.gradient
        );
        let spread = field.spread();
        assert!((0.6..0.8).contains(&spread), "{spread}");
    }
}
