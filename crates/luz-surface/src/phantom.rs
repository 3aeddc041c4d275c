//! Voxelisation of analytic shapes: binary phantoms by the voxel-centre rule and gray-level
//! (partial-volume) phantoms by supersampling (theory §1).

use crate::error::{Result, SurfaceError};
use crate::shape::{AnalyticShape, Ball, Torus};
use crate::volume::{BinaryVolume, Volume};
use glam::DVec3;
use ndarray::{Array3, Axis};
use rayon::prelude::*;

/// The grid a phantom is voxelised on: dimensions, spacing and origin (world position of
/// the centre of voxel (0, 0, 0)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhantomGrid {
    /// Dimensions `[nx, ny, nz]`.
    pub dims: [usize; 3],
    /// Voxel spacing (x, y, z).
    pub spacing: DVec3,
    /// World position of the centre of voxel (0, 0, 0).
    pub origin: DVec3,
}

impl PhantomGrid {
    /// A grid of `(d + 2·margin)³` unit voxels whose centre is the world origin, where the
    /// by-size shapes ([`crate::Ball::of_size`], [`crate::Torus::of_size`]) are centred.
    /// For odd `d` the world origin is a voxel centre (voxel centres at integer world
    /// coordinates, vertices at half-integers); for even `d` it is a voxel corner. A shape of
    /// size `d` fits the inner `d³` block; the margin is background.
    pub fn for_size(d: usize, margin: usize) -> Result<Self> {
        let n = d
            .checked_add(margin.saturating_mul(2))
            .filter(|&n| n > 0)
            .ok_or(SurfaceError::BadParameter {
                name: "size",
                value: d.to_string(),
                rule: "size + 2*margin must be between 1 and usize::MAX",
            })?;
        crate::io::check_memory([n, n, n], 1)?;
        let o = -((n - 1) as f64) / 2.0;
        Ok(PhantomGrid {
            dims: [n, n, n],
            spacing: DVec3::ONE,
            origin: DVec3::splat(o),
        })
    }

    /// World position of the centre of voxel `(x, y, z)`.
    pub fn centre(&self, x: usize, y: usize, z: usize) -> DVec3 {
        self.origin + self.spacing * DVec3::new(x as f64, y as f64, z as f64)
    }

    fn check(&self) -> Result<()> {
        crate::volume::check_spacing(self.spacing)?;
        crate::volume::check_origin(self.origin)?;
        if self.dims.contains(&0) {
            return Err(SurfaceError::BadDims {
                dims: self.dims,
                rule: "every dimension must be at least 1".into(),
            });
        }
        crate::io::check_memory(self.dims, 4)
    }
}

/// Binary phantom (theory §1): a voxel is object iff its **centre** lies in the closed solid.
/// Runs in parallel over z slices.
pub fn voxelize<S: AnalyticShape + ?Sized>(shape: &S, grid: &PhantomGrid) -> Result<BinaryVolume> {
    grid.check()?;
    let [nx, ny, nz] = grid.dims;
    let mut data = Array3::from_elem((nz, ny, nx), false);
    data.axis_iter_mut(Axis(0))
        .into_par_iter()
        .enumerate()
        .for_each(|(z, mut slice)| {
            for y in 0..ny {
                let row_start = grid.centre(0, y, z);
                for x in 0..nx {
                    let p = DVec3::new(
                        row_start.x + grid.spacing.x * x as f64,
                        row_start.y,
                        row_start.z,
                    );
                    slice[[y, x]] = shape.contains(p);
                }
            }
        });
    Volume::with_geometry(data, grid.spacing, grid.origin)
}

/// Gray-level (partial-volume) phantom: each voxel holds the fraction of its
/// `samples_per_axis³` regularly placed sub-voxel sample points (sub-cell centres) inside
/// the solid, as a scanner's partial-volume sampling gives. Thresholding at 0.5 gives
/// (nearly) the binary phantom of [`voxelize`].
///
/// `samples_per_axis` must be a power of two from 1 to 64 (8 is a good default). Only
/// voxels within half a voxel diagonal of the surface are supersampled, and those by
/// octree refinement on the signed distance, so the cost grows with the surface area.
pub fn voxelize_fraction<S: AnalyticShape + ?Sized>(
    shape: &S,
    grid: &PhantomGrid,
    samples_per_axis: usize,
) -> Result<Volume<f32>> {
    grid.check()?;
    if !(samples_per_axis.is_power_of_two() && samples_per_axis <= 64) {
        return Err(SurfaceError::BadParameter {
            name: "samples_per_axis",
            value: samples_per_axis.to_string(),
            rule: "must be a power of two from 1 to 64",
        });
    }
    let levels = samples_per_axis.trailing_zeros();
    let total = (samples_per_axis * samples_per_axis * samples_per_axis) as f64;
    let [nx, ny, nz] = grid.dims;
    let half = grid.spacing / 2.0;
    let mut data = Array3::from_elem((nz, ny, nx), 0.0f32);
    data.axis_iter_mut(Axis(0))
        .into_par_iter()
        .enumerate()
        .for_each(|(z, mut slice)| {
            for y in 0..ny {
                for x in 0..nx {
                    let c = grid.centre(x, y, z);
                    let count = inside_samples(shape, c, half, levels);
                    slice[[y, x]] = (count as f64 / total) as f32;
                }
            }
        });
    Volume::with_geometry(data, grid.spacing, grid.origin)
}

/// Number of the `8^levels` sub-cell-centre samples of the box `centre ± half` that lie in
/// the shape, refining only boxes the signed distance cannot decide.
fn inside_samples<S: AnalyticShape + ?Sized>(
    shape: &S,
    centre: DVec3,
    half: DVec3,
    levels: u32,
) -> u64 {
    if levels == 0 {
        return shape.contains(centre) as u64;
    }
    let sd = shape.signed_distance(centre);
    let reach = half.length();
    if sd > reach {
        return 0;
    }
    if sd < -reach {
        return 1u64 << (3 * levels);
    }
    let q = half / 2.0;
    let mut n = 0;
    for dz in [-q.z, q.z] {
        for dy in [-q.y, q.y] {
            for dx in [-q.x, q.x] {
                n += inside_samples(shape, centre + DVec3::new(dx, dy, dz), q, levels - 1);
            }
        }
    }
    n
}

/// The analytic phantoms of luz (theory §1, §4): a ball or a torus of size D, voxelised on a
/// grid of `(D + 2·margin)³` unit voxels centred on the shape.
///
/// This is the one phantom description that every luz command, example and benchmark uses:
/// its binary volume follows the voxel-centre rule, its gray volume is the partial-volume
/// fraction (8³ samples per voxel), and [`Phantom::shape`] gives the analytic normals the
/// errors are measured against. Coordinates: the shape lives in world coordinates centred
/// at the origin; [`Phantom::grid`] maps voxel (0, 0, 0) to `grid.origin`.
///
/// ```
/// use luz_surface::{Phantom, PhantomKind};
/// let torus = Phantom::new(PhantomKind::Torus, 31)?;
/// let volume = torus.binary()?;
/// assert_eq!(volume.dims(), [37, 37, 37]); // 31 + 2·3 margin
/// # Ok::<(), luz_surface::SurfaceError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Phantom {
    /// Ball or torus.
    pub kind: PhantomKind,
    /// Size D: lattice points along the outer diameter.
    pub size: usize,
    /// Torus tube radius r (then R = D/2 − r); `None`: R = D/3, r = D/6.
    pub tube: Option<f64>,
    /// Background voxels on every side.
    pub margin: usize,
}

/// The analytic solid of a [`Phantom`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PhantomKind {
    /// Ball of diameter D (radius D/2).
    Ball,
    /// Torus with axis z and outer diameter D.
    Torus,
}

impl PhantomKind {
    /// The lower-case name (`ball`, `torus`).
    pub fn name(self) -> &'static str {
        match self {
            PhantomKind::Ball => "ball",
            PhantomKind::Torus => "torus",
        }
    }
}

impl std::fmt::Display for PhantomKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for PhantomKind {
    type Err = SurfaceError;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "ball" => Ok(PhantomKind::Ball),
            "torus" => Ok(PhantomKind::Torus),
            _ => Err(SurfaceError::BadParameter {
                name: "phantom",
                value: s.to_string(),
                rule: "must be `ball` or `torus`",
            }),
        }
    }
}

/// The analytic solid of a phantom, as a value (see [`Phantom::shape`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PhantomShape {
    /// A ball.
    Ball(Ball),
    /// A torus.
    Torus(Torus),
}

impl AnalyticShape for PhantomShape {
    fn signed_distance(&self, p: DVec3) -> f64 {
        match self {
            PhantomShape::Ball(b) => b.signed_distance(p),
            PhantomShape::Torus(t) => t.signed_distance(p),
        }
    }
    fn contains(&self, p: DVec3) -> bool {
        match self {
            PhantomShape::Ball(b) => b.contains(p),
            PhantomShape::Torus(t) => t.contains(p),
        }
    }
    fn normal(&self, p: DVec3) -> DVec3 {
        match self {
            PhantomShape::Ball(b) => b.normal(p),
            PhantomShape::Torus(t) => t.normal(p),
        }
    }
}

impl Phantom {
    /// Background voxels around a phantom by default: room for the blobs of a fit, and the
    /// grid that `luz art` and `luz normals` share, so coefficient files apply to both.
    pub const DEFAULT_MARGIN: usize = 3;
    /// Samples per axis of the partial-volume (gray) voxelisation.
    pub const GRAY_SAMPLES: usize = 8;

    /// The phantom `kind` of size `size` with the default tube and margin; the size is
    /// checked at once.
    pub fn new(kind: PhantomKind, size: usize) -> Result<Self> {
        let p = Phantom {
            kind,
            size,
            tube: None,
            margin: Self::DEFAULT_MARGIN,
        };
        p.shape()?;
        Ok(p)
    }

    /// The same phantom with torus tube radius `tube` (an error for a ball).
    pub fn with_tube(self, tube: f64) -> Result<Self> {
        if self.kind == PhantomKind::Ball {
            return Err(SurfaceError::BadParameter {
                name: "tube",
                value: tube.to_string(),
                rule: "applies to the torus only",
            });
        }
        let p = Phantom {
            tube: Some(tube),
            ..self
        };
        p.shape()?;
        Ok(p)
    }

    /// The same phantom with `margin` background voxels on every side.
    pub fn with_margin(self, margin: usize) -> Result<Self> {
        let p = Phantom { margin, ..self };
        p.grid()?;
        Ok(p)
    }

    /// The analytic solid, centred at the world origin.
    pub fn shape(&self) -> Result<PhantomShape> {
        Ok(match (self.kind, self.tube) {
            (PhantomKind::Ball, None) => PhantomShape::Ball(Ball::of_size(self.size)?),
            (PhantomKind::Ball, Some(t)) => {
                return Err(SurfaceError::BadParameter {
                    name: "tube",
                    value: t.to_string(),
                    rule: "applies to the torus only",
                });
            }
            (PhantomKind::Torus, None) => PhantomShape::Torus(Torus::of_size(self.size)?),
            (PhantomKind::Torus, Some(t)) => {
                PhantomShape::Torus(Torus::of_size_with_tube(self.size, t)?)
            }
        })
    }

    /// The voxel grid (`(size + 2·margin)³` unit voxels centred on the origin).
    pub fn grid(&self) -> Result<PhantomGrid> {
        PhantomGrid::for_size(self.size, self.margin)
    }

    /// The binary volume by the voxel-centre rule (theory §1).
    pub fn binary(&self) -> Result<BinaryVolume> {
        voxelize(&self.shape()?, &self.grid()?)
    }

    /// The gray-level (partial-volume) volume: the fraction of each voxel inside the solid,
    /// from [`Phantom::GRAY_SAMPLES`]³ samples, as a scanner would measure it.
    pub fn gray(&self) -> Result<Volume<f32>> {
        voxelize_fraction(&self.shape()?, &self.grid()?, Self::GRAY_SAMPLES)
    }

    /// A short description, e.g. `torus D=61` or `torus D=61 r=8`.
    pub fn label(&self) -> String {
        match self.tube {
            Some(t) => format!("{} D={} r={t}", self.kind, self.size),
            None => format!("{} D={}", self.kind, self.size),
        }
    }
}
