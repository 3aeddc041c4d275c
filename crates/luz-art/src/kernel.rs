//! The ray–blob kernels of one parallel-beam view (theory §5: `y_i = Σ_j p(s_ij) c_j`).
//!
//! In a parallel view every blob j projects to one point (u_j, v_j) of the detector (in
//! pixels), and its weight on the ray through pixel (i, k) is p(s) with
//! s² = pixel² · ((i − u_j)² + (k − v_j)²): every blob's footprint is the same radial
//! table ([`PixelFootprint`]). Three kernels share that projection, so they describe the
//! same matrix bit for bit:
//!
//! * [`splat`] (voxel-driven forward projection): every blob adds w·c_j to the pixels
//!   within its radius.
//! * the same loop read the other way is the matched back-projection: every blob gathers
//!   Σ w·r_i over the same pixels (no write conflicts when parallel over blobs).
//! * [`ViewBins`] (ray-driven rows, for row-action ART): the blobs are sorted into unit
//!   detector cells once per view; the row of a ray is then the blobs of the cells within
//!   the radius, one contiguous run of memory per detector row of cells, with the
//!   coefficients copied into the same order. No quadratic and no lattice walk per ray:
//!   each candidate costs two subtractions, a squared distance, a table lookup and a
//!   multiply-add.

use crate::beam::ParallelBeam;
use crate::footprint::PixelFootprint;
use crate::grid::BccGrid;
use glam::DVec3;
use rayon::prelude::*;
use std::ops::Range;
use std::sync::atomic::{AtomicU32, Ordering};

/// Where the blobs of a grid land on the detector of one view: (u, v) in pixels is affine
/// in the lattice index k (world point Δβ·k).
#[derive(Debug, Clone, Copy)]
pub(crate) struct ViewProjection {
    au: DVec3,
    av: DVec3,
    bu: f64,
    bv: f64,
}

impl ViewProjection {
    /// The projection of `view` of `beam` for a lattice of spacing `spacing`.
    pub(crate) fn new(beam: &ParallelBeam, view: usize, spacing: f64) -> Self {
        let (u, v) = beam.frame(view);
        let px = beam.pixel();
        let c = beam.centre();
        ViewProjection {
            au: u * (spacing / px),
            av: v * (spacing / px),
            bu: -c.dot(u) / px + (beam.width() as f64 - 1.0) / 2.0,
            bv: -c.dot(v) / px + (beam.height() as f64 - 1.0) / 2.0,
        }
    }

    /// Calls `f(j, u, v)` for every blob j of the grid's layers `layers`, in dense-index
    /// order, with (u, v) its detector coordinates in pixels: the row start from the
    /// lattice index, then one step of 2Δβ along the row per blob. Every kernel walks the
    /// blobs through this one function, so they all see the same f32 coordinates.
    #[inline(always)]
    pub(crate) fn for_each_blob(
        &self,
        grid: &BccGrid,
        layers: Range<usize>,
        mut f: impl FnMut(usize, f32, f32),
    ) {
        let [n0, n1, _] = grid.dims();
        let lo = grid.lo();
        let (su, sv) = (2.0 * self.au.x, 2.0 * self.av.x);
        for l in layers {
            let kz = i64::from(lo.z) + l as i64;
            let p = kz.rem_euclid(2);
            let kx = (i64::from(lo.x) + p) as f64;
            let by = i64::from(lo.y) + p;
            for my in 0..n1 {
                let k = DVec3::new(kx, (by + 2 * my as i64) as f64, kz as f64);
                let (u0, v0) = (self.au.dot(k) + self.bu, self.av.dot(k) + self.bv);
                let row = (l * n1 + my) * n0;
                for mx in 0..n0 {
                    let m = mx as f64;
                    f(row + mx, (u0 + m * su) as f32, (v0 + m * sv) as f32);
                }
            }
        }
    }
}

/// ⌊x⌋ for |x| < 2⁶³ without a libm call (targets without SSE4.1 have no rounding
/// instruction).
#[inline(always)]
fn floor_i(x: f64) -> i64 {
    let t = x as i64;
    t - i64::from(x < t as f64)
}

/// ⌈x⌉ for |x| < 2⁶³, as [`floor_i`].
#[inline(always)]
fn ceil_i(x: f64) -> i64 {
    let t = x as i64;
    t + i64::from(x > t as f64)
}

/// The detector of a view as the kernels see it.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Detector {
    pub(crate) width: usize,
    pub(crate) height: usize,
}

/// Calls `f(pixel, w)` for every detector pixel (index i + W·k) whose centre lies within
/// the footprint's radius of (u, v), with w = p(s) (possibly 0 at the rim): the
/// voxel-driven splat of one blob, and read backwards its matched gather.
#[inline(always)]
pub(crate) fn splat(
    fp: &PixelFootprint<'_>,
    det: Detector,
    u: f32,
    v: f32,
    mut f: impl FnMut(usize, f32),
) {
    let r = fp.radius();
    let (uf, vf) = (f64::from(u), f64::from(v));
    let i0 = ceil_i(uf - r).max(0);
    let i1 = floor_i(uf + r).min(det.width as i64 - 1);
    let k0 = ceil_i(vf - r).max(0);
    let k1 = floor_i(vf + r).min(det.height as i64 - 1);
    if i0 > i1 || k0 > k1 {
        return;
    }
    let (i0, i1, k0, k1) = (i0 as usize, i1 as usize, k0 as usize, k1 as usize);
    for k in k0..=k1 {
        let dv = k as f32 - v;
        let dv2 = dv * dv;
        let base = k * det.width;
        for i in i0..=i1 {
            let du = i as f32 - u;
            f(base + i, fp.weight(du * du + dv2));
        }
    }
}

/// [`splat`] of weight × `c` into `image` (W·H values), one row slice at a time.
#[inline(always)]
pub(crate) fn splat_into(
    fp: &PixelFootprint<'_>,
    det: Detector,
    u: f32,
    v: f32,
    c: f32,
    image: &mut [f32],
) {
    let r = fp.radius();
    let (uf, vf) = (f64::from(u), f64::from(v));
    let i0 = ceil_i(uf - r).max(0);
    let i1 = floor_i(uf + r).min(det.width as i64 - 1);
    let k0 = ceil_i(vf - r).max(0);
    let k1 = floor_i(vf + r).min(det.height as i64 - 1);
    if i0 > i1 || k0 > k1 {
        return;
    }
    let (i0, i1, k0, k1) = (i0 as usize, i1 as usize, k0 as usize, k1 as usize);
    for k in k0..=k1 {
        let dv = k as f32 - v;
        let dv2 = dv * dv;
        let row = &mut image[k * det.width + i0..=k * det.width + i1];
        for (i, px) in (i0..=i1).zip(row) {
            let du = i as f32 - u;
            *px += fp.weight(du * du + dv2) * c;
        }
    }
}

/// `values` (one per blob, dense order) cut into the blobs of each layer chunk.
fn split_layers<'a>(
    values: &'a mut [u32],
    chunks: &[Range<usize>],
    layer_len: usize,
) -> Vec<&'a mut [u32]> {
    let mut rest = values;
    let mut parts = Vec::with_capacity(chunks.len());
    for layers in chunks {
        let (head, tail) = rest.split_at_mut(layers.len() * layer_len);
        parts.push(head);
        rest = tail;
    }
    parts
}

/// Per-task scratch of the row kernel: the members of one row (bin position, weight).
#[derive(Debug, Default)]
pub(crate) struct RowScratch {
    members: Vec<(u32, f32)>,
}

/// The blobs of one view sorted into unit detector cells, with their projected centres
/// and a working copy of their coefficients in the same order (see the module doc).
///
/// Cell (x, y) holds the blobs with `round(u) = x − pad`, `round(v) = y − pad`; blobs
/// whose cell lies beyond the padded detector touch no ray and are left out. Memory: 20
/// bytes per blob plus one u32 per cell and layer chunk.
#[derive(Debug)]
pub(crate) struct ViewBins {
    /// Cells beyond the detector on every side: floor(radius + 0.5).
    pad: usize,
    cw: usize,
    ch: usize,
    /// First bin position of every cell, and the total at the end.
    start: Vec<u32>,
    /// u and v of every binned blob, as the bits of an f32 (two arrays, so the row kernel
    /// loads each with one instruction).
    u: Vec<AtomicU32>,
    v: Vec<AtomicU32>,
    value: Vec<AtomicU32>,
    /// Bin position of every blob, or `u32::MAX`.
    pos: Vec<u32>,
    /// Per layer chunk: cell counts, then running positions.
    cursors: Vec<Vec<u32>>,
    chunks: Vec<Range<usize>>,
    /// Per cell-row offset dy in −pad..=pad: the cell-column half-width of the candidates.
    half: Vec<usize>,
}

impl ViewBins {
    /// Empty bins for `grid` on detector `det` with blob radius `radius` pixels.
    pub(crate) fn new(grid: &BccGrid, det: Detector, radius: f64) -> Self {
        let pad = (radius + 0.5).floor() as usize;
        let (cw, ch) = (det.width + 2 * pad, det.height + 2 * pad);
        // Cell row dy holds v within 0.5 of k + dy; the nearest of them is
        // max(0, |dy| − 0.5) away, leaving a half-chord hu; cell columns within hu + 0.5.
        let half = (0..=2 * pad)
            .map(|t| {
                let dy = (t as f64 - pad as f64).abs();
                let dv = (dy - 0.5).max(0.0);
                let hu = (radius * radius - dv * dv).max(0.0).sqrt();
                ((hu + 0.5).floor() as usize).min(pad)
            })
            .collect();
        let layers = grid.dims()[2];
        let tasks = (4 * rayon::current_num_threads()).clamp(1, layers);
        let chunks = (0..tasks)
            .map(|t| (t * layers / tasks)..((t + 1) * layers / tasks))
            .filter(|r| !r.is_empty())
            .collect::<Vec<_>>();
        let n = grid.len();
        ViewBins {
            pad,
            cw,
            ch,
            start: vec![0; cw * ch + 1],
            u: (0..n).map(|_| AtomicU32::new(0)).collect(),
            v: (0..n).map(|_| AtomicU32::new(0)).collect(),
            value: (0..n).map(|_| AtomicU32::new(0)).collect(),
            pos: vec![u32::MAX; n],
            cursors: chunks.iter().map(|_| vec![0; cw * ch]).collect(),
            chunks,
            half,
        }
    }

    #[inline(always)]
    fn cell(&self, u: f32, v: f32) -> Option<usize> {
        if !(u.is_finite() && v.is_finite()) {
            return None;
        }
        let x = floor_i(f64::from(u) + 0.5) + self.pad as i64;
        let y = floor_i(f64::from(v) + 0.5) + self.pad as i64;
        if x >= 0 && y >= 0 && x < self.cw as i64 && y < self.ch as i64 {
            Some(y as usize * self.cw + x as usize)
        } else {
            None
        }
    }

    /// Sorts the blobs of `grid` as `proj` projects them, copying their coefficients from
    /// `c` (counting sort, parallel over layer chunks). The first pass counts the blobs of
    /// every cell and keeps each blob's cell in `pos`; the second reads it back instead of
    /// computing it again and replaces it by the blob's bin position.
    pub(crate) fn build(&mut self, grid: &BccGrid, proj: &ViewProjection, c: &[f64]) {
        let layer_len = grid.layer_len();
        let mut cursors = std::mem::take(&mut self.cursors);
        let mut pos = std::mem::take(&mut self.pos);
        let this = &*self;
        cursors
            .par_iter_mut()
            .zip(split_layers(&mut pos, &this.chunks, layer_len))
            .zip(&this.chunks)
            .for_each(|((count, pos), layers)| {
                count.fill(0);
                let j0 = layers.start * layer_len;
                proj.for_each_blob(grid, layers.clone(), |j, u, v| {
                    pos[j - j0] = match this.cell(u, v) {
                        Some(cell) => {
                            count[cell] += 1;
                            cell as u32
                        }
                        None => u32::MAX,
                    };
                });
            });
        let mut running = 0u32;
        for cell in 0..self.cw * self.ch {
            self.start[cell] = running;
            for count in cursors.iter_mut() {
                let n = count[cell];
                count[cell] = running;
                running += n;
            }
        }
        let cells = self.cw * self.ch;
        self.start[cells] = running;
        let this = &*self;
        cursors
            .par_iter_mut()
            .zip(split_layers(&mut pos, &this.chunks, layer_len))
            .zip(&this.chunks)
            .for_each(|((cursor, pos), layers)| {
                let j0 = layers.start * layer_len;
                proj.for_each_blob(grid, layers.clone(), |j, u, v| {
                    let cell = pos[j - j0];
                    if cell != u32::MAX {
                        let at = cursor[cell as usize];
                        cursor[cell as usize] += 1;
                        let q = at as usize;
                        this.u[q].store(u.to_bits(), Ordering::Relaxed);
                        this.v[q].store(v.to_bits(), Ordering::Relaxed);
                        this.value[q].store((c[j] as f32).to_bits(), Ordering::Relaxed);
                        pos[j - j0] = at;
                    }
                });
            });
        self.pos = pos;
        self.cursors = cursors;
    }

    /// Copies the working coefficients back into `c` (blobs outside the view keep theirs).
    pub(crate) fn write_back(&self, c: &mut [f64]) {
        c.par_iter_mut()
            .zip(&self.pos)
            .with_min_len(4096)
            .for_each(|(cj, &p)| {
                if p != u32::MAX {
                    *cj = f64::from(f32::from_bits(
                        self.value[p as usize].load(Ordering::Relaxed),
                    ));
                }
            });
    }

    /// The candidate runs of the ray through pixel (i, k): one range of bin positions per
    /// cell row within the radius.
    #[inline(always)]
    fn runs(&self, i: usize, k: usize) -> impl Iterator<Item = Range<usize>> + '_ {
        self.half.iter().enumerate().map(move |(t, &hx)| {
            // cell row k + t − pad in padded coordinates is k + t
            let row = (k + t) * self.cw;
            let a = row + i + self.pad - hx;
            let b = row + i + self.pad + hx + 1;
            self.start[a] as usize..self.start[b] as usize
        })
    }

    /// The Kaczmarz step of theory §5 for the ray through pixel (i, k) with measurement y:
    /// `c_j ← c_j + λ (y − Σ a c)/(Σ a²) a_j` on the working coefficients. One pass over
    /// the candidates accumulates Σ a c and Σ a² (non-members weigh exactly 0) and keeps
    /// the members; a second pass over the members updates them. Rays whose members
    /// differ from every other running ray's may run concurrently (reading another ray's
    /// member as a candidate of weight 0 is harmless: the loads are atomic).
    #[inline]
    pub(crate) fn kaczmarz(
        &self,
        fp: &PixelFootprint<'_>,
        i: usize,
        k: usize,
        y: f64,
        lambda: f64,
        s: &mut RowScratch,
    ) {
        let total: usize = self.runs(i, k).map(|r| r.len()).sum();
        if s.members.len() < total {
            s.members.resize(total, (0, 0.0));
        }
        let (fi, fk) = (i as f32, k as f32);
        let mut n = 0;
        let mut dot = 0.0f32;
        let mut norm = 0.0f32;
        for run in self.runs(i, k) {
            let us = &self.u[run.clone()];
            let vs = &self.v[run.clone()];
            let cs = &self.value[run.clone()];
            for (q, ((u, v), c)) in run.zip(us.iter().zip(vs).zip(cs)) {
                let du = fi - f32::from_bits(u.load(Ordering::Relaxed));
                let dv = fk - f32::from_bits(v.load(Ordering::Relaxed));
                let w = fp.weight(du * du + dv * dv);
                dot += w * f32::from_bits(c.load(Ordering::Relaxed));
                norm += w * w;
                // branch-free compaction: always write, advance only for members
                s.members[n] = (q as u32, w);
                n += usize::from(w > 0.0);
            }
        }
        if norm <= 0.0 {
            return;
        }
        let delta = (lambda * (y - f64::from(dot)) / f64::from(norm)) as f32;
        for &(q, a) in &s.members[..n] {
            let cell = &self.value[q as usize];
            let c = f32::from_bits(cell.load(Ordering::Relaxed));
            cell.store((c + delta * a).to_bits(), Ordering::Relaxed);
        }
    }
}
