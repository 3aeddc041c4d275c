//! Weighted offset kernels stored row by row with prefix sums, so that the weighted
//! moments of any run of consecutive voxels along x cost two table look-ups.
//!
//! A kernel is evaluated at points whose coordinates all have the same fractional part
//! `phase` (½ for surface vertices, which sit at voxel corners; 0 for voxel centres; a
//! surfel centre has ½ along its normal axis and 0 along the other two). For such a point
//! p = c − phase (c integer, component-wise) the voxel centres are v = c + u, u ∈ Z³, and
//! their offsets from p are o = u + phase: the same finite set for every point of that
//! phase. The kernel holds, for every (u_y, u_z) row with a non-zero weight, the range of
//! u_x it covers and the prefix sums of w, w·o_x and w·o_x² along it.

use crate::error::NormalsError;
use glam::DVec3;

/// One kernel row: fixed (u_y, u_z), consecutive u_x from `x0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct KernelRow {
    /// u_y.
    pub dy: i32,
    /// u_z.
    pub dz: i32,
    /// o_y = u_y + phase_y.
    pub oy: f64,
    /// o_z = u_z + phase_z.
    pub oz: f64,
    /// First u_x of the row.
    pub x0: i32,
    /// Number of u_x values.
    pub len: i32,
    /// Index of the row's first prefix entry (the zero before its first voxel).
    pub start: usize,
}

/// Largest kernel reach (voxels): cost grows like reach² per vertex, memory like reach³.
pub const MAX_REACH: f64 = 128.0;

/// A weighted kernel of voxel offsets, by rows, with prefix sums (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct RowKernel {
    phase: DVec3,
    reach: f64,
    pub(crate) rows: Vec<KernelRow>,
    /// Per row: len + 1 entries of (Σw, Σw·o_x, Σw·o_x²) over the row's first i voxels.
    pub(crate) prefix: Vec<[f64; 3]>,
    offsets: usize,
    total: Moments,
    flat_cap: FlatCap,
}

/// What a kernel's moments are on a flat surface through the query point: the kernel's
/// offsets with o_z < 0 taken as object (for a vertex kernel, phase ½, the plane z = 0
/// lies exactly between two voxel layers, so this is the digital half-ball, not an
/// approximation of it). The thin-part test of the covariance estimators compares a
/// vertex's moments with these.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FlatCap {
    /// Σw over the cap (half the kernel's Σw for a vertex kernel).
    pub mass: f64,
    /// Depth of the cap's centroid below the plane (3r/8 for a continuous half-ball).
    pub depth: f64,
    /// The cap's variance along a tangent direction, the mean of x and y (r²/5 for a
    /// continuous half-ball).
    pub tangent_variance: f64,
    /// The cap's variance along the normal ((1/5 − 9/64)·r² for a continuous half-ball).
    pub normal_variance: f64,
}

impl FlatCap {
    /// The radius of the continuous half-ball with the same tangent variance,
    /// √(5 · `tangent_variance`): the kernel's size as the thin-part test sees it (3.17
    /// for the digital ball of radius 3, 2.96 for the default-taper blob of support 4).
    pub fn equivalent_radius(&self) -> f64 {
        (5.0 * self.tangent_variance).sqrt()
    }
}

/// The ten weighted moments of a point set about the query point: Σw, Σw·o, Σw·o oᵀ.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Moments {
    /// Σw (the 0th moment).
    pub m0: f64,
    /// Σw·o (the 1st moments).
    pub m1: DVec3,
    /// Σw·o_x², Σw·o_x o_y, Σw·o_x o_z, Σw·o_y², Σw·o_y o_z, Σw·o_z².
    pub m2: [f64; 6],
}

impl Moments {
    /// Adds the moments of a run in one kernel row: `s = (Σw, Σw·o_x, Σw·o_x²)` over the
    /// run, `oy`, `oz` the row's constant offsets.
    #[inline(always)]
    pub(crate) fn add_row(&mut self, s: [f64; 3], oy: f64, oz: f64) {
        let [s0, s1, s2] = s;
        self.m0 += s0;
        self.m1 += DVec3::new(s1, oy * s0, oz * s0);
        let ys0 = oy * s0;
        self.m2[0] += s2;
        self.m2[1] += oy * s1;
        self.m2[2] += oz * s1;
        self.m2[3] += oy * ys0;
        self.m2[4] += oz * ys0;
        self.m2[5] += oz * oz * s0;
    }

    /// Adds one weighted point.
    pub fn add_point(&mut self, w: f64, o: DVec3) {
        self.m0 += w;
        self.m1 += w * o;
        self.m2[0] += w * o.x * o.x;
        self.m2[1] += w * o.x * o.y;
        self.m2[2] += w * o.x * o.z;
        self.m2[3] += w * o.y * o.y;
        self.m2[4] += w * o.y * o.z;
        self.m2[5] += w * o.z * o.z;
    }

    /// The centroid Σw·o / Σw (offset from the query point), `None` if Σw is not > 0.
    pub fn centroid(&self) -> Option<DVec3> {
        (self.m0 > 0.0).then(|| self.m1 / self.m0)
    }

    /// The scatter matrix Σw·(o − ō)(o − ō)ᵀ = Σw·o oᵀ − (Σw·o)(Σw·o)ᵀ / Σw (the
    /// covariance matrix times Σw, which has the same eigenvectors), `None` if Σw is not
    /// > 0.
    pub fn scatter(&self) -> Option<super::Sym3> {
        if self.m0.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return None;
        }
        let m = self.m1;
        let k = 1.0 / self.m0;
        Some(super::Sym3 {
            xx: self.m2[0] - m.x * m.x * k,
            xy: self.m2[1] - m.x * m.y * k,
            xz: self.m2[2] - m.x * m.z * k,
            yy: self.m2[3] - m.y * m.y * k,
            yz: self.m2[4] - m.y * m.z * k,
            zz: self.m2[5] - m.z * m.z * k,
        })
    }

    /// The complement within `total`: `total − self`.
    pub fn complement(&self, total: &Moments) -> Moments {
        let mut m2 = total.m2;
        for (t, s) in m2.iter_mut().zip(self.m2) {
            *t -= s;
        }
        Moments {
            m0: total.m0 - self.m0,
            m1: total.m1 - self.m1,
            m2,
        }
    }
}

impl RowKernel {
    /// The kernel of all offsets o = u + `phase` with |o| ≤ `reach` and weight
    /// `weight(o)`; offsets of weight zero at the ends of a row are dropped (interior
    /// zeros are kept). `phase` components must be 0 or ½; `reach` finite, > 0 and at
    /// most [`MAX_REACH`]. Fails if no offset gets a non-zero weight.
    pub fn new(
        phase: DVec3,
        reach: f64,
        weight: impl Fn(DVec3) -> f64,
    ) -> Result<Self, NormalsError> {
        if !(reach.is_finite() && reach > 0.0 && reach <= MAX_REACH) {
            return Err(NormalsError::BadParameter {
                name: "kernel radius",
                value: reach.to_string(),
                rule: "must be finite, > 0 and at most 128 voxels",
            });
        }
        if !phase.to_array().iter().all(|&f| f == 0.0 || f == 0.5) {
            return Err(NormalsError::BadParameter {
                name: "kernel phase",
                value: format!("{:?}", phase.to_array()),
                rule: "every component must be 0 or 0.5",
            });
        }
        let n = reach.ceil() as i32 + 1;
        let r2 = reach * reach;
        let mut rows = Vec::new();
        let mut prefix = Vec::new();
        let mut total = Moments::default();
        let mut offsets = 0;
        for dz in -n..=n {
            let oz = dz as f64 + phase.z;
            for dy in -n..=n {
                let oy = dy as f64 + phase.y;
                let w: Vec<(i32, f64)> = (-n..=n)
                    .map(|dx| {
                        let o = DVec3::new(dx as f64 + phase.x, oy, oz);
                        let w = if o.length_squared() <= r2 {
                            weight(o)
                        } else {
                            0.0
                        };
                        (dx, if w.is_finite() { w } else { 0.0 })
                    })
                    .collect();
                let (Some(first), Some(last)) = (
                    w.iter().position(|&(_, w)| w != 0.0),
                    w.iter().rposition(|&(_, w)| w != 0.0),
                ) else {
                    continue;
                };
                let start = prefix.len();
                let mut acc = [0.0; 3];
                prefix.push(acc);
                for &(dx, wt) in &w[first..=last] {
                    let ox = dx as f64 + phase.x;
                    acc[0] += wt;
                    acc[1] += wt * ox;
                    acc[2] += wt * ox * ox;
                    prefix.push(acc);
                    total.add_point(wt, DVec3::new(ox, oy, oz));
                    offsets += 1;
                }
                rows.push(KernelRow {
                    dy,
                    dz,
                    oy,
                    oz,
                    x0: w[first].0,
                    len: (last - first + 1) as i32,
                    start,
                });
            }
        }
        if rows.is_empty() {
            return Err(NormalsError::BadParameter {
                name: "kernel radius",
                value: reach.to_string(),
                rule: "holds no voxel centre with a non-zero weight (a vertex kernel needs a radius of at least √3/2)",
            });
        }
        let mut kernel = RowKernel {
            phase,
            reach,
            rows,
            prefix,
            offsets,
            total,
            flat_cap: FlatCap::default(),
        };
        kernel.flat_cap = kernel.half_space_cap();
        Ok(kernel)
    }

    /// The [`FlatCap`] of the rows with o_z < 0 (zero if there are none or their weights
    /// cancel).
    fn half_space_cap(&self) -> FlatCap {
        let mut m = Moments::default();
        for row in self.rows.iter().filter(|r| r.oz < 0.0) {
            m.add_row(self.row_sums(row, 0, row.len), row.oy, row.oz);
        }
        match (m.centroid(), m.scatter()) {
            (Some(g), Some(c)) => FlatCap {
                mass: m.m0,
                depth: -g.z,
                tangent_variance: 0.5 * (c.xx + c.yy) / m.m0,
                normal_variance: c.zz / m.m0,
            },
            _ => FlatCap::default(),
        }
    }

    /// The kernel's moments on a flat surface through the query point (see [`FlatCap`]).
    pub fn flat_cap(&self) -> &FlatCap {
        &self.flat_cap
    }

    /// The phase (fractional part of the query points' coordinates).
    pub fn phase(&self) -> DVec3 {
        self.phase
    }

    /// The reach given at construction.
    pub fn reach(&self) -> f64 {
        self.reach
    }

    /// Number of rows.
    pub fn row_count(&self) -> usize {
        self.rows.len()
    }

    /// Number of offsets (kernel voxels) kept.
    pub fn offset_count(&self) -> usize {
        self.offsets
    }

    /// The moments of the whole kernel (every offset as if it were object).
    pub fn total(&self) -> &Moments {
        &self.total
    }

    /// `(Σw, Σw·o_x, Σw·o_x²)` over entries `a..b` (0 ≤ a ≤ b ≤ len) of row `row`.
    #[inline(always)]
    pub(crate) fn row_sums(&self, row: &KernelRow, a: i32, b: i32) -> [f64; 3] {
        let hi = self.prefix[row.start + b as usize];
        let lo = self.prefix[row.start + a as usize];
        [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]]
    }
}
