//! The voxel-data model of theory §5 ("from GMAN to SMAN"): one equation per voxel,
//! `y_i = v(x_i) = Σ_j b(|x_i − p_j|) c_j`, the measurement being the voxel's value.

use crate::error::ArtError;
use crate::grid::BccGrid;
use crate::system::{Entries, LinearSystem, Order, Schedule, SplitMix};
use crate::voxels::VoxelData;
use luz_blob::{Blob, BlobTable};

/// Restriction of the reconstruction to a band around the surface (DESIGN: "ART can solve
/// only the band of coefficients that influences the surface").
///
/// The surface voxels are those whose class (`value ≥ threshold`) differs from one of their
/// six neighbours (outside the volume counts as below the threshold). The equations are
/// the voxels within Chebyshev distance `width` of a surface voxel; the unknowns are the
/// blobs whose support holds at least one equation voxel. Every other blob keeps its
/// initial value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Band {
    /// Segmentation threshold.
    pub threshold: f64,
    /// Half-width of the band in voxels.
    pub width: usize,
}

/// The voxel-data system (theory §5).
///
/// ART schedule: the voxels are cut into z-slabs thick enough (more than 2a) that two
/// slabs with one slab between them share no blob; even slabs form one phase and odd slabs
/// the next, so slabs run in parallel and the result is that of one sequential order.
/// [`Order`] orders the voxels inside each slab: raster, a seeded shuffle, or the 64
/// interleaved sub-grids `(x, y, z) mod 4` one after the other (`Spread`).
#[derive(Debug, Clone)]
pub struct VoxelSystem<'a> {
    data: VoxelData<'a>,
    grid: BccGrid,
    blob: Blob,
    table: BlobTable,
    /// Voxel index of each equation, ascending.
    equations: Vec<u32>,
    /// Equation of each voxel (u32::MAX if none), only in band mode.
    equation_of: Option<Vec<u32>>,
    y: Vec<f64>,
    active: Option<Vec<bool>>,
    active_count: usize,
}

impl<'a> VoxelSystem<'a> {
    /// The system for `data` with unknowns on `grid` and blob `blob`, over every voxel or
    /// only a [`Band`]. Fails if the volume has more than 2³² voxels or the band is empty
    /// (no voxel crosses the threshold).
    pub fn new(
        data: VoxelData<'a>,
        grid: BccGrid,
        blob: Blob,
        band: Option<Band>,
    ) -> Result<Self, ArtError> {
        let n = data.values().len();
        if n >= u32::MAX as usize || grid.len() >= u32::MAX as usize {
            return Err(ArtError::TooLarge {
                count: n.max(grid.len()) as u128,
                limit: u32::MAX as u128,
            });
        }
        let table = BlobTable::new(&blob, 4096)?;
        let (equations, equation_of) = match band {
            None => ((0..n as u32).collect(), None),
            Some(b) => {
                if !b.threshold.is_finite() {
                    return Err(ArtError::BadParameter {
                        name: "band threshold",
                        value: b.threshold.to_string(),
                        rule: "must be finite",
                    });
                }
                let mask = band_mask(&data, b);
                let eqs: Vec<u32> = (0..n as u32).filter(|&i| mask[i as usize]).collect();
                if eqs.is_empty() {
                    return Err(ArtError::Empty(
                        "no voxel crosses the band threshold: the volume has no surface",
                    ));
                }
                let mut of = vec![u32::MAX; n];
                for (e, &v) in eqs.iter().enumerate() {
                    of[v as usize] = e as u32;
                }
                (eqs, Some(of))
            }
        };
        let y = equations
            .iter()
            .map(|&v| f64::from(data.values()[v as usize]))
            .collect();
        let mut system = VoxelSystem {
            data,
            grid,
            blob,
            table,
            equations,
            equation_of,
            y,
            active: None,
            active_count: grid.len(),
        };
        if band.is_some() {
            let mut active = vec![false; grid.len()];
            for &v in &system.equations {
                let x = system.voxel_centre(v as usize);
                grid.for_each_within(x, blob.a(), |j, _| active[j] = true);
            }
            system.active_count = active.iter().filter(|&&a| a).count();
            system.active = Some(active);
        }
        Ok(system)
    }

    fn voxel_centre(&self, v: usize) -> glam::DVec3 {
        let [nx, ny, _] = self.data.dims();
        self.data.centre(v % nx, (v / nx) % ny, v / (nx * ny))
    }

    /// The grid of unknowns.
    pub fn grid(&self) -> &BccGrid {
        &self.grid
    }

    /// The blob.
    pub fn blob(&self) -> &Blob {
        &self.blob
    }

    /// Voxel index of every equation.
    pub fn equation_voxels(&self) -> &[u32] {
        &self.equations
    }

    /// Number of unknowns solved for.
    pub fn active_count(&self) -> usize {
        self.active_count
    }

    /// theory §5 initialisation: c_j = Σ_i b_ij y_i / Σ_i b_ij over **every** voxel i in blob
    /// j's support (band or not). With `scaled`, each value is divided by the lattice sum
    /// `S = ρ ∫b` (ρ the bcc density; Σ_j b(x − p_j) ≈ S everywhere when the parameter
    /// relation holds), so that the initial expansion reproduces flat regions of the data,
    /// `A c ≈ y`, instead of `S·y`. Blobs whose support holds no voxel get 0.
    pub fn weighted_average(&self, scaled: bool) -> Vec<f64> {
        use rayon::prelude::*;
        let s = if scaled {
            self.blob.integral() / (4.0 * self.grid.spacing().powi(3))
        } else {
            1.0
        };
        (0..self.grid.len())
            .into_par_iter()
            .map(|j| {
                let mut num = 0.0;
                let mut den = 0.0;
                self.for_each_voxel_near(j, |v, w| {
                    num += w * f64::from(self.data.values()[v]);
                    den += w;
                });
                if den > 0.0 { num / den / s } else { 0.0 }
            })
            .collect()
    }

    /// Calls f(voxel index, b(|x_v − p_j|)) for every voxel within a of blob j.
    fn for_each_voxel_near(&self, j: usize, mut f: impl FnMut(usize, f64)) {
        let p = self.grid.point(j);
        let a = self.blob.a();
        let [nx, ny, nz] = self.data.dims();
        let o = self.data.origin();
        let s = self.data.spacing();
        let lo = ((p - a - o) / s).ceil().max(glam::DVec3::ZERO);
        let hi = ((p + a - o) / s).floor();
        let n = glam::DVec3::new(nx as f64 - 1.0, ny as f64 - 1.0, nz as f64 - 1.0);
        let hi = hi.min(n);
        if lo.x > hi.x || lo.y > hi.y || lo.z > hi.z {
            return;
        }
        let (x0, y0, z0) = (lo.x as usize, lo.y as usize, lo.z as usize);
        let (x1, y1, z1) = (hi.x as usize, hi.y as usize, hi.z as usize);
        for z in z0..=z1 {
            let dz = o.z + s.z * z as f64 - p.z;
            for y in y0..=y1 {
                let dy = o.y + s.y * y as f64 - p.y;
                let dyz = dy * dy + dz * dz;
                let row = nx * (y + ny * z);
                for x in x0..=x1 {
                    let dx = o.x + s.x * x as f64 - p.x;
                    let w = self.table.value_r2(dx * dx + dyz);
                    if w != 0.0 {
                        f(row + x, w);
                    }
                }
            }
        }
    }

    fn slab_thickness(&self) -> usize {
        (2.0 * self.blob.a() / self.data.spacing().z).ceil() as usize + 1
    }
}

impl LinearSystem for VoxelSystem<'_> {
    fn unknowns(&self) -> usize {
        self.grid.len()
    }

    fn measurements(&self) -> &[f64] {
        &self.y
    }

    fn row(&self, i: usize, out: &mut Entries) {
        out.clear();
        let x = self.voxel_centre(self.equations[i] as usize);
        self.grid.for_each_within(x, self.blob.a(), |j, r2| {
            let w = self.table.value_r2(r2);
            if w != 0.0 {
                out.push((j as u32, w));
            }
        });
    }

    fn column(&self, j: usize, out: &mut Entries) {
        out.clear();
        match &self.equation_of {
            None => self.for_each_voxel_near(j, |v, w| out.push((v as u32, w))),
            Some(of) => self.for_each_voxel_near(j, |v, w| {
                let e = of[v];
                if e != u32::MAX {
                    out.push((e, w));
                }
            }),
        }
    }

    fn is_active(&self, j: usize) -> bool {
        self.active.as_ref().is_none_or(|a| a[j])
    }

    fn schedule(&self, order: Order) -> Schedule {
        let [nx, ny, _] = self.data.dims();
        let plane = (nx * ny) as u32;
        let t = self.slab_thickness() as u32;
        let mut slabs: Vec<Vec<u32>> = Vec::new();
        for (e, &v) in self.equations.iter().enumerate() {
            let s = (v / plane / t) as usize;
            if slabs.len() <= s {
                slabs.resize_with(s + 1, Vec::new);
            }
            slabs[s].push(e as u32);
        }
        for (s, slab) in slabs.iter_mut().enumerate() {
            match order {
                Order::Sequential => {}
                Order::Random { seed } => {
                    SplitMix(seed ^ (s as u64).wrapping_mul(0xA24B_AED4_963E_E407)).shuffle(slab)
                }
                Order::Spread => {
                    let rev = [0u32, 2, 1, 3];
                    let key = |e: u32| {
                        let v = self.equations[e as usize] as usize;
                        let (x, y, z) = (v % nx, (v / nx) % ny, v / (nx * ny));
                        rev[x % 4] + 4 * rev[y % 4] + 16 * rev[z % 4]
                    };
                    slab.sort_by_key(|&e| (key(e), e));
                }
            }
        }
        let mut even = Vec::new();
        let mut odd = Vec::new();
        for (s, slab) in slabs.into_iter().enumerate() {
            if slab.is_empty() {
                continue;
            }
            if s % 2 == 0 {
                even.push(slab);
            } else {
                odd.push(slab);
            }
        }
        vec![even, odd]
    }
}

/// The band of [`Band`]: surface voxels dilated by `width` in the Chebyshev metric
/// (separable 1D dilations along x, y, z).
fn band_mask(data: &VoxelData<'_>, band: Band) -> Vec<bool> {
    let [nx, ny, nz] = data.dims();
    let v = data.values();
    let inside = |x: i64, y: i64, z: i64| -> bool {
        if x < 0 || y < 0 || z < 0 || x >= nx as i64 || y >= ny as i64 || z >= nz as i64 {
            return 0.0 >= band.threshold;
        }
        f64::from(v[x as usize + nx * (y as usize + ny * z as usize)]) >= band.threshold
    };
    let mut mask = vec![false; v.len()];
    for z in 0..nz as i64 {
        for y in 0..ny as i64 {
            for x in 0..nx as i64 {
                let c = inside(x, y, z);
                let differs = [
                    (1, 0, 0),
                    (-1, 0, 0),
                    (0, 1, 0),
                    (0, -1, 0),
                    (0, 0, 1),
                    (0, 0, -1),
                ]
                .iter()
                .any(|&(dx, dy, dz)| inside(x + dx, y + dy, z + dz) != c);
                mask[x as usize + nx * (y as usize + ny * z as usize)] = differs;
            }
        }
    }
    let w = band.width;
    for (stride, len, lines) in [
        (1, nx, (0..ny * nz).map(|l| l * nx).collect::<Vec<_>>()),
        (
            nx,
            ny,
            (0..nz)
                .flat_map(|z| (0..nx).map(move |x| x + nx * ny * z))
                .collect(),
        ),
        (nx * ny, nz, (0..nx * ny).collect()),
    ] {
        let mut line = vec![false; len];
        for start in lines {
            for (k, l) in line.iter_mut().enumerate() {
                *l = mask[start + k * stride];
            }
            // distance to the nearest set cell, forward then backward
            let mut last: Option<usize> = None;
            let mut dist = vec![usize::MAX; len];
            for k in 0..len {
                if line[k] {
                    last = Some(k);
                }
                if let Some(l) = last {
                    dist[k] = k - l;
                }
            }
            last = None;
            for k in (0..len).rev() {
                if line[k] {
                    last = Some(k);
                }
                if let Some(l) = last {
                    dist[k] = dist[k].min(l - k);
                }
                mask[start + k * stride] = dist[k] <= w;
            }
        }
    }
    mask
}
