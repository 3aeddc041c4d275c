//! Chunked tracking: a volume cut into blocks, each tracked with a halo, and the pieces
//! stitched by global vertex keys into the surface the whole volume gives (theory §1,
//! §4.6). The same code serves volumes in memory ([`track_in_chunks`] on a
//! [`Volume`]), volumes read block by block ([`BlockSource`]) and schedulers that run the
//! tasks elsewhere (the Python package's `luz.dask` runs [`track_piece`] on its workers
//! and [`stitch`] on the pieces).
//!
//! ```
//! use luz_pipeline::chunks::{ChunkSettings, track_in_chunks};
//! use luz_pipeline::{Method, SurfaceKind};
//! use luz_surface::{Connectivity, Phantom, PhantomKind};
//!
//! let gray = Phantom::new(PhantomKind::Torus, 41)?.gray()?;
//! let settings = ChunkSettings::for_volume(&gray, None, Method::Gman(None),
//!     SurfaceKind::Voxel, Connectivity::Six)?;
//! let (binary, _) = luz_surface::segment(&gray, None)?;
//! let whole = luz_surface::track(&binary, Connectivity::Six)?;
//! let chunked = track_in_chunks(&gray, 16, &settings, &|_, _| {})?;
//! assert_eq!(chunked.mesh.quads.len(), whole.quads.len());
//! assert_eq!(chunked.mesh.euler(), whole.euler());
//! # Ok::<(), luz_pipeline::PipelineError>(())
//! ```

mod halo;
mod keys;
mod piece;
mod plan;
mod stitch;

pub use halo::{halo_for, placement_halo};
pub use keys::{KEY_AXIS_BITS, MAX_SIDE, key_corner, vertex_keys};
pub use piece::{Block, ChunkSettings, Piece, track_piece};
pub use plan::{ChunkPlan, MAX_CHUNKS, MIN_CHUNK, Region, Task};
pub use stitch::stitch;

use crate::error::Result;
use crate::method::Method;
use crate::surface::SurfaceKind;
use glam::DVec3;
use luz_surface::{AnyVolume, Connectivity, QuadMesh, Volume, Voxel, VoxelFile, threshold_for};
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Bytes per voxel a task holds besides its values: the segmentation (1) and the f32 gray
/// levels (4).
pub const TASK_BYTES_PER_VOXEL: usize = 5;

/// A volume that gives its blocks one at a time: in memory, or read from a file region by
/// region, so a volume larger than memory is tracked with only the tasks' blocks in it.
pub trait BlockSource: Sync {
    /// Voxels per axis (z, y, x).
    fn shape(&self) -> [usize; 3];
    /// Spacing (x, y, z) of the world placement.
    fn spacing(&self) -> DVec3;
    /// Origin (x, y, z), the world centre of voxel (0, 0, 0).
    fn origin(&self) -> DVec3;
    /// Bytes per voxel of its values.
    fn voxel_bytes(&self) -> usize;
    /// The smallest and largest finite value of the whole source
    /// ([`luz_surface::finite_range`]; NaN, NaN when there is none).
    fn finite_range(&self) -> Result<(f64, f64)>;
    /// The voxels of `region` segmented by `settings` (object iff value ≥ threshold) and,
    /// when the settings have a gray range, their gray levels ([`luz_surface::finite_f32`]
    /// on that range).
    fn block(&self, region: &Region, settings: &ChunkSettings) -> Result<Block>;
}

impl<T: Voxel> BlockSource for Volume<T> {
    fn shape(&self) -> [usize; 3] {
        let [x, y, z] = self.dims();
        [z, y, x]
    }
    fn spacing(&self) -> DVec3 {
        Volume::spacing(self)
    }
    fn origin(&self) -> DVec3 {
        Volume::origin(self)
    }
    fn voxel_bytes(&self) -> usize {
        T::TYPE.size()
    }
    fn finite_range(&self) -> Result<(f64, f64)> {
        Ok(self.min_max())
    }
    fn block(&self, region: &Region, settings: &ChunkSettings) -> Result<Block> {
        let (lo, hi) = (region.lo, region.hi);
        let data = self.data();
        let view = data.slice_each_axis(|axis| {
            let a = axis.axis.index();
            ndarray::Slice::from(lo[a]..hi[a])
        });
        let t = settings.threshold;
        let binary = Volume::new(view.map(|&v| Into::<f64>::into(v) >= t))?;
        let gray = match settings.gray_range {
            Some(range) => Some(Volume::new(
                view.map(|&v| luz_surface::finite_f32(v.into(), range)),
            )?),
            None => None,
        };
        Ok(Block { binary, gray })
    }
}

/// `$e` with `$v` bound to the typed volume inside an [`AnyVolume`].
macro_rules! typed {
    ($volume:expr, $v:ident => $e:expr) => {
        match $volume {
            AnyVolume::U8($v) => $e,
            AnyVolume::U16($v) => $e,
            AnyVolume::I16($v) => $e,
            AnyVolume::F32($v) => $e,
            AnyVolume::F64($v) => $e,
        }
    };
}

/// A volume of the type its file held gives its blocks in that type: no converted copy of
/// the whole volume is made.
impl BlockSource for AnyVolume {
    fn shape(&self) -> [usize; 3] {
        typed!(self, v => BlockSource::shape(v))
    }
    fn spacing(&self) -> DVec3 {
        AnyVolume::spacing(self)
    }
    fn origin(&self) -> DVec3 {
        AnyVolume::origin(self)
    }
    fn voxel_bytes(&self) -> usize {
        self.voxel_type().size()
    }
    fn finite_range(&self) -> Result<(f64, f64)> {
        Ok(self.min_max())
    }
    fn block(&self, region: &Region, settings: &ChunkSettings) -> Result<Block> {
        typed!(self, v => v.block(region, settings))
    }
}

/// A file read in place gives each block from its own read of the file: only the blocks
/// of the running tasks are in memory, never the volume.
impl BlockSource for VoxelFile {
    fn shape(&self) -> [usize; 3] {
        let [x, y, z] = self.dims();
        [z, y, x]
    }
    fn spacing(&self) -> DVec3 {
        VoxelFile::spacing(self)
    }
    fn origin(&self) -> DVec3 {
        VoxelFile::origin(self)
    }
    fn voxel_bytes(&self) -> usize {
        self.voxel_type().size()
    }
    fn finite_range(&self) -> Result<(f64, f64)> {
        Ok(VoxelFile::finite_range(self)?)
    }
    fn block(&self, region: &Region, settings: &ChunkSettings) -> Result<Block> {
        let xyz = |p: [usize; 3]| [p[2], p[1], p[0]];
        let part = self.read_region(xyz(region.lo), xyz(region.hi))?;
        let whole = Region {
            lo: [0; 3],
            hi: [0, 1, 2].map(|a| region.hi[a] - region.lo[a]),
        };
        part.block(&whole, settings)
    }
}

impl ChunkSettings {
    /// [`ChunkSettings::for_source`] on a volume of the type its file held.
    pub fn for_any(
        volume: &AnyVolume,
        threshold: Option<f64>,
        method: Method,
        surface: SurfaceKind,
        connectivity: Connectivity,
    ) -> Result<Self> {
        Self::for_source(volume, threshold, method, surface, connectivity)
    }

    /// [`ChunkSettings::for_source`] on a volume in memory.
    pub fn for_volume<T: Voxel>(
        volume: &Volume<T>,
        threshold: Option<f64>,
        method: Method,
        surface: SurfaceKind,
        connectivity: Connectivity,
    ) -> Result<Self> {
        Self::for_source(volume, threshold, method, surface, connectivity)
    }

    /// The settings luz's in-memory run uses on `source`: the threshold rule (theory §1:
    /// `threshold`, or midway in the finite range), and the gray range the estimators
    /// normalise by (f32, as the in-memory gray levels are), unless `method` reads no gray
    /// level (face-average on the voxel surface). A volume without finite values, or
    /// without a surface at the threshold, is an error.
    pub fn for_source(
        source: &dyn BlockSource,
        threshold: Option<f64>,
        method: Method,
        surface: SurfaceKind,
        connectivity: Connectivity,
    ) -> Result<Self> {
        let range = source.finite_range()?;
        let threshold = threshold_for(range, threshold)?;
        let reads_gray = !(method == Method::FaceAverage && surface == SurfaceKind::Voxel);
        let gray_range = reads_gray
            .then_some((range.0 as f32 as f64, range.1 as f32 as f64))
            .filter(|r| r.0.is_finite() && r.1.is_finite());
        Ok(ChunkSettings {
            connectivity,
            method,
            surface,
            threshold,
            gray_range,
        })
    }
}

/// A surface tracked in chunks.
#[derive(Debug, Clone)]
pub struct Chunked {
    /// The stitched surface, placed in the world by the source's spacing and origin.
    pub mesh: QuadMesh,
    /// Its unit vertex normals.
    pub normals: Vec<DVec3>,
    /// The placement's seconds, summed over the tasks (0 on the voxel surface).
    pub placement_seconds: f64,
    /// How many tasks ran.
    pub tasks: usize,
}

/// Tracks `source` in cubic chunks of `chunk` voxels, each read with the halo the settings
/// need ([`halo_for`]), the tasks in parallel, and stitches the pieces: the surface and
/// normals of the in-memory run (same quads, components and Euler characteristic; vertex
/// positions and normals equal to rounding). `progress(done, total)` is called as tasks
/// finish. Only the blocks of the running tasks are in memory besides the pieces; the
/// largest block is checked against the memory available before any is read.
pub fn track_in_chunks(
    source: &dyn BlockSource,
    chunk: usize,
    settings: &ChunkSettings,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Chunked> {
    let halo = halo_for(&settings.method, settings.surface)?;
    let plan = ChunkPlan::regular(source.shape(), chunk, halo)?;
    plan.check_memory(
        "chunked tracking",
        source.voxel_bytes() + TASK_BYTES_PER_VOXEL,
    )?;
    let estimator = settings.method.estimator()?;
    let tasks: Vec<Task> = plan.tasks().collect();
    let done = AtomicUsize::new(0);
    let pieces = tasks
        .par_iter()
        .map(|task| {
            let block = source.block(&task.block, settings)?;
            let piece = track_piece(&block, task, settings, estimator.as_ref())?;
            progress(done.fetch_add(1, Ordering::Relaxed) + 1, tasks.len());
            Ok(piece)
        })
        .collect::<Result<Vec<Piece>>>()?;
    let piece = Piece::concat(pieces)?;
    let placement_seconds = piece.placement_seconds;
    let (mesh, normals) = stitch(
        piece,
        settings.connectivity,
        source.spacing(),
        source.origin(),
    )?;
    Ok(Chunked {
        mesh,
        normals,
        placement_seconds,
        tasks: tasks.len(),
    })
}
