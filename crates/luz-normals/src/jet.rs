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
//! weights multiply the sum of their values, the odd weights the difference, so every
//! pair costs one load per side and twelve multiply-adds, laid out as three four-wide
//! vectors.

use crate::error::NormalsError;
use crate::field::g_slope;
use crate::kernel::{Row, check_blob_radius};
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
}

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
        Ok(JetKernel {
            reach,
            rows,
            weights,
            even_sum,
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
    /// coordinates), in parallel; voxels outside the volume are background. On x86-64
    /// CPUs with AVX2 and FMA each chunk of corners runs in a copy of the loop compiled for
    /// them (the release build targets baseline x86-64, which has neither).
    pub fn jets(&self, field: Field<'_>, dims: [usize; 3], mesh: &QuadMesh) -> Vec<Jet> {
        self.jets_at(field, dims, &mesh.corners)
    }

    /// [`Self::jets`] at the given corners (each in `0..=dims` on every axis).
    pub fn jets_at(&self, field: Field<'_>, dims: [usize; 3], corners: &[[i32; 3]]) -> Vec<Jet> {
        #[cfg(target_arch = "x86_64")]
        let wide = std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma");
        // Corners in (z, y) order, so that the voxel rows neighbouring corners read stay in
        // the cache; tracking order jumps across the volume.
        let order = slab_order(corners, dims);
        let sorted: Vec<[i32; 3]> = order.iter().map(|&i| corners[i as usize]).collect();
        let chunks: Vec<Vec<Jet>> = sorted
            .par_chunks(256)
            .map(|corners| {
                #[cfg(target_arch = "x86_64")]
                if wide {
                    // SAFETY: the CPU has the features `chunk_avx2` is compiled for.
                    return unsafe { self.chunk_avx2(field, dims, corners) };
                }
                self.chunk::<false>(field, dims, corners)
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

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn chunk_avx2(&self, field: Field<'_>, dims: [usize; 3], corners: &[[i32; 3]]) -> Vec<Jet> {
        self.chunk::<true>(field, dims, corners)
    }

    /// The jets of one chunk of corners.
    #[inline(always)]
    fn chunk<const WIDE: bool>(
        &self,
        field: Field<'_>,
        dims: [usize; 3],
        corners: &[[i32; 3]],
    ) -> Vec<Jet> {
        match field {
            Field::Binary(data) => {
                // SAFETY: `bool` has the size and alignment of `u8` and is always 0 or 1.
                let bytes =
                    unsafe { std::slice::from_raw_parts(data.as_ptr().cast::<u8>(), data.len()) };
                let mut out = Vec::with_capacity(corners.len());
                for &k in corners {
                    out.push(self.jet_at::<u8, WIDE>(bytes, 0.0, 1.0, dims, k));
                }
                out
            }
            Field::Gray { data, lo, scale } => {
                let mut out = Vec::with_capacity(corners.len());
                for &k in corners {
                    out.push(self.jet_at::<f32, WIDE>(
                        data,
                        f64::from(lo),
                        f64::from(scale),
                        dims,
                        k,
                    ));
                }
                out
            }
        }
    }

    /// The jet at corner `k` of the field `(data[i] − lo) · scale` (background `lo`).
    #[inline(always)]
    fn jet_at<T: Copy, const WIDE: bool>(
        &self,
        data: &[T],
        lo: f64,
        scale: f64,
        dims: [usize; 3],
        k: [i32; 3],
    ) -> Jet
    where
        f64: From<T>,
    {
        let r = i64::from(self.reach);
        let inside = (0..3).all(|a| i64::from(k[a]) >= r && i64::from(k[a]) + r <= dims[a] as i64);
        let acc = if inside {
            #[cfg(target_arch = "x86_64")]
            if WIDE {
                // SAFETY: WIDE is set only by `chunk_avx2`, which runs where the CPU has
                // AVX2 and FMA.
                unsafe { self.sum_inside_avx2(data, dims, k) }
            } else {
                self.sum_inside(data, dims, k)
            }
            #[cfg(not(target_arch = "x86_64"))]
            self.sum_inside(data, dims, k)
        } else {
            self.sum_border(data, lo, dims, k)
        };
        // Normalise: even sums carry 2·lo per pair, odd differences none.
        let even = |s: usize| scale * (acc[s] - 2.0 * lo * self.even_sum[s]);
        let odd = |s: usize| scale * acc[s];
        let (hxy, hxz, hyz) = (even(4), even(5), even(6));
        Jet {
            value: even(0),
            gradient: DVec3::new(odd(8), odd(9), odd(10)),
            hessian: DMat3::from_cols(
                DVec3::new(even(1), hxy, hxz),
                DVec3::new(hxy, even(2), hyz),
                DVec3::new(hxz, hyz, even(3)),
            ),
        }
    }

    /// The plus and minus runs of `row` at corner `k`: voxels `k + d` upwards and
    /// `k − 1 − d` downwards (the minus run is returned in memory order, so it is read
    /// reversed). The kernel box must lie inside the volume.
    #[inline(always)]
    fn runs<'d, T>(
        &self,
        data: &'d [T],
        dims: [usize; 3],
        k: [i32; 3],
        row: &Row,
    ) -> (&'d [T], &'d [T]) {
        let (sy, sz) = (dims[0] as isize, (dims[0] * dims[1]) as isize);
        let lin = |x: i32, y: i32, z: i32| x as isize + sy * y as isize + sz * z as isize;
        let off = lin(row.x0, row.dy, row.dz);
        let p0 = (lin(k[0], k[1], k[2]) + off) as usize;
        let m0 = (lin(k[0] - 1, k[1] - 1, k[2] - 1) - off) as usize;
        (&data[p0..p0 + row.len], &data[m0 + 1 - row.len..=m0])
    }

    /// The raw pair sums at a corner whose kernel box lies inside the volume.
    #[inline(always)]
    fn sum_inside<T: Copy>(&self, data: &[T], dims: [usize; 3], k: [i32; 3]) -> Weights
    where
        f64: From<T>,
    {
        let mut acc = [0.0; 12];
        for row in &self.rows {
            let (plus, minus) = self.runs(data, dims, k, row);
            let weights = &self.weights[row.start..row.start + row.len];
            for ((&p, &m), w) in plus.iter().zip(minus.iter().rev()).zip(weights) {
                let (fp, fm) = (f64::from(p), f64::from(m));
                accumulate(&mut acc, w, fp + fm, fp - fm);
            }
        }
        acc
    }

    /// [`Self::sum_inside`] with the twelve sums in four-wide registers, one fused
    /// multiply-add per register and pair, two pairs in flight.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn sum_inside_avx2<T: Copy>(&self, data: &[T], dims: [usize; 3], k: [i32; 3]) -> Weights
    where
        f64: From<T>,
    {
        use std::arch::x86_64::{
            __m256d, _mm256_add_pd, _mm256_fmadd_pd, _mm256_loadu_pd, _mm256_set1_pd,
            _mm256_setzero_pd, _mm256_storeu_pd,
        };
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        fn add(acc: &mut [__m256d; 3], w: &Weights, fp: f64, fm: f64) {
            let (sum, difference) = (_mm256_set1_pd(fp + fm), _mm256_set1_pd(fp - fm));
            let w = w.as_ptr();
            // SAFETY: `w` points at twelve f64; the loads read 0..4, 4..8 and 8..12.
            unsafe {
                acc[0] = _mm256_fmadd_pd(_mm256_loadu_pd(w), sum, acc[0]);
                acc[1] = _mm256_fmadd_pd(_mm256_loadu_pd(w.add(4)), sum, acc[1]);
                acc[2] = _mm256_fmadd_pd(_mm256_loadu_pd(w.add(8)), difference, acc[2]);
            }
        }
        let zero = _mm256_setzero_pd();
        let (mut a, mut b) = ([zero; 3], [zero; 3]);
        for row in &self.rows {
            let (plus, minus) = self.runs(data, dims, k, row);
            let weights = &self.weights[row.start..row.start + row.len];
            let mut pairs = plus.iter().zip(minus.iter().rev()).zip(weights);
            while let Some(((&p, &m), w)) = pairs.next() {
                add(&mut a, w, f64::from(p), f64::from(m));
                let Some(((&p, &m), w)) = pairs.next() else {
                    break;
                };
                add(&mut b, w, f64::from(p), f64::from(m));
            }
        }
        let mut out = [0.0; 12];
        for i in 0..3 {
            // SAFETY: each store writes four of the twelve f64 of `out`.
            unsafe { _mm256_storeu_pd(out.as_mut_ptr().add(4 * i), _mm256_add_pd(a[i], b[i])) };
        }
        out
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
