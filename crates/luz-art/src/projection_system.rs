//! Projection data and the projection model of theory §5: `y_i = Σ_j p(s_ij) c_j`, with
//! p the blob's X-ray transform and s_ij the distance from blob j's centre to ray i.

use crate::beam::{Line, ParallelBeam};
use crate::error::ArtError;
use crate::footprint::Footprint;
use crate::grid::BccGrid;
use crate::kernel::{Detector, RowScratch, ViewBins, ViewProjection, splat, splat_into};
use crate::solid::Solid;
use crate::system::{Entries, LinearSystem, Order, Schedule, row_action_sweep, view_order};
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

/// Fixed number of blob-layer chunks a view's forward splat is cut into (independent of
/// the thread count, so block-iterative results are too).
const SPLAT_CHUNKS: usize = 8;

/// The projection system over blobs on a [`BccGrid`].
///
/// [`LinearSystem::row`] builds one row on its own: the ray is clipped to the grid's box
/// grown by a, and for every lattice layer and row the range of blobs within a of the ray
/// comes from a quadratic, so only blobs that touch the ray are visited. Weights come from
/// a [`Footprint`] table of p(s²). The solvers do not use it: ART sweeps, SIRT/SART
/// iterations, residuals and [`ProjectionSystem::project`] go view by view through the
/// f32 kernels of docs/art.md ("Kernels": blobs projected onto the detector once per view,
/// splatted and gathered voxel-driven, or sorted into detector cells for ray-driven rows),
/// which compute the same matrix to f32 rounding. Memory: the projections, 16 bytes per
/// blob and one or two detector images per thread; the matrix is never stored.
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
    views: Vec<ViewProjection>,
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
        let views = (0..data.beam.views())
            .map(|v| ViewProjection::new(&data.beam, v, h))
            .collect();
        Ok(ProjectionSystem {
            data,
            grid,
            blob,
            footprint,
            lo,
            hi,
            views,
        })
    }

    /// The grid of unknowns.
    pub fn grid(&self) -> &BccGrid {
        &self.grid
    }

    fn detector(&self) -> Detector {
        Detector {
            width: self.data.beam.width(),
            height: self.data.beam.height(),
        }
    }

    /// Adds `A c` for the rays of `view` to `image` (W·H values, ray order of the view),
    /// splatting every blob with c_j ≠ 0 (voxel-driven, sequential, f32).
    fn splat_view(&self, view: usize, c: &[f64], image: &mut [f32]) {
        let fp = self.footprint.in_pixels(self.data.beam.pixel());
        let det = self.detector();
        let proj = &self.views[view];
        proj.for_each_blob(&self.grid, 0..self.grid.dims()[2], |j, u, v| {
            let cj = c[j];
            if cj != 0.0 {
                splat_into(&fp, det, u, v, cj as f32, image);
            }
        });
    }

    /// `A c` and the row sums `R_i = Σ_j a_ij` for the rays of `view`, parallel over
    /// [`SPLAT_CHUNKS`] fixed chunks of blob layers (one pair of images each, added up in
    /// chunk order, so the result does not depend on the thread count).
    fn splat_view_parallel(&self, view: usize, c: &[f64]) -> (Vec<f32>, Vec<f32>) {
        let fp = self.footprint.in_pixels(self.data.beam.pixel());
        let det = self.detector();
        let n = self.data.beam.rays_per_view();
        let proj = &self.views[view];
        let layers = self.grid.dims()[2];
        let chunks = SPLAT_CHUNKS.min(layers);
        let parts: Vec<(Vec<f32>, Vec<f32>)> = (0..chunks)
            .into_par_iter()
            .map(|t| {
                let (mut ac, mut rs) = (vec![0.0f32; n], vec![0.0f32; n]);
                let range = (t * layers / chunks)..((t + 1) * layers / chunks);
                proj.for_each_blob(&self.grid, range, |j, u, v| {
                    let cj = c[j] as f32;
                    splat(&fp, det, u, v, |p, w| {
                        ac[p] += w * cj;
                        rs[p] += w;
                    });
                });
                (ac, rs)
            })
            .collect();
        let mut parts = parts.into_iter();
        let (mut ac, mut rs) = parts.next().unwrap_or_else(|| (vec![0.0; n], vec![0.0; n]));
        for (a, r) in parts {
            for (x, y) in ac.iter_mut().zip(a) {
                *x += y;
            }
            for (x, y) in rs.iter_mut().zip(r) {
                *x += y;
            }
        }
        (ac, rs)
    }

    /// One block-iterative iteration (SART for blocks of one view, OS-SART for more, SIRT
    /// for one block of every view; Andersen & Kak 1984): for each block B, in order,
    /// `c_j ← c_j + λ · Σ_{i∈B} a_ij (y_i − (Ac)_i)/R_i / Σ_{i∈B} a_ij`, with the row sums
    /// `R_i = Σ_j a_ij`. Each view of a block is splatted (voxel-driven forward projection,
    /// parallel over blob layers), turned into its ratio image (y − Ac)/R and gathered back
    /// by every blob (the matched back-projection, parallel over blobs without write
    /// conflicts); memory stays at two per-blob sums and one view. Views not listed are not
    /// used; indices must be below the view count.
    pub fn block_sweep(&self, blocks: &[Vec<usize>], lambda: f64, c: &mut [f64]) {
        let fp = self.footprint.in_pixels(self.data.beam.pixel());
        let det = self.detector();
        let per = self.data.beam.rays_per_view();
        let layer_len = self.grid.layer_len();
        let mut num = vec![0.0f64; c.len()];
        let mut den = vec![0.0f64; c.len()];
        for block in blocks {
            num.fill(0.0);
            den.fill(0.0);
            for &view in block {
                let (ac, rs) = self.splat_view_parallel(view, c);
                let y = &self.data.values[view * per..(view + 1) * per];
                let ratio: Vec<f32> = y
                    .iter()
                    .zip(ac.iter().zip(&rs))
                    .map(|(&y, (&a, &r))| {
                        if r > 0.0 {
                            ((y - f64::from(a)) / f64::from(r)) as f32
                        } else {
                            0.0
                        }
                    })
                    .collect();
                let proj = &self.views[view];
                num.par_chunks_mut(layer_len)
                    .zip(den.par_chunks_mut(layer_len))
                    .enumerate()
                    .for_each(|(l, (nl, dl))| {
                        let j0 = l * layer_len;
                        proj.for_each_blob(&self.grid, l..l + 1, |j, u, v| {
                            let (mut s, mut t) = (0.0f32, 0.0f32);
                            splat(&fp, det, u, v, |p, w| {
                                s += w * ratio[p];
                                t += w;
                            });
                            nl[j - j0] += f64::from(s);
                            dl[j - j0] += f64::from(t);
                        });
                    });
            }
            c.par_iter_mut()
                .zip(num.par_iter().zip(&den))
                .with_min_len(4096)
                .for_each(|(cj, (&n, &d))| {
                    if d > 0.0 {
                        *cj += lambda * n / d;
                    }
                });
        }
    }

    /// The view blocks of one block-iterative iteration: the views in `order`
    /// ([`view_order`]) cut into consecutive blocks of `views_per_block` (the last may be
    /// shorter). `views_per_block` of 0 is read as 1.
    pub fn view_blocks(&self, order: Order, views_per_block: usize) -> Vec<Vec<usize>> {
        let b = &self.data.beam;
        let dirs: Vec<DVec3> = (0..b.views()).map(|v| b.direction(v)).collect();
        view_order(&dirs, order)
            .chunks(views_per_block.max(1))
            .map(<[usize]>::to_vec)
            .collect()
    }

    /// The footprint table.
    pub fn footprint(&self) -> &Footprint {
        &self.footprint
    }

    /// The projection data.
    pub fn projections(&self) -> &Projections {
        &self.data
    }

    /// Forward projection `A c` of coefficients (dense-index order) for every ray
    /// (voxel-driven splatting, parallel over views).
    pub fn project(&self, c: &[f64]) -> Vec<f64> {
        let per = self.data.beam.rays_per_view();
        let mut out = vec![0.0; self.data.values.len()];
        out.par_chunks_mut(per).enumerate().for_each_init(
            || vec![0.0f32; per],
            |image, (view, out)| {
                image.fill(0.0);
                self.splat_view(view, c, image);
                for (o, &a) in out.iter_mut().zip(image.iter()) {
                    *o = f64::from(a);
                }
            },
        );
        out
    }

    /// The number of non-zero entries of A: the ray–blob pairs with a weight > 0, the work
    /// of one ART sweep or one forward projection (counted by splatting every blob in
    /// every view, parallel over views).
    pub fn pair_count(&self) -> u64 {
        (0..self.data.beam.views())
            .into_par_iter()
            .map(|view| self.view_pair_count(view))
            .sum()
    }

    /// [`ProjectionSystem::pair_count`] from at most `max_views` evenly strided views
    /// (every ⌈views / max_views⌉-th), scaled to all views: (pairs, whether that is the
    /// exact count, i.e. every view was counted).
    pub fn pair_count_sampled(&self, max_views: usize) -> (u64, bool) {
        let views = self.data.beam.views();
        let stride = views.div_ceil(max_views.max(1)).max(1);
        let sample: Vec<usize> = (0..views).step_by(stride).collect();
        let counted: u64 = sample.par_iter().map(|&v| self.view_pair_count(v)).sum();
        if stride == 1 {
            return (counted, true);
        }
        let scaled = counted as f64 * views as f64 / sample.len() as f64;
        (scaled.round() as u64, false)
    }

    /// The ray–blob pairs with a weight > 0 of the rays of `view` alone (a sample of views
    /// estimates [`ProjectionSystem::pair_count`] at a fraction of its cost). Panics if
    /// `view` is not below the view count.
    pub fn view_pair_count(&self, view: usize) -> u64 {
        let fp = self.footprint.in_pixels(self.data.beam.pixel());
        let det = self.detector();
        let mut n = 0u64;
        self.views[view].for_each_blob(&self.grid, 0..self.grid.dims()[2], |_, u, v| {
            splat(&fp, det, u, v, |_, w| n += u64::from(w > 0.0));
        });
        n
    }

    /// The view of every ray of `phase` if they all belong to one view.
    fn single_view(&self, phase: &[Vec<u32>]) -> Option<usize> {
        let per = self.data.beam.rays_per_view();
        let first = *phase.iter().flatten().next()? as usize / per;
        phase
            .iter()
            .flatten()
            .all(|&i| i as usize / per == first)
            .then_some(first)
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

    /// Row-action ART view by view: the blobs are sorted into detector cells for the
    /// view of the next phase (docs/art.md "Kernels"), the phase's strips run in parallel on
    /// the f32 working copy, and the coefficients are written back when the view changes.
    /// A phase mixing views goes through [`row_action_sweep`].
    fn art_sweep(&self, schedule: &Schedule, lambda: f64, c: &mut [f64]) {
        let b = &self.data.beam;
        let (w, per) = (b.width(), b.rays_per_view());
        let fp = self.footprint.in_pixels(b.pixel());
        let y = &self.data.values;
        let mut bins = ViewBins::new(&self.grid, self.detector(), fp.radius());
        let mut current = None;
        for phase in schedule {
            match self.single_view(phase) {
                Some(view) => {
                    if current != Some(view) {
                        if current.is_some() {
                            bins.write_back(c);
                        }
                        bins.build(&self.grid, &self.views[view], c);
                        current = Some(view);
                    }
                    let bins = &bins;
                    phase
                        .par_iter()
                        .for_each_init(RowScratch::default, |s, block| {
                            for &i in block {
                                let i = i as usize;
                                let p = i % per;
                                bins.kaczmarz(&fp, p % w, p / w, y[i], lambda, s);
                            }
                        });
                }
                None => {
                    if current.take().is_some() {
                        bins.write_back(c);
                    }
                    row_action_sweep(self, &vec![phase.clone()], lambda, c);
                }
            }
        }
        if current.is_some() {
            bins.write_back(c);
        }
    }

    fn simultaneous_sweep(&self, lambda: f64, c: &mut [f64]) -> bool {
        let all: Vec<usize> = (0..self.data.beam.views()).collect();
        self.block_sweep(&[all], lambda, c);
        true
    }

    /// Splatted view by view, parallel over views (one f32 image per task). For c = 0
    /// (a solve from zero) A c = 0 and both sums are Σ y², without a projection.
    fn residual_parts(&self, c: &[f64]) -> (f64, f64) {
        if c.iter().all(|&cj| cj == 0.0) {
            let y2: f64 = self.data.values.iter().map(|y| y * y).sum();
            return (y2, y2);
        }
        let per = self.data.beam.rays_per_view();
        (0..self.data.beam.views())
            .into_par_iter()
            .map_init(
                || vec![0.0f32; per],
                |image, view| {
                    image.fill(0.0);
                    self.splat_view(view, c, image);
                    let y = &self.data.values[view * per..(view + 1) * per];
                    y.iter()
                        .zip(image.iter())
                        .fold((0.0, 0.0), |(n, d), (&y, &a)| {
                            let r = y - f64::from(a);
                            (n + r * r, d + y * y)
                        })
                },
            )
            .reduce(|| (0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1))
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
