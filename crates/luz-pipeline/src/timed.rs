//! Surface tracking with its wall time, as the tool and the gallery report it.

use crate::error::Result;
use luz_surface::{BinaryVolume, Connectivity, QuadMesh, track};
use std::time::Instant;

/// Tracks the boundary of `volume` with object connectivity `connectivity` and returns the
/// mesh with the seconds the tracking alone took (not voxelising, reading or writing).
///
/// ```
/// use luz_surface::{Connectivity, Phantom, PhantomKind};
///
/// let ball = Phantom::new(PhantomKind::Ball, 11)?.binary()?;
/// let (mesh, seconds) = luz_pipeline::track_timed(&ball, Connectivity::Six)?;
/// assert_eq!(mesh.quads.len(), ball.count_surfels());
/// assert!(seconds >= 0.0);
/// # Ok::<(), luz_pipeline::PipelineError>(())
/// ```
pub fn track_timed(volume: &BinaryVolume, connectivity: Connectivity) -> Result<(QuadMesh, f64)> {
    let t = Instant::now();
    let mesh = track(volume, connectivity)?;
    Ok((mesh, t.elapsed().as_secs_f64()))
}
