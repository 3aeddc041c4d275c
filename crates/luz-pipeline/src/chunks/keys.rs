//! Global vertex keys: one integer that names a vertex of the whole volume's surface,
//! whichever block it was tracked in, so pieces of a surface tracked block by block are
//! stitched by key (theory §1: a corner may carry several vertices, one per umbrella of
//! quads around it; the key tells them apart).

use crate::error::{PipelineError, Result};
use luz_surface::QuadMesh;

/// Bits per axis of a packed corner in a vertex key (corners 0 ..= 2¹⁹ − 1).
pub const KEY_AXIS_BITS: u32 = 19;

/// The largest volume side (voxels) chunked tracking handles: a volume of side n has
/// corners 0 ..= n, and a key packs a corner index of [`KEY_AXIS_BITS`] bits per axis.
pub const MAX_SIDE: usize = (1 << KEY_AXIS_BITS) - 1;

/// The key of each vertex of `mesh`, a block whose corner (0, 0, 0) is corner `offset`
/// (x, y, z) of the volume: `((z·2¹⁹ + y)·2¹⁹ + x)·64 + u`, with (x, y, z) the vertex's
/// volume corner and `u` the smallest `6·(bx + 2by + 4bz) + direction` over the quads at
/// the vertex (`b` = the inside voxel's place in the 2×2×2 block around the corner).
///
/// A corner outside `0 ..= MAX_SIDE` on any axis is an error naming it.
pub fn vertex_keys(mesh: &QuadMesh, offset: [i64; 3]) -> Result<Vec<i64>> {
    let mut code = vec![u8::MAX; mesh.vertices.len()];
    for (quad, surfel) in mesh.quads.iter().zip(&mesh.surfels) {
        for &v in quad {
            let c = mesh.corners[v as usize];
            let b = |a: usize| (surfel.inside[a] - c[a] + 1) as u8;
            let u = 6 * (b(0) + 2 * b(1) + 4 * b(2)) + surfel.direction as u8;
            let slot = &mut code[v as usize];
            *slot = (*slot).min(u);
        }
    }
    let limit = 1i64 << KEY_AXIS_BITS;
    mesh.corners
        .iter()
        .zip(code)
        .map(|(c, u)| {
            let g = [0, 1, 2].map(|a| i64::from(c[a]) + offset[a]);
            if g.iter().any(|&x| !(0..limit).contains(&x)) {
                return Err(PipelineError::over_limit(
                    "vertex corner",
                    format!("{g:?}"),
                    format!("outside the key range 0..{limit} per axis (offset {offset:?})"),
                ));
            }
            Ok((((g[2] << KEY_AXIS_BITS | g[1]) << KEY_AXIS_BITS | g[0]) << 6) | i64::from(u))
        })
        .collect()
}

/// The volume corner (x, y, z) a key names.
pub fn key_corner(key: i64) -> [i32; 3] {
    let mask = (1i64 << KEY_AXIS_BITS) - 1;
    let c = key >> 6;
    [
        (c & mask) as i32,
        ((c >> KEY_AXIS_BITS) & mask) as i32,
        (c >> (2 * KEY_AXIS_BITS)) as i32,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn a_key_gives_back_its_corner(x in 0..=MAX_SIDE as i64, y in 0..=MAX_SIDE as i64,
                                       z in 0..=MAX_SIDE as i64, u in 0..48i64) {
            let key = (((z << KEY_AXIS_BITS | y) << KEY_AXIS_BITS | x) << 6) | u;
            prop_assert_eq!(key_corner(key), [x as i32, y as i32, z as i32]);
        }
    }
}
