//! The plan of a chunked run: which region of the volume each task owns (its core), and
//! which it reads (the core with the halo around it, clipped to the volume), with every
//! documented limit checked from the shape and the chunk sizes before anything is read.
//!
//! Regions are in array order (z, y, x), the order of a volume's data
//! (`Volume::data()[[z, y, x]]`), NumPy's and Dask's.

use super::keys::MAX_SIDE;
use crate::error::{PipelineError, Result};

/// The most chunks a plan may have: each is a task, and a plan of more (a large volume in
/// chunks of a few voxels) spends its time in scheduling.
pub const MAX_CHUNKS: usize = 1 << 20;

/// The smallest side (voxels) of the region a task owns, unless the volume is smaller:
/// neighbouring chunks smaller than this are merged into one task, whose block with its
/// halo is then at least (32 + 2·halo)³ voxels, so that the halo and the task's overhead
/// do not dominate.
pub const MIN_CHUNK: usize = 32;

const AXES: [&str; 3] = ["z", "y", "x"];

/// A box of voxels `lo ..< hi` per axis (z, y, x).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Region {
    /// First voxel per axis (z, y, x).
    pub lo: [usize; 3],
    /// One past the last voxel per axis (z, y, x).
    pub hi: [usize; 3],
}

impl Region {
    /// Voxels per axis (z, y, x).
    pub fn shape(&self) -> [usize; 3] {
        [0, 1, 2].map(|a| self.hi[a] - self.lo[a])
    }

    /// Whether voxel `p` (z, y, x) lies inside.
    pub fn contains(&self, p: [i64; 3]) -> bool {
        (0..3).all(|a| self.lo[a] as i64 <= p[a] && p[a] < self.hi[a] as i64)
    }

    /// The first voxel as (x, y, z), the order of luz's voxel coordinates.
    pub fn offset_xyz(&self) -> [i64; 3] {
        [self.lo[2] as i64, self.lo[1] as i64, self.lo[0] as i64]
    }
}

/// One task of a plan: the region it owns and the region it reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Task {
    /// Its place in the grid of tasks (z, y, x).
    pub index: [usize; 3],
    /// The voxels whose quads it keeps (a quad belongs to the task owning its inside voxel).
    pub core: Region,
    /// The voxels it reads: the core with the halo on every side, clipped to the volume.
    pub block: Region,
}

/// The tasks of a chunked run over a volume of `shape` voxels (z, y, x).
#[derive(Debug, Clone, PartialEq)]
pub struct ChunkPlan {
    shape: [usize; 3],
    bounds: [Vec<usize>; 3],
    halo: usize,
}

impl ChunkPlan {
    /// A plan over `shape` (z, y, x) voxels cut into `chunks` (the sizes along each axis,
    /// z, y, x: a Dask array's `chunks`), each task read with `halo` voxels around it.
    /// Chunks are merged with their neighbours into tasks of at least `min_chunk` voxels
    /// per axis (the whole axis when it is shorter), never split.
    ///
    /// Errors, named after `array`: a side of 0 or over [`MAX_SIDE`], chunk sizes that are
    /// 0 or do not sum to the side, more than [`MAX_CHUNKS`] chunks, `min_chunk` = 0.
    pub fn new(
        shape: [usize; 3],
        chunks: &[Vec<usize>; 3],
        halo: usize,
        min_chunk: usize,
    ) -> Result<Self> {
        let [z, y, x] = shape;
        if shape.contains(&0) {
            return Err(PipelineError::invalid(
                "array",
                format!("shape ({z}, {y}, {x})"),
                "every side must be >= 1 voxel",
            ));
        }
        if let Some(a) = shape.iter().position(|&n| n > MAX_SIDE) {
            return Err(PipelineError::over_limit(
                "array",
                format!("shape ({z}, {y}, {x})"),
                format!(
                    "its {} side of {} voxels is over the limit of {MAX_SIDE} (2^19 - 1: the \
                     vertex keys that stitch the chunks pack a corner index of 19 bits per axis)",
                    AXES[a], shape[a]
                ),
            ));
        }
        for (a, c) in chunks.iter().enumerate() {
            if c.contains(&0) || c.iter().sum::<usize>() != shape[a] {
                return Err(PipelineError::invalid(
                    "array",
                    format!(
                        "chunks of axis {} ({} sizes summing to {})",
                        AXES[a],
                        c.len(),
                        c.iter().sum::<usize>()
                    ),
                    format!(
                        "must cover its side of {} voxels with positive sizes",
                        shape[a]
                    ),
                ));
            }
        }
        let count = chunks.iter().map(|c| c.len() as u128).product::<u128>();
        if count > MAX_CHUNKS as u128 {
            return Err(PipelineError::over_limit(
                "array",
                format!(
                    "{count} chunks ({} × {} × {})",
                    chunks[0].len(),
                    chunks[1].len(),
                    chunks[2].len()
                ),
                format!(
                    "more than the limit of {MAX_CHUNKS}: every chunk is a task, and the \
                     scheduler would spend its time on them; rechunk to {MIN_CHUNK} voxels \
                     per axis or more"
                ),
            ));
        }
        if min_chunk == 0 {
            return Err(PipelineError::invalid(
                "min_chunk",
                0,
                "must be >= 1 (voxels per axis of a task)",
            ));
        }
        let bounds = [0, 1, 2].map(|a| group(&chunks[a], min_chunk));
        Ok(ChunkPlan {
            shape,
            bounds,
            halo,
        })
    }

    /// A plan over `shape` (z, y, x) in cubic chunks of `chunk` voxels (the last ones
    /// shorter), as [`ChunkPlan::new`] with `min_chunk` = 1.
    pub fn regular(shape: [usize; 3], chunk: usize, halo: usize) -> Result<Self> {
        if chunk == 0 {
            return Err(PipelineError::invalid("chunk", 0, "must be >= 1 voxel"));
        }
        let sizes = shape.map(|n| {
            let mut s = vec![chunk; n / chunk];
            if n % chunk > 0 {
                s.push(n % chunk);
            }
            s
        });
        ChunkPlan::new(shape, &sizes, halo, 1)
    }

    /// The volume's shape (z, y, x).
    pub fn shape(&self) -> [usize; 3] {
        self.shape
    }

    /// The halo (voxels) read around every task.
    pub fn halo(&self) -> usize {
        self.halo
    }

    /// The bounds between tasks per axis (z, y, x): `0, b1, …, n`, each a chunk boundary.
    pub fn bounds(&self) -> &[Vec<usize>; 3] {
        &self.bounds
    }

    /// The number of tasks.
    pub fn len(&self) -> usize {
        self.bounds.iter().map(|b| b.len() - 1).product()
    }

    /// Whether the plan has no task (never: every side is at least one voxel).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The tasks in array order (z slowest, x fastest), the order their pieces are stitched.
    pub fn tasks(&self) -> impl Iterator<Item = Task> + '_ {
        let n = self.bounds.clone().map(|b| b.len() - 1);
        (0..n[0]).flat_map(move |iz| {
            (0..n[1]).flat_map(move |iy| (0..n[2]).map(move |ix| self.task([iz, iy, ix])))
        })
    }

    /// The task at grid `index` (z, y, x).
    pub fn task(&self, index: [usize; 3]) -> Task {
        let lo = [0, 1, 2].map(|a| self.bounds[a][index[a]]);
        let hi = [0, 1, 2].map(|a| self.bounds[a][index[a] + 1]);
        let core = Region { lo, hi };
        let block = Region {
            lo: lo.map(|l| l.saturating_sub(self.halo)),
            hi: [0, 1, 2].map(|a| (hi[a] + self.halo).min(self.shape[a])),
        };
        Task { index, core, block }
    }

    /// The largest block any task reads, voxels per axis (z, y, x).
    pub fn largest_block(&self) -> [usize; 3] {
        [0, 1, 2].map(|a| {
            let core = self.bounds[a]
                .windows(2)
                .map(|w| w[1] - w[0])
                .max()
                .unwrap_or(0);
            (core + 2 * self.halo).min(self.shape[a])
        })
    }

    /// Checks that the largest task's block, at `bytes_per_voxel` bytes (its values and
    /// what the task derives from them), fits in the memory available
    /// ([`luz_io::check_memory`]); `what` names the run in the message.
    pub fn check_memory(&self, what: &str, bytes_per_voxel: usize) -> Result<()> {
        let [z, y, x] = self.largest_block();
        let what = format!(
            "{what}: a task (its block of {z} × {y} × {x} voxels with the halo of {})",
            self.halo
        );
        let needed = luz_io::bytes_for(&what, &[x, y, z], bytes_per_voxel)
            .map_err(luz_surface::SurfaceError::from)?;
        luz_io::check_memory(&what, needed).map_err(luz_surface::SurfaceError::from)?;
        Ok(())
    }
}

/// Groups consecutive chunk sizes `chunks` into tasks of at least `min_side` voxels (the
/// last group too, merged into the one before when short): the bounds `0, b1, …, n`
/// between tasks, each a chunk boundary.
fn group(chunks: &[usize], min_side: usize) -> Vec<usize> {
    let mut bounds = vec![0];
    let mut run = 0;
    let mut at = 0;
    for &c in chunks {
        at += c;
        run += c;
        if run >= min_side {
            bounds.push(at);
            run = 0;
        }
    }
    if run > 0 {
        if bounds.len() > 1 {
            bounds.pop();
        }
        bounds.push(at);
    }
    bounds
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn short_chunks_merge_into_tasks_of_min_chunk() {
        assert_eq!(group(&[10, 10, 10, 10, 5], 32), vec![0, 45]);
        assert_eq!(group(&[40, 40, 5], 32), vec![0, 40, 85]);
        assert_eq!(group(&[3], 32), vec![0, 3]);
    }

    #[test]
    fn bad_shapes_and_chunks_are_refused_naming_the_array() {
        let e = ChunkPlan::new([0, 4, 4], &[vec![], vec![4], vec![4]], 2, 1).unwrap_err();
        assert!(e.to_string().contains("array"), "{e}");
        let e = ChunkPlan::new([4, 4, 4], &[vec![2, 1], vec![4], vec![4]], 2, 1).unwrap_err();
        assert!(e.to_string().contains("axis z"), "{e}");
        let big = MAX_SIDE + 1;
        let e = ChunkPlan::regular([4, 4, big], 1 << 18, 2).unwrap_err();
        assert!(matches!(e, PipelineError::OverLimit { .. }), "{e}");
        let e = ChunkPlan::regular([2048; 3], 16, 2).unwrap_err();
        assert!(e.to_string().contains("chunks"), "{e}");
    }

    proptest! {
        /// The cores tile the volume exactly once, and each block is its core grown by
        /// the halo and clipped.
        #[test]
        fn cores_tile_the_volume(z in 1usize..40, y in 1usize..40, x in 1usize..40,
                                 chunk in 1usize..20, halo in 0usize..8) {
            let plan = ChunkPlan::regular([z, y, x], chunk, halo).unwrap();
            let mut count = vec![0u8; z * y * x];
            for t in plan.tasks() {
                for a in 0..3 {
                    prop_assert_eq!(t.block.lo[a], t.core.lo[a].saturating_sub(halo));
                    prop_assert_eq!(t.block.hi[a], (t.core.hi[a] + halo).min([z, y, x][a]));
                }
                for k in t.core.lo[0]..t.core.hi[0] {
                    for j in t.core.lo[1]..t.core.hi[1] {
                        for i in t.core.lo[2]..t.core.hi[2] {
                            count[(k * y + j) * x + i] += 1;
                        }
                    }
                }
            }
            prop_assert!(count.iter().all(|&c| c == 1));
            prop_assert_eq!(plan.tasks().count(), plan.len());
        }
    }
}
