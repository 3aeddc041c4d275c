//! A fixed gradient kernel applied at the vertices of a tracked surface.
//!
//! Every vertex of a voxel surface sits at a voxel corner, i.e. at the same half-integer
//! offsets from all voxel centres (theory §4). Any linear gradient estimate of the voxel
//! field at the vertex — a blob expansion's gradient (GMAN), Sobel followed by trilinear
//! or tricubic interpolation — is therefore one fixed set of weights over the voxels
//! around the corner, computed once. [`VertexKernel`] holds those weights and applies them.
//!
//! **Offsets.** For the vertex with corner index `k` (voxel coordinates `k − ½`), the voxel
//! `k + d` has centre offset `o = d + ½` from the vertex. A kernel of *reach* `R` covers
//! `d ∈ [−R, R−1]³`.
//!
//! **Odd part only.** A gradient kernel is odd under the point reflection `o → −o` (voxel
//! `k + d` ↔ voxel `k − 1 − d`). The kernel stores one weight per pair and applies
//! `w · (f(k + d) − f(k − 1 − d))`: half the work, and a constant field has gradient
//! exactly zero. For a binary field this is the "count only what matters" rule: a pair
//! contributes only where exactly one of its voxels is object, so the sum runs over the
//! object voxels or the background voxels of the kernel, whichever the surface makes
//! relevant, without deciding which. A weight function that is not odd is replaced by its
//! odd part `(W(o) − W(−o)) / 2`.
//!
//! **Binary fields by table.** For a 0/1 field each x-run of up to 8 pairs is one
//! *segment* (up to 12 pairs, fewer if the tables would exceed a fixed budget) with a table
//! of its `2^len` partial sums: `T[p] = Σ_{t ∈ p} w_t` over the set bits t of the pattern
//! p. Each 8 bytes of a row are packed into a bit pattern with one multiplication (read
//! big-endian for the mirrored side, which runs backwards in memory), so a segment costs
//! two table reads instead of `len` pairs, and the cost of a vertex grows with the
//! kernel's rows rather than its voxels. The two paths add the
//! same weights in a different order (equal to rounding; tests/gman.rs).

use crate::error::NormalsError;
use crate::estimator::check_mesh;
use crate::source::Field;
use glam::{DVec3, IVec3};
use luz_surface::QuadMesh;
use rayon::prelude::*;

/// Largest supported reach (offsets up to 64 voxels from the corner).
pub const MAX_REACH: i32 = 64;

/// A run of pairs along x: voxel offsets `d = (x0 + t, dy, dz)` for `t < len`, with
/// weights at `start + t`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Row {
    pub(crate) dy: i32,
    pub(crate) dz: i32,
    pub(crate) x0: i32,
    pub(crate) len: usize,
    pub(crate) start: usize,
}

/// Fails unless `blob`'s radius is within [`MAX_REACH`] voxels, the widest kernel a vertex
/// may read.
pub(crate) fn check_blob_radius(blob: &luz_blob::Blob) -> Result<(), NormalsError> {
    if blob.a() > f64::from(MAX_REACH) {
        return Err(NormalsError::BadParameter {
            name: "a",
            value: blob.a().to_string(),
            rule: "the blob radius must be at most 64 voxels",
        });
    }
    Ok(())
}

/// Gradient weights over the voxels around a vertex (module docs), stored as odd pairs
/// in x-runs, with the weight components in separate arrays.
#[derive(Debug, Clone, PartialEq)]
pub struct VertexKernel {
    reach: i32,
    rows: Vec<Row>,
    wx: Vec<f64>,
    wy: Vec<f64>,
    wz: Vec<f64>,
    total: f64,
    segments: Vec<Segment>,
    sums: Vec<[f64; 3]>,
}

/// Up to 8 consecutive pairs of a row, for binary fields: voxel offsets
/// `d = (x0 + t, dy, dz)`, `t < len`, whose partial sums over every subset are
/// `sums[table..table + 2^len]` (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Segment {
    dy: i32,
    dz: i32,
    x0: i32,
    len: u32,
    table: usize,
}

/// Longest segment: two 8-byte loads per side.
const SEGMENT_MAX: usize = 12;

/// Shortest segment length the table budget may force.
const SEGMENT_MIN: usize = 4;

/// Most table entries a kernel may hold (6 MiB of `[f64; 3]`); only the entries of the
/// patterns a surface shows are ever read, so the hot part is far smaller.
const TABLE_BUDGET: usize = 1 << 18;

/// Field access for the kernel: raw value at a linear index, and the raw value of the
/// background outside the volume.
trait Samples: Sync {
    fn at(&self, i: usize) -> f64;
    fn background(&self) -> f64;
    /// The field as bytes 0/1, when it is binary (the table path).
    fn bytes(&self) -> Option<&[u8]> {
        None
    }
}

struct BoolField<'a>(&'a [bool]);

impl Samples for BoolField<'_> {
    #[inline(always)]
    fn at(&self, i: usize) -> f64 {
        f64::from(u8::from(self.0[i]))
    }
    #[inline(always)]
    fn background(&self) -> f64 {
        0.0
    }
    #[inline(always)]
    fn bytes(&self) -> Option<&[u8]> {
        // SAFETY: `bool` has the size and alignment of `u8` and is always 0 or 1.
        Some(unsafe { std::slice::from_raw_parts(self.0.as_ptr().cast::<u8>(), self.0.len()) })
    }
}

struct GrayField<'a> {
    data: &'a [f32],
    lo: f64,
}

impl Samples for GrayField<'_> {
    #[inline(always)]
    fn at(&self, i: usize) -> f64 {
        f64::from(self.data[i])
    }
    #[inline(always)]
    fn background(&self) -> f64 {
        self.lo
    }
}

impl VertexKernel {
    /// A kernel of reach `reach` (1..=64) whose weight for voxel offset `d` (centre offset
    /// `d + ½` from the vertex) is `weight(d)`; only the odd part is kept (module docs).
    /// Every weight must be finite.
    pub fn from_fn(reach: i32, weight: impl Fn(IVec3) -> DVec3) -> Result<Self, NormalsError> {
        if !(1..=MAX_REACH).contains(&reach) {
            return Err(NormalsError::BadParameter {
                name: "reach",
                value: reach.to_string(),
                rule: "must be in 1..=64 voxels",
            });
        }
        let mut rows = Vec::new();
        let (mut wx, mut wy, mut wz) = (Vec::new(), Vec::new(), Vec::new());
        let mut total = 0.0;
        for dz in 0..reach {
            for dy in -reach..reach {
                let mut run: Vec<(i32, DVec3)> = Vec::new();
                for dx in -reach..reach {
                    let d = IVec3::new(dx, dy, dz);
                    let w_plus = weight(d);
                    let w_minus = weight(IVec3::splat(-1) - d);
                    if !(w_plus.is_finite() && w_minus.is_finite()) {
                        return Err(NormalsError::BadParameter {
                            name: "kernel weight",
                            value: format!("{w_plus:?} at offset {d:?}"),
                            rule: "every weight must be finite",
                        });
                    }
                    run.push((dx, 0.5 * (w_plus - w_minus)));
                }
                let first = run.iter().position(|(_, w)| *w != DVec3::ZERO);
                let last = run.iter().rposition(|(_, w)| *w != DVec3::ZERO);
                if let (Some(first), Some(last)) = (first, last) {
                    let start = wx.len();
                    for (_, w) in &run[first..=last] {
                        wx.push(w.x);
                        wy.push(w.y);
                        wz.push(w.z);
                        total += w.length();
                    }
                    rows.push(Row {
                        dy,
                        dz,
                        x0: run[first].0,
                        len: last - first + 1,
                        start,
                    });
                }
            }
        }
        let (segments, sums) = segment_tables(&rows, &wx, &wy, &wz);
        Ok(VertexKernel {
            reach,
            rows,
            wx,
            wy,
            wz,
            total,
            segments,
            sums,
        })
    }

    /// Reach R: the kernel reads voxels `k + d`, `d ∈ [−R, R−1]³`, around corner `k`.
    pub fn reach(&self) -> i32 {
        self.reach
    }

    /// Number of stored (odd) pairs; each pair reads two voxels.
    pub fn pairs(&self) -> usize {
        self.wx.len()
    }

    /// Sum of the lengths of the pair weights: the largest gradient a field in [0, 1] can
    /// give, the scale for "zero gradient" thresholds.
    pub fn total_weight(&self) -> f64 {
        self.total
    }

    /// The odd weight of voxel offset `d` (zero outside the kernel): the kernel's gradient
    /// of a single unit voxel at `k + d` is this vector.
    pub fn weight(&self, d: IVec3) -> DVec3 {
        let (d, sign) = if d.z >= 0 {
            (d, 1.0)
        } else {
            (IVec3::splat(-1) - d, -1.0)
        };
        self.rows
            .iter()
            .find(|r| r.dy == d.y && r.dz == d.z)
            .and_then(|r| {
                let t = d.x - r.x0;
                (t >= 0 && (t as usize) < r.len).then(|| {
                    let i = r.start + t as usize;
                    sign * DVec3::new(self.wx[i], self.wy[i], self.wz[i])
                })
            })
            .unwrap_or(DVec3::ZERO)
    }

    /// The kernel applied at every vertex of `mesh`: the gradient of the normalised field
    /// (theory §4; [`crate::Source::field`]) in voxel coordinates, in parallel. Voxels outside
    /// the volume are background. Fails if the mesh does not lie in a volume of `dims`.
    pub fn gradients(
        &self,
        field: Field<'_>,
        dims: [usize; 3],
        mesh: &QuadMesh,
    ) -> Result<Vec<DVec3>, NormalsError> {
        check_mesh(mesh, dims)?;
        let n = dims[0] * dims[1] * dims[2];
        match field {
            Field::Binary(data) => {
                if data.len() != n {
                    return Err(length_error(dims, data.len()));
                }
                Ok(in_slab_order(&mesh.corners, dims, |c| {
                    self.apply_all(&BoolField(data), dims, c, 1.0)
                }))
            }
            Field::Gray { data, lo, scale } => {
                if data.len() != n {
                    return Err(length_error(dims, data.len()));
                }
                let f = GrayField {
                    data,
                    lo: f64::from(lo),
                };
                Ok(in_slab_order(&mesh.corners, dims, |c| {
                    self.apply_all(&f, dims, c, f64::from(scale))
                }))
            }
        }
    }

    /// All vertices in parallel; on x86-64 CPUs with AVX2 and FMA the loop is compiled a
    /// second time for them and chosen at run time (the release build targets baseline
    /// x86-64, which has neither).
    fn apply_all<S: Samples>(
        &self,
        f: &S,
        dims: [usize; 3],
        corners: &[[i32; 3]],
        scale: f64,
    ) -> Vec<DVec3> {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
            // SAFETY: the CPU has the features `apply_all_avx2` is compiled for.
            return unsafe { self.apply_all_avx2(f, dims, corners, scale) };
        }
        let offsets = self.segment_offsets(dims);
        corners
            .par_iter()
            .with_min_len(256)
            .map(|&k| scale * self.apply_one(f, dims, &offsets, k))
            .collect()
    }

    /// The linear offset of every segment's first voxel in a volume of `dims`.
    fn segment_offsets(&self, dims: [usize; 3]) -> Vec<isize> {
        let (sy, sz) = (dims[0] as isize, (dims[0] * dims[1]) as isize);
        self.segments
            .iter()
            .map(|s| s.x0 as isize + sy * s.dy as isize + sz * s.dz as isize)
            .collect()
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn apply_all_avx2<S: Samples>(
        &self,
        f: &S,
        dims: [usize; 3],
        corners: &[[i32; 3]],
        scale: f64,
    ) -> Vec<DVec3> {
        let offsets = self.segment_offsets(dims);
        corners
            .par_iter()
            .with_min_len(256)
            .map(|&k| scale * self.apply_one(f, dims, &offsets, k))
            .collect()
    }

    /// The kernel at corner `k`: a bounds-free loop when the kernel's box lies inside the
    /// volume, a checked one near the border.
    #[inline(always)]
    fn apply_one<S: Samples>(
        &self,
        f: &S,
        dims: [usize; 3],
        offsets: &[isize],
        k: [i32; 3],
    ) -> DVec3 {
        let r = self.reach as i64;
        let inside = (0..3).all(|a| k[a] as i64 >= r && k[a] as i64 + r <= dims[a] as i64);
        if inside {
            match f.bytes() {
                Some(bytes) => self.apply_inside_table(bytes, dims, offsets, k),
                None => self.apply_inside(f, dims, k),
            }
        } else {
            self.apply_border(f, dims, k)
        }
    }

    #[inline(always)]
    fn apply_inside<S: Samples>(&self, f: &S, dims: [usize; 3], k: [i32; 3]) -> DVec3 {
        let sy = dims[0] as isize;
        let sz = (dims[0] * dims[1]) as isize;
        let lin = |x: i32, y: i32, z: i32| x as isize + sy * y as isize + sz * z as isize;
        let base_p = lin(k[0], k[1], k[2]);
        let base_m = lin(k[0] - 1, k[1] - 1, k[2] - 1);
        let (mut gx, mut gy, mut gz) = (0.0, 0.0, 0.0);
        for row in &self.rows {
            let off = lin(row.x0, row.dy, row.dz);
            let p0 = (base_p + off) as usize;
            let m0 = (base_m - off) as usize;
            let wx = &self.wx[row.start..row.start + row.len];
            let wy = &self.wy[row.start..row.start + row.len];
            let wz = &self.wz[row.start..row.start + row.len];
            for t in 0..row.len {
                let c = f.at(p0 + t) - f.at(m0 - t);
                gx += wx[t] * c;
                gy += wy[t] * c;
                gz += wz[t] * c;
            }
        }
        DVec3::new(gx, gy, gz)
    }

    /// [`Self::apply_inside`] for a binary field, by segment tables (module docs);
    /// `offsets` from [`Self::segment_offsets`].
    #[inline(always)]
    fn apply_inside_table(
        &self,
        bytes: &[u8],
        dims: [usize; 3],
        offsets: &[isize],
        k: [i32; 3],
    ) -> DVec3 {
        let sy = dims[0] as isize;
        let sz = (dims[0] * dims[1]) as isize;
        let lin = |x: i32, y: i32, z: i32| x as isize + sy * y as isize + sz * z as isize;
        let base_p = lin(k[0], k[1], k[2]);
        let base_m = lin(k[0] - 1, k[1] - 1, k[2] - 1);
        let sums = self.sums.as_slice();
        let (mut gx, mut gy, mut gz) = (0.0, 0.0, 0.0);
        for (seg, &off) in self.segments.iter().zip(offsets) {
            // Plus voxels k + d: bit t ↔ address base_p + off + t; minus voxels k − 1 − d:
            // bit t ↔ address base_m − off − t.
            let plus = pattern_up(bytes, base_p + off, seg.len);
            let minus = pattern_down(bytes, base_m - off, seg.len);
            let (p, m) = (
                sums[seg.table + plus as usize],
                sums[seg.table + minus as usize],
            );
            gx += p[0] - m[0];
            gy += p[1] - m[1];
            gz += p[2] - m[2];
        }
        DVec3::new(gx, gy, gz)
    }

    #[inline(never)]
    fn apply_border<S: Samples>(&self, f: &S, dims: [usize; 3], k: [i32; 3]) -> DVec3 {
        let n = [dims[0] as i64, dims[1] as i64, dims[2] as i64];
        let value = |x: i64, y: i64, z: i64| {
            if x < 0 || y < 0 || z < 0 || x >= n[0] || y >= n[1] || z >= n[2] {
                f.background()
            } else {
                f.at((x + n[0] * (y + n[1] * z)) as usize)
            }
        };
        let k = [k[0] as i64, k[1] as i64, k[2] as i64];
        let mut g = DVec3::ZERO;
        for row in &self.rows {
            for t in 0..row.len {
                let d = [(row.x0 + t as i32) as i64, row.dy as i64, row.dz as i64];
                let plus = value(k[0] + d[0], k[1] + d[1], k[2] + d[2]);
                let minus = value(k[0] - 1 - d[0], k[1] - 1 - d[1], k[2] - 1 - d[2]);
                let i = row.start + t;
                g += (plus - minus) * DVec3::new(self.wx[i], self.wy[i], self.wz[i]);
            }
        }
        g
    }
}

/// The rows split into segments of nearly equal length, at most [`SEGMENT_MAX`] pairs or
/// fewer to keep the tables within [`TABLE_BUDGET`] entries, each with the table of its
/// subset sums.
fn segment_tables(
    rows: &[Row],
    wx: &[f64],
    wy: &[f64],
    wz: &[f64],
) -> (Vec<Segment>, Vec<[f64; 3]>) {
    let entries = |longest: usize| -> usize {
        rows.iter()
            .map(|r| {
                let pieces = r.len.div_ceil(longest);
                pieces << r.len.div_ceil(pieces)
            })
            .sum()
    };
    let longest = (SEGMENT_MIN..=SEGMENT_MAX)
        .rev()
        .find(|&l| entries(l) <= TABLE_BUDGET)
        .unwrap_or(SEGMENT_MIN);
    let mut segments = Vec::new();
    let mut sums = Vec::with_capacity(entries(longest));
    for row in rows {
        let pieces = row.len.div_ceil(longest);
        let mut begin = 0;
        for piece in 0..pieces {
            let end = row.len * (piece + 1) / pieces;
            let len = end - begin;
            let table = sums.len();
            for pattern in 0..1usize << len {
                let mut sum = [0.0; 3];
                for t in (0..len).filter(|t| pattern >> t & 1 == 1) {
                    let i = row.start + begin + t;
                    sum[0] += wx[i];
                    sum[1] += wy[i];
                    sum[2] += wz[i];
                }
                sums.push(sum);
            }
            segments.push(Segment {
                dy: row.dy,
                dz: row.dz,
                x0: row.x0 + begin as i32,
                len: len as u32,
                table,
            });
            begin = end;
        }
    }
    (segments, sums)
}

/// The `len ≤ 16` bytes from `start` upwards as a bit pattern: bit t = byte `start + t`.
#[inline(always)]
fn pattern_up(bytes: &[u8], start: isize, len: u32) -> u32 {
    let mut p = u32::from(pack_bits(load8(bytes, start)));
    if len > 8 {
        p |= u32::from(pack_bits(load8(bytes, start + 8))) << 8;
    }
    p & ((1 << len) - 1)
}

/// The `len ≤ 16` bytes from `end` downwards as a bit pattern: bit t = byte `end − t`
/// (the words read byte-swapped).
#[inline(always)]
fn pattern_down(bytes: &[u8], end: isize, len: u32) -> u32 {
    let mut p = u32::from(pack_bits(load8(bytes, end - 7).swap_bytes()));
    if len > 8 {
        p |= u32::from(pack_bits(load8(bytes, end - 15).swap_bytes())) << 8;
    }
    p & ((1 << len) - 1)
}

/// The 8 bytes at `start..start + 8` as a little-endian word; bytes outside `bytes` read as
/// 0 (they lie outside every segment and are masked off).
#[inline(always)]
fn load8(bytes: &[u8], start: isize) -> u64 {
    if start >= 0
        && let Some(word) = bytes.get(start as usize..start as usize + 8)
        && let Ok(word) = <[u8; 8]>::try_from(word)
    {
        return u64::from_le_bytes(word);
    }
    load8_clipped(bytes, start)
}

/// [`load8`] across the ends of `bytes`.
#[cold]
#[inline(never)]
fn load8_clipped(bytes: &[u8], start: isize) -> u64 {
    (0..8).fold(0, |w, i| {
        let j = start + i;
        let b = if j >= 0 {
            bytes.get(j as usize).copied().unwrap_or(0)
        } else {
            0
        };
        w | u64::from(b) << (8 * i)
    })
}

/// Bit i of the result = byte i of `word` (each byte 0 or 1): one multiplication gathers
/// the eight low bits into the top byte (no carries reach it).
#[inline(always)]
fn pack_bits(word: u64) -> u8 {
    ((word & 0x0101_0101_0101_0101).wrapping_mul(0x0102_0408_1020_4080) >> 56) as u8
}

/// `apply` run over the corners in (z, y) order, its results put back in the corners'
/// order: neighbouring corners then read the same voxel rows while they are in the cache
/// (tracking order jumps across the volume). Each result depends on its corner alone, so
/// the order changes no value.
fn in_slab_order(
    corners: &[[i32; 3]],
    dims: [usize; 3],
    apply: impl FnOnce(&[[i32; 3]]) -> Vec<DVec3>,
) -> Vec<DVec3> {
    let order = crate::jet::slab_order(corners, dims);
    let sorted: Vec<[i32; 3]> = order.iter().map(|&i| corners[i as usize]).collect();
    let mut out = vec![DVec3::ZERO; corners.len()];
    for (&i, g) in order.iter().zip(apply(&sorted)) {
        out[i as usize] = g;
    }
    out
}

fn length_error(dims: [usize; 3], found: usize) -> NormalsError {
    NormalsError::BadParameter {
        name: "field length",
        value: found.to_string(),
        rule: if dims.iter().product::<usize>() > found {
            "the field is shorter than the volume's dimensions"
        } else {
            "the field is longer than the volume's dimensions"
        },
    }
}
