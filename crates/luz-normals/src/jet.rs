//! The 2-jet of a blob expansion at voxel corners: value, gradient and Hessian of
//! `v(x) = Σ_j c_j b(|x − p_j|)` at every vertex of a tracked surface, as one fixed kernel
//! (theory §4.6).
//!
//! A vertex sits at the same half-integer offsets from every voxel centre (as for
//! [`crate::VertexKernel`]), so the value, the three gradient components and the six
//! Hessian entries are each a fixed weight per voxel offset. With o = d + ½ the offset of
//! voxel k + d from corner k and t = |o|², the weights are
//!
//! * value `b(t)` and Hessian `g(t) I + 2 g′(t) o oᵀ` — even under o → −o;
//! * gradient `−g(t) o` — odd,
//!
//! with g = (∂b/∂r)/r, for the voxels where the blob is above [`TAIL`] of its peak (the
//! blob's outer tail adds nothing a double-precision placement would notice). Voxel k + d
//! and its mirror k − 1 − d share one entry: the even
//! weights multiply the sum of their values, the odd weights the difference. Inside the
//! volume the ten sums run sixteen pairs at a time (crate::lanes: AVX-512, AVX2 or scalar,
//! bit-identical); within the blob's reach of the border a scalar double-precision loop
//! reads the voxels outside as background.

use crate::error::NormalsError;
use crate::field::g_slope;
use crate::kernel::{Row, check_blob_radius};
use crate::lanes::{LaneKernel, LaneValue, Runs};
use crate::simd::SimdLevel;
use crate::source::Field;
use glam::{DMat3, DVec3};
use luz_blob::Blob;
use luz_surface::QuadMesh;
use rayon::prelude::*;

/// The value, gradient and Hessian of a field at a point (voxel coordinates).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Jet {
    /// v.
    pub value: f64,
    /// ∇v.
    pub gradient: DVec3,
    /// The Hessian of v.
    pub hessian: DMat3,
}

/// Slots of one pair's weights: value, hxx, hyy, hzz, hxy, hxz, hyz, (unused) — even —
/// then gx, gy, gz, (unused) — odd.
type Weights = [f64; 12];

/// The fixed 2-jet kernel of a blob at voxel corners (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct JetKernel {
    reach: i32,
    rows: Vec<Row>,
    weights: Vec<Weights>,
    /// Σ of the even weights over all pairs (what a constant field gives, halved).
    even_sum: Weights,
    /// The same weights in sixteen-lane groups (crate::lanes): value, the six Hessian
    /// entries (even), the gradient (odd).
    lanes: LaneKernel<10, 7>,
}

/// What [`JetKernel::jet_at`] reads: the field `(data[i] − lo) · scale` of a volume of
/// `dims` voxels, the rows' runs in it, and the vector level to sum on.
struct Input<'a, T> {
    level: SimdLevel,
    data: &'a [T],
    lo: f32,
    scale: f64,
    dims: [usize; 3],
    runs: &'a Runs,
}

impl<T> Clone for Input<'_, T> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<T> Copy for Input<'_, T> {}

/// Slots of [`Weights`] in the order of the lane kernel's ten outputs.
const LANE_SLOTS: [usize; 10] = [0, 1, 2, 3, 4, 5, 6, 8, 9, 10];

impl JetKernel {
    /// The kernel of `blob` (radius at most 64 voxels).
    pub fn new(blob: &Blob) -> Result<Self, NormalsError> {
        check_blob_radius(blob)?;
        let reach = ((blob.a() + 0.5).floor() as i32).max(1);
        let slope = |t: f64| g_slope(blob, t);
        let cut = tail_start(blob);
        let mut rows = Vec::new();
        let mut weights = Vec::new();
        let mut even_sum = [0.0; 12];
        for dz in 0..reach {
            for dy in -reach..reach {
                let start = weights.len();
                let mut x0 = None;
                for dx in -reach..reach {
                    let o = DVec3::new(f64::from(dx), f64::from(dy), f64::from(dz)) + 0.5;
                    let t = o.length_squared();
                    if t >= cut {
                        if x0.is_some() {
                            break;
                        }
                        continue;
                    }
                    x0.get_or_insert(dx);
                    let (b, g, gp) = (blob.value_r2(t), blob.derivative_over_r(t), slope(t));
                    let h = |i: f64, j: f64, diagonal: bool| {
                        2.0 * gp * i * j + if diagonal { g } else { 0.0 }
                    };
                    let w: Weights = [
                        b,
                        h(o.x, o.x, true),
                        h(o.y, o.y, true),
                        h(o.z, o.z, true),
                        h(o.x, o.y, false),
                        h(o.x, o.z, false),
                        h(o.y, o.z, false),
                        0.0,
                        -g * o.x,
                        -g * o.y,
                        -g * o.z,
                        0.0,
                    ];
                    for (s, v) in even_sum.iter_mut().zip(&w).take(8) {
                        *s += v;
                    }
                    weights.push(w);
                }
                if let Some(x0) = x0 {
                    rows.push(Row {
                        dy,
                        dz,
                        x0,
                        len: weights.len() - start,
                        start,
                    });
                }
            }
        }
        let lanes = LaneKernel::new(&rows, |j| LANE_SLOTS.map(|s| weights[j][s]));
        Ok(JetKernel {
            reach,
            rows,
            weights,
            even_sum,
            lanes,
        })
    }

    /// Reach R: the kernel reads voxels `k + d`, `d ∈ [−R, R−1]³`, around corner `k`.
    pub fn reach(&self) -> i32 {
        self.reach
    }

    /// Number of stored pairs.
    pub fn pairs(&self) -> usize {
        self.weights.len()
    }

    /// The jet of the normalised field at every vertex corner of `mesh` (voxel
    /// coordinates), in parallel; voxels outside the volume are background. The sums run
    /// sixteen pairs at a time on the widest vector unit of the CPU ([`SimdLevel`]), with
    /// bit-identical results on every level.
    pub fn jets(&self, field: Field<'_>, dims: [usize; 3], mesh: &QuadMesh) -> Vec<Jet> {
        self.jets_at(field, dims, &mesh.corners)
    }

    /// [`Self::jets`] at the given corners (each in `0..=dims` on every axis).
    pub fn jets_at(&self, field: Field<'_>, dims: [usize; 3], corners: &[[i32; 3]]) -> Vec<Jet> {
        self.jets_with(SimdLevel::current(), field, dims, corners)
    }

    /// [`Self::jets_at`] on the given vector level (at most [`SimdLevel::detected`]; a
    /// wider one runs as the detected one).
    pub fn jets_with(
        &self,
        level: SimdLevel,
        field: Field<'_>,
        dims: [usize; 3],
        corners: &[[i32; 3]],
    ) -> Vec<Jet> {
        let level = level.min(SimdLevel::detected());
        // Corners in (z, y) order, so that the voxel rows neighbouring corners read stay in
        // the cache; tracking order jumps across the volume.
        let order = slab_order(corners, dims);
        let sorted: Vec<[i32; 3]> = order.iter().map(|&i| corners[i as usize]).collect();
        let (sy, sz) = (dims[0] as isize, (dims[0] * dims[1]) as isize);
        let runs = self.lanes.runs(
            self.rows
                .iter()
                .map(|r| r.x0 as isize + sy * r.dy as isize + sz * r.dz as isize)
                .collect(),
        );
        let chunks: Vec<Vec<Jet>> = sorted
            .par_chunks(256)
            .map(|corners| match field {
                Field::Binary(data) => {
                    // SAFETY: `bool` has the size and alignment of `u8` and is always 0 or 1.
                    let bytes = unsafe {
                        std::slice::from_raw_parts(data.as_ptr().cast::<u8>(), data.len())
                    };
                    let input = Input {
                        level,
                        data: bytes,
                        lo: 0.0,
                        scale: 1.0,
                        dims,
                        runs: &runs,
                    };
                    corners.iter().map(|&k| self.jet_at(&input, k)).collect()
                }
                Field::Gray { data, lo, scale } => {
                    let input = Input {
                        level,
                        data,
                        lo,
                        scale: f64::from(scale),
                        dims,
                        runs: &runs,
                    };
                    corners.iter().map(|&k| self.jet_at(&input, k)).collect()
                }
            })
            .collect();
        let mut jets = vec![
            Jet {
                value: 0.0,
                gradient: DVec3::ZERO,
                hessian: DMat3::ZERO,
            };
            order.len()
        ];
        for (&i, jet) in order.iter().zip(chunks.into_iter().flatten()) {
            jets[i as usize] = jet;
        }
        jets
    }

    /// The jet at corner `k` of the field `(data[i] − lo) · scale` (background `lo`).
    fn jet_at<T: LaneValue>(&self, input: &Input<'_, T>, k: [i32; 3]) -> Jet
    where
        f64: From<T>,
    {
        let Input {
            level,
            data,
            lo,
            scale,
            dims,
            runs,
        } = *input;
        let r = i64::from(self.reach);
        let inside = (0..3).all(|a| i64::from(k[a]) >= r && i64::from(k[a]) + r <= dims[a] as i64);
        // Ten sums of the background-free field: value, Hessian (even), gradient (odd).
        let sums: [f64; 10] = if inside {
            let (sy, sz) = (dims[0] as isize, (dims[0] * dims[1]) as isize);
            let lin = |x: i32, y: i32, z: i32| x as isize + sy * y as isize + sz * z as isize;
            let plus = lin(k[0], k[1], k[2]);
            let minus = lin(k[0] - 1, k[1] - 1, k[2] - 1);
            self.lanes.sums(level, data, lo, plus, minus, runs)
        } else {
            let lo = <f64 as From<f32>>::from(lo);
            let acc = self.sum_border(data, lo, dims, k);
            LANE_SLOTS.map(|s| {
                if s < 8 {
                    acc[s] - 2.0 * lo * self.even_sum[s]
                } else {
                    acc[s]
                }
            })
        };
        let [v, hxx, hyy, hzz, hxy, hxz, hyz, gx, gy, gz] = sums.map(|x| scale * x);
        Jet {
            value: v,
            gradient: DVec3::new(gx, gy, gz),
            hessian: DMat3::from_cols(
                DVec3::new(hxx, hxy, hxz),
                DVec3::new(hxy, hyy, hyz),
                DVec3::new(hxz, hyz, hzz),
            ),
        }
    }

    /// The raw pair sums near the border: voxels outside the volume read as `lo`.
    #[inline(never)]
    fn sum_border<T: Copy>(&self, data: &[T], lo: f64, dims: [usize; 3], k: [i32; 3]) -> Weights
    where
        f64: From<T>,
    {
        let n = dims.map(|d| d as i64);
        let value = |x: i64, y: i64, z: i64| {
            if x < 0 || y < 0 || z < 0 || x >= n[0] || y >= n[1] || z >= n[2] {
                lo
            } else {
                f64::from(data[(x + n[0] * (y + n[1] * z)) as usize])
            }
        };
        let k = k.map(i64::from);
        let mut acc = [0.0; 12];
        for row in &self.rows {
            for (t, w) in self.weights[row.start..row.start + row.len]
                .iter()
                .enumerate()
            {
                let d = [
                    i64::from(row.x0) + t as i64,
                    i64::from(row.dy),
                    i64::from(row.dz),
                ];
                let fp = value(k[0] + d[0], k[1] + d[1], k[2] + d[2]);
                let fm = value(k[0] - 1 - d[0], k[1] - 1 - d[1], k[2] - 1 - d[2]);
                accumulate(&mut acc, w, fp + fm, fp - fm);
            }
        }
        acc
    }
}

/// The indices of `corners` ordered by (z, y): two stable counting sorts, by y and then
/// by z, over corner coordinates in `0..=dims`.
pub(crate) fn slab_order(corners: &[[i32; 3]], dims: [usize; 3]) -> Vec<u32> {
    let by = |order: &[u32], axis: usize| -> Vec<u32> {
        let n = dims[axis] + 1;
        let key = |i: u32| (corners[i as usize][axis].max(0) as usize).min(n - 1);
        let mut start = vec![0usize; n + 1];
        for &i in order {
            start[key(i) + 1] += 1;
        }
        for z in 0..n {
            start[z + 1] += start[z];
        }
        let mut out = vec![0u32; order.len()];
        for &i in order {
            let k = key(i);
            out[start[k]] = i;
            start[k] += 1;
        }
        out
    };
    let identity: Vec<u32> = (0..corners.len() as u32).collect();
    by(&by(&identity, 1), 2)
}

/// Weights below this share of the blob's peak are left out of the kernel.
pub const TAIL: f64 = 1e-7;

/// The squared radius from which the blob and its first two t-derivatives stay below
/// [`TAIL`] (b, a·g and a²·g′, against b(0) = 1) out to its support a: the kernel keeps the
/// voxels nearer than that. For GMAN-like tapers (α ≈ 30–40) this drops the outer 16 % of
/// the radius, 40 % of the voxels, and changes the sums by about 10⁻⁵ of their size.
fn tail_start(blob: &Blob) -> f64 {
    let (a, a2) = (blob.a(), blob.a() * blob.a());
    let steps = 4096;
    let mut cut = a2;
    for i in (0..=steps).rev() {
        let t = a2 * i as f64 / steps as f64;
        let big = blob
            .value_r2(t)
            .abs()
            .max(a * blob.derivative_over_r(t).abs())
            .max(a2 * g_slope(blob, t).abs());
        if big > TAIL {
            break;
        }
        cut = t;
    }
    cut
}

/// `acc += w · (sum, …, sum, difference, …)`: even slots by the pair's sum, odd slots by
/// its difference.
#[inline(always)]
fn accumulate(acc: &mut Weights, w: &Weights, sum: f64, difference: f64) {
    for s in 0..8 {
        acc[s] += w[s] * sum;
    }
    for s in 8..12 {
        acc[s] += w[s] * difference;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::BlobField;
    use crate::source::Source;
    use luz_surface::{Connectivity, Volume, track};
    use ndarray::Array3;

    #[test]
    fn corner_jets_are_the_expansion_and_its_derivatives() {
        let data = Array3::from_shape_fn((14, 15, 16), |(z, y, x)| {
            let (dx, dy, dz) = (x as f64 - 7.2, y as f64 - 7.6, z as f64 - 6.1);
            dx * dx + 0.8 * dy * dy + 1.3 * dz * dz < 12.0
        });
        let binary = Volume::new(data).unwrap();
        let gray = binary.map(|&b| if b { 7.0f32 } else { 3.0 });
        let mesh = track(&binary, Connectivity::Six).unwrap();
        let blob = Blob::new(2, 10.0, 3.1).unwrap();
        let kernel = JetKernel::new(&blob).unwrap();
        for source in [
            Source::binary(&binary),
            Source::with_gray(&binary, &gray).unwrap(),
        ] {
            let exact = BlobField::new(&source, blob).unwrap();
            let jets = kernel.jets(source.field(), source.dims(), &mesh);
            for (i, j) in jets.iter().enumerate() {
                let s = exact.value_gradient_hessian(mesh.vertex_voxel(i));
                assert!(
                    (j.value - s.value).abs() < 1e-5,
                    "{i}: {} {}",
                    j.value,
                    s.value
                );
                assert!((j.gradient - s.gradient).length() < 1e-5, "{i}");
                for c in 0..3 {
                    assert!((j.hessian.col(c) - s.hessian.col(c)).length() < 1e-4, "{i}");
                }
            }
        }
    }
}
