//! One task's share of the surface: its block tracked, placed and given normals, and the
//! quads whose inside voxel lies in its core, with their vertices named by global keys.

use super::keys::vertex_keys;
use super::plan::{Region, Task};
use crate::error::{PipelineError, Result};
use crate::method::Method;
use crate::surface::{SurfaceKind, normalised_level, normals_on, place_on};
use glam::DVec3;
use luz_normals::{NormalEstimator, Source};
use luz_surface::{BinaryVolume, Connectivity, Surfel, Volume, track};

/// What every task of a chunked run shares: how to segment, track, place and estimate.
#[derive(Debug, Clone, PartialEq)]
pub struct ChunkSettings {
    /// Object connectivity of the tracker.
    pub connectivity: Connectivity,
    /// The normal method; it must be local ([`Method::reach`]).
    pub method: Method,
    /// The voxel surface or the smooth one.
    pub surface: SurfaceKind,
    /// The whole volume's threshold (object iff value ≥ threshold, theory §1).
    pub threshold: f64,
    /// The whole volume's finite range (min, max), by which the estimators normalise a
    /// block's gray levels as the whole volume's; `None` when the estimators read the
    /// segmentation (bool volumes, and face-average on the voxel surface).
    pub gray_range: Option<(f64, f64)>,
}

impl ChunkSettings {
    /// The normalised level the smooth surface is placed at: the threshold on the gray
    /// range, ½ on a segmentation.
    pub fn level(&self) -> f64 {
        self.gray_range
            .map_or(0.5, |range| normalised_level(self.threshold, range))
    }
}

/// A task's block as the estimators read it: its segmentation and, when the settings have
/// a gray range, its gray levels (f32, finite), both of the block's shape.
pub struct Block {
    /// The segmented voxels.
    pub binary: BinaryVolume,
    /// Their gray levels, or `None` to read the segmentation.
    pub gray: Option<Volume<f32>>,
}

/// A task's quads and their vertices, in the volume's voxel coordinates.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Piece {
    /// The surfel of each quad, its inside voxel in volume voxels (x, y, z).
    pub surfels: Vec<Surfel>,
    /// The keys of each quad's four vertices ([`vertex_keys`]), counter-clockwise seen
    /// from outside.
    pub quad_keys: Vec<[i64; 4]>,
    /// The key of each vertex the quads use.
    pub vertex_keys: Vec<i64>,
    /// The unit normal of each vertex.
    pub normals: Vec<DVec3>,
    /// The position of each vertex, volume voxel coordinates (x, y, z).
    pub positions: Vec<DVec3>,
    /// Seconds the smooth surface's placement took (0 on the voxel surface).
    pub placement_seconds: f64,
}

impl Piece {
    /// The pieces one after the other (vertex keys may repeat: [`super::stitch`] keeps
    /// the first).
    /// The buffers are allocated once, after the memory check (an error naming them if
    /// they do not fit).
    pub fn concat(pieces: Vec<Piece>) -> Result<Piece> {
        let quads: usize = pieces.iter().map(|p| p.surfels.len()).sum();
        let verts: usize = pieces.iter().map(|p| p.vertex_keys.len()).sum();
        let io = luz_surface::SurfaceError::from;
        let what = format!("the pieces' {verts} vertices and {quads} quads");
        let mut all = Piece {
            surfels: luz_io::try_with_capacity(&what, quads).map_err(io)?,
            quad_keys: luz_io::try_with_capacity(&what, quads).map_err(io)?,
            vertex_keys: luz_io::try_with_capacity(&what, verts).map_err(io)?,
            normals: luz_io::try_with_capacity(&what, verts).map_err(io)?,
            positions: luz_io::try_with_capacity(&what, verts).map_err(io)?,
            placement_seconds: 0.0,
        };
        for p in pieces {
            all.surfels.extend(p.surfels);
            all.quad_keys.extend(p.quad_keys);
            all.vertex_keys.extend(p.vertex_keys);
            all.normals.extend(p.normals);
            all.positions.extend(p.positions);
            all.placement_seconds += p.placement_seconds;
        }
        Ok(all)
    }
}

/// Tracks `block` (the voxels of `task.block`), places its vertices for the smooth
/// surface, estimates its normals with `estimator` (built from `settings.method`) and
/// keeps the quads whose inside voxel lies in `task.core`, with their vertices. The halo of
/// the task's plan must be at least [`super::halo_for`] the settings, for the piece to be
/// the whole volume's.
pub fn track_piece(
    block: &Block,
    task: &Task,
    settings: &ChunkSettings,
    estimator: &dyn NormalEstimator,
) -> Result<Piece> {
    let [z, y, x] = task.block.shape();
    if block.binary.dims() != [x, y, z]
        || block.gray.as_ref().is_some_and(|g| g.dims() != [x, y, z])
    {
        return Err(PipelineError::invalid(
            "block",
            format!("{:?} voxels (x, y, z)", block.binary.dims()),
            format!(
                "task {:?} reads ({z}, {y}, {x}) voxels (z, y, x)",
                task.index
            ),
        ));
    }
    let mut mesh = track(&block.binary, settings.connectivity)?;
    if mesh.quads.is_empty() {
        return Ok(Piece::default());
    }
    let level = settings.level();
    let source = match (&block.gray, settings.gray_range) {
        (Some(gray), Some(range)) => Source::with_gray_range(&block.binary, gray, range)?,
        _ => Source::binary(&block.binary),
    };
    let placed = match settings.surface {
        SurfaceKind::Smooth => Some(place_on(&source, &mut mesh, level)?),
        SurfaceKind::Voxel => None,
    };
    let (_, normals) = normals_on(
        &settings.method,
        estimator,
        settings.surface,
        &source,
        &mesh,
        (placed.as_ref().map(|p| &p.0.normals), level),
    )?;
    let offset = task.block.offset_xyz();
    let keys = vertex_keys(&mesh, offset)?;
    let owned = owned_quads(&mesh.surfels, offset, &task.core);
    let mut used = vec![false; mesh.vertices.len()];
    for &q in &owned {
        for &v in &mesh.quads[q] {
            used[v as usize] = true;
        }
    }
    let verts: Vec<usize> = (0..used.len()).filter(|&v| used[v]).collect();
    let shift = DVec3::new(offset[0] as f64, offset[1] as f64, offset[2] as f64);
    Ok(Piece {
        surfels: owned
            .iter()
            .map(|&q| {
                let s = mesh.surfels[q];
                Surfel {
                    inside: [0, 1, 2].map(|a| s.inside[a] + offset[a] as i32),
                    direction: s.direction,
                }
            })
            .collect(),
        quad_keys: owned
            .iter()
            .map(|&q| mesh.quads[q].map(|v| keys[v as usize]))
            .collect(),
        vertex_keys: verts.iter().map(|&v| keys[v]).collect(),
        normals: verts.iter().map(|&v| normals.normals[v]).collect(),
        positions: verts
            .iter()
            .map(|&v| (mesh.vertices[v] - mesh.origin) / mesh.spacing + shift)
            .collect(),
        placement_seconds: placed.map_or(0.0, |p| p.1),
    })
}

/// The quads (indices) whose inside voxel, `offset` (x, y, z) added, lies in `core`.
fn owned_quads(surfels: &[Surfel], offset: [i64; 3], core: &Region) -> Vec<usize> {
    (0..surfels.len())
        .filter(|&q| {
            let s = surfels[q].inside;
            let g = [0, 1, 2].map(|a| i64::from(s[a]) + offset[a]);
            core.contains([g[2], g[1], g[0]])
        })
        .collect()
}
