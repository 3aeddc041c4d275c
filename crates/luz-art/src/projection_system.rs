//! Projection data and the projection model of SPEC §5: `y_i = Σ_j p(s_ij) c_j`, with
//! p the blob's X-ray transform and s_ij the distance from blob j's centre to ray i.

use crate::beam::{Line, ParallelBeam};
use crate::error::ArtError;
use crate::footprint::Footprint;
use crate::grid::BccGrid;
use crate::solid::Solid;
use crate::system::{Entries, LinearSystem, Order, Schedule, view_order};
use crate::voxels::VoxelData;
use glam::DVec3;
use luz_blob::Blob;
use rayon::prelude::*;

/// Measured line integrals, one per ray of a [`ParallelBeam`] (ray order of the beam).
#[derive(Debug, Clone)]
pub struct Projections {
    beam: ParallelBeam,
    values: Vec<f64>,
}

impl Projections {
    /// Given values, one per ray, all finite.
    pub fn new(beam: ParallelBeam, values: Vec<f64>) -> Result<Self, ArtError> {
        if values.len() != beam.ray_count() {
            return Err(ArtError::Length {
                what: "projection data",
                dims: [beam.width(), beam.height(), beam.views()],
                expected: beam.ray_count(),
                found: values.len(),
            });
        }
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            return Err(ArtError::NonFinite {
                what: "projection value",
                index: i,
                value: values[i],
            });
        }
        Ok(Projections { beam, values })
    }

    /// Exact projections of a solid of unit density: the chord length along every ray.
    pub fn of_solid<S: Solid + ?Sized>(beam: ParallelBeam, solid: &S) -> Self {
        let values = Self::per_ray(&beam, |r| solid.chord(r));
        Projections { beam, values }
    }

    /// Projections of a voxel volume by exact voxel traversal ([`VoxelData::line_integral`]).
    pub fn of_voxels(beam: ParallelBeam, data: &VoxelData<'_>) -> Self {
        let values = Self::per_ray(&beam, |r| data.line_integral(r));
        Projections { beam, values }
    }

    fn per_ray(beam: &ParallelBeam, f: impl Fn(&Line) -> f64 + Sync) -> Vec<f64> {
        let (w, h) = (beam.width(), beam.height());
        (0..beam.ray_count())
            .into_par_iter()
            .map(|k| {
                let view = k / (w * h);
                let p = k % (w * h);
                f(&beam.ray(view, p % w, p / w))
            })
            .collect()
    }

    /// The geometry.
    pub fn beam(&self) -> &ParallelBeam {
        &self.beam
    }

    /// The values.
    pub fn values(&self) -> &[f64] {
        &self.values
    }
}

/// The projection system over blobs on a [`BccGrid`].
///
/// Rows are built on the fly: the ray is clipped to the grid's box grown by a, and for
/// every lattice layer and row the range of blobs within a of the ray comes from a
/// quadratic, so only blobs that touch the ray are visited. Weights come from a
/// [`Footprint`] table of p(s²).
///
/// ART schedule: views in the chosen [`Order`]; inside a view the detector rows are cut
/// into strips more than 2a high, even strips one phase and odd strips the next (parallel
/// rays in strips two apart share no blob).
#[derive(Debug, Clone)]
pub struct ProjectionSystem {
    data: Projections,
    grid: BccGrid,
    blob: Blob,
    footprint: Footprint,
    lo: DVec3,
    hi: DVec3,
}

impl ProjectionSystem {
    /// The system for `data` with unknowns on `grid` and blob `blob` (footprint table of
    /// 4096 intervals).
    pub fn new(data: Projections, grid: BccGrid, blob: Blob) -> Result<Self, ArtError> {
        if data.values.len() >= u32::MAX as usize || grid.len() >= u32::MAX as usize {
            return Err(ArtError::TooLarge {
                count: data.values.len().max(grid.len()) as u128,
                limit: u32::MAX as u128,
            });
        }
        let footprint = Footprint::new(&blob, 4096)?;
        let k = grid.lo();
        let [n0, n1, n2] = grid.dims();
        let h = grid.spacing();
        let lo = k.as_dvec3() * h - blob.a();
        let hi = DVec3::new(
            f64::from(k.x) + 1.0 + 2.0 * (n0 as f64 - 1.0),
            f64::from(k.y) + 1.0 + 2.0 * (n1 as f64 - 1.0),
            f64::from(k.z) + n2 as f64 - 1.0,
        ) * h
            + blob.a();
        Ok(ProjectionSystem {
            data,
            grid,
            blob,
            footprint,
            lo,
            hi,
        })
    }

    /// The footprint table.
    pub fn footprint(&self) -> &Footprint {
        &self.footprint
    }

    /// The projection data.
    pub fn projections(&self) -> &Projections {
        &self.data
    }

    /// Forward projection `A c` of coefficients (dense-index order) for every ray.
    pub fn project(&self, c: &[f64]) -> Vec<f64> {
        (0..self.data.values.len())
            .into_par_iter()
            .map_init(Vec::new, |buf, i| {
                self.row(i, buf);
                buf.iter().map(|&(j, a)| a * c[j as usize]).sum()
            })
            .collect()
    }

    fn ray(&self, i: usize) -> Line {
        let b = &self.data.beam;
        let per = b.rays_per_view();
        let p = i % per;
        b.ray(i / per, p % b.width(), p / b.width())
    }
}

impl LinearSystem for ProjectionSystem {
    fn unknowns(&self) -> usize {
        self.grid.len()
    }

    fn measurements(&self) -> &[f64] {
        &self.data.values
    }

    fn row(&self, i: usize, out: &mut Entries) {
        out.clear();
        let ray = self.ray(i);
        let (o, d) = (ray.origin, ray.direction);
        // clip to the grown box
        let mut t0 = f64::NEG_INFINITY;
        let mut t1 = f64::INFINITY;
        for a in 0..3 {
            if d[a] == 0.0 {
                if o[a] < self.lo[a] || o[a] > self.hi[a] {
                    return;
                }
            } else {
                let ta = (self.lo[a] - o[a]) / d[a];
                let tb = (self.hi[a] - o[a]) / d[a];
                t0 = t0.max(ta.min(tb));
                t1 = t1.min(ta.max(tb));
            }
        }
        if t1.is_nan() || t0.is_nan() || t1 <= t0 {
            return;
        }
        let a = self.blob.a();
        let a2 = a * a;
        let h = self.grid.spacing();
        let inv = 1.0 / h;
        let g = &self.grid;
        let [n0, n1, _] = g.dims();
        let lo = g.lo();
        let p0 = o + d * t0;
        let p1 = o + d * t1;
        let zmin = p0.z.min(p1.z) - a;
        let zmax = p0.z.max(p1.z) + a;
        let ymin = p0.y.min(p1.y) - a;
        let ymax = p0.y.max(p1.y) + a;
        let ax = 1.0 - d.x * d.x;
        for l in g.layers_between(zmin, zmax) {
            let kz = i64::from(lo.z) + l as i64;
            let z = kz as f64 * h;
            // y range of the cylinder's section with the plane
            let (mut y0, mut y1) = (ymin, ymax);
            if d.z.abs() > 1e-12 {
                let c = o + d * ((z - o.z) / d.z);
                let hy = a * (1.0 - d.x * d.x).max(0.0).sqrt() / d.z.abs() + 1e-9;
                y0 = y0.max(c.y - hy);
                y1 = y1.min(c.y + hy);
            } else if (z - o.z).abs() > a {
                continue;
            }
            if y0 > y1 {
                continue;
            }
            let p = kz.rem_euclid(2);
            let base_y = i64::from(lo.y) + p;
            let base_x = i64::from(lo.x) + p;
            let my0 = (((y0 * inv).ceil() as i64 - base_y) as f64 / 2.0).ceil() as i64;
            let my1 = (((y1 * inv).floor() as i64 - base_y) as f64 / 2.0).floor() as i64;
            for my in my0.max(0)..=my1.min(n1 as i64 - 1) {
                let ky = base_y + 2 * my;
                let y = ky as f64 * h;
                // w = point (0, y, z) relative to o
                let w = DVec3::new(-o.x, y - o.y, z - o.z);
                let wd = w.dot(d);
                let b = w.x - wd * d.x;
                let c = w.length_squared() - wd * wd - a2;
                let (x0, x1) = if ax > 1e-12 {
                    let disc = b * b - ax * c;
                    if disc < 0.0 {
                        continue;
                    }
                    let r = disc.sqrt();
                    ((-b - r) / ax, (-b + r) / ax)
                } else if c <= 0.0 {
                    (self.lo.x, self.hi.x)
                } else {
                    continue;
                };
                let mx0 = (((x0 * inv).ceil() as i64 - base_x) as f64 / 2.0).ceil() as i64;
                let mx1 = (((x1 * inv).floor() as i64 - base_x) as f64 / 2.0).floor() as i64;
                let row = (l * n1 + my as usize) * n0;
                for mx in mx0.max(0)..=mx1.min(n0 as i64 - 1) {
                    let kx = base_x + 2 * mx;
                    let q = DVec3::new(kx as f64 * h, y, z) - o;
                    let qd = q.dot(d);
                    let s2 = q.length_squared() - qd * qd;
                    let wgt = self.footprint.value_s2(s2.max(0.0));
                    if wgt != 0.0 {
                        out.push(((row + mx as usize) as u32, wgt));
                    }
                }
            }
        }
    }

    fn column(&self, j: usize, out: &mut Entries) {
        out.clear();
        let b = &self.data.beam;
        let p = self.grid.point(j);
        let r = self.blob.a() / b.pixel();
        let (w, h) = (b.width() as i64, b.height() as i64);
        let px2 = b.pixel() * b.pixel();
        for view in 0..b.views() {
            let (u, v) = b.detector_coordinates(view, p);
            let j0 = ((v - r).ceil() as i64).max(0);
            let j1 = ((v + r).floor() as i64).min(h - 1);
            for jj in j0..=j1 {
                let dv = jj as f64 - v;
                let rest = r * r - dv * dv;
                if rest < 0.0 {
                    continue;
                }
                let hu = rest.sqrt();
                let i0 = ((u - hu).ceil() as i64).max(0);
                let i1 = ((u + hu).floor() as i64).min(w - 1);
                for ii in i0..=i1 {
                    let du = ii as f64 - u;
                    let wgt = self.footprint.value_s2(px2 * (du * du + dv * dv));
                    if wgt != 0.0 {
                        let ray = view as i64 * w * h + ii + w * jj;
                        out.push((ray as u32, wgt));
                    }
                }
            }
        }
    }

    fn schedule(&self, order: Order) -> Schedule {
        let b = &self.data.beam;
        let dirs: Vec<DVec3> = (0..b.views()).map(|v| b.direction(v)).collect();
        let strip = (2.0 * self.blob.a() / b.pixel()).ceil() as usize + 1;
        let (w, h) = (b.width(), b.height());
        let mut phases = Vec::with_capacity(2 * b.views());
        for view in view_order(&dirs, order) {
            let mut even = Vec::new();
            let mut odd = Vec::new();
            for (s, start) in (0..h).step_by(strip).enumerate() {
                let end = (start + strip).min(h);
                let rays: Vec<u32> = (start..end)
                    .flat_map(|j| (0..w).map(move |i| (view * w * h + i + w * j) as u32))
                    .collect();
                if s % 2 == 0 {
                    even.push(rays);
                } else {
                    odd.push(rays);
                }
            }
            phases.push(even);
            if !odd.is_empty() {
                phases.push(odd);
            }
        }
        phases
    }
}
