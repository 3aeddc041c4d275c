//! The pieces of a chunked run made one surface: vertices are the distinct keys, quads are
//! grouped into components by shared vertices (the tracker's surfaces, theory §1).

use super::keys::key_corner;
use super::piece::Piece;
use crate::error::{PipelineError, Result};
use glam::DVec3;
use luz_surface::{Component, Connectivity, QuadMesh};

/// Union–find root of `i`, with path halving.
fn root(parent: &mut [u32], mut i: u32) -> u32 {
    while parent[i as usize] != i {
        let p = parent[parent[i as usize] as usize];
        parent[i as usize] = p;
        i = p;
    }
    i
}

/// One surface from `piece` (the tasks' pieces, [`Piece::concat`] in task order): a vertex
/// computed by two tasks keeps the first normal and position; components are in the order
/// of their smallest vertex key, and within one the vertices are in key order (z, y, x)
/// and the quads in the pieces' order. The mesh is in voxel coordinates placed in the world
/// by `spacing` and `origin` (the volume's; `DVec3::ONE`, `DVec3::ZERO` for voxel
/// coordinates). Returns the mesh and its normals.
///
/// A quad vertex key that no vertex of the pieces has is an error.
pub fn stitch(
    piece: Piece,
    connectivity: Connectivity,
    spacing: DVec3,
    origin: DVec3,
) -> Result<(QuadMesh, Vec<DVec3>)> {
    let Piece {
        surfels,
        quad_keys,
        vertex_keys: vk,
        normals,
        positions,
        ..
    } = piece;
    if normals.len() != vk.len() || positions.len() != vk.len() || surfels.len() != quad_keys.len()
    {
        return Err(PipelineError::invalid(
            "piece",
            format!(
                "{} surfels, {} quads, {} keys, {} normals, {} positions",
                surfels.len(),
                quad_keys.len(),
                vk.len(),
                normals.len(),
                positions.len()
            ),
            "needs one surfel per quad and one normal and position per vertex key",
        ));
    }
    // Bytes per vertex and per quad of the work buffers and the mesh below, checked before
    // the first is allocated.
    let needed = 96 * vk.len() as u64 + 56 * quad_keys.len() as u64;
    let what = format!(
        "stitching {} vertices and {} quads",
        vk.len(),
        quad_keys.len()
    );
    luz_io::check_memory(&what, needed).map_err(luz_surface::SurfaceError::from)?;
    let mut order: Vec<usize> = (0..vk.len()).collect();
    order.sort_by_key(|&i| (vk[i], i));
    order.dedup_by_key(|i| vk[*i]);
    let keys: Vec<i64> = order.iter().map(|&i| vk[i]).collect();
    drop(vk);
    let index = |k: i64| {
        keys.binary_search(&k).map(|i| i as u32).map_err(|_| {
            PipelineError::invalid("quad vertex key", k, "no vertex of the pieces has it")
        })
    };
    let f = quad_keys.len();
    let mut quads: Vec<[u32; 4]> = Vec::with_capacity(f);
    for q in &quad_keys {
        quads.push([index(q[0])?, index(q[1])?, index(q[2])?, index(q[3])?]);
    }
    drop(quad_keys);
    let comp_of = components_of(&quads, keys.len());
    // Components in the order of their smallest vertex key; vertices by key within one.
    let mut vorder: Vec<usize> = (0..keys.len()).collect();
    vorder.sort_by_key(|&v| (comp_of[v], v));
    let mut new_index = vec![0u32; keys.len()];
    for (i, &v) in vorder.iter().enumerate() {
        new_index[v] = i as u32;
    }
    let mut qorder: Vec<usize> = (0..f).collect();
    let comp_of_quad = |q: usize| comp_of[quads[q][0] as usize];
    qorder.sort_by_key(|&q| (comp_of_quad(q), q));
    let components = ranges(&qorder, &vorder, comp_of_quad, |v| comp_of[v]);
    let mesh = QuadMesh {
        vertices: vorder
            .iter()
            .map(|&v| origin + spacing * positions[order[v]])
            .collect(),
        corners: vorder.iter().map(|&v| key_corner(keys[v])).collect(),
        quads: qorder
            .iter()
            .map(|&q| quads[q].map(|v| new_index[v as usize]))
            .collect(),
        surfels: qorder.iter().map(|&q| surfels[q]).collect(),
        components,
        spacing,
        origin,
        connectivity,
    };
    let normals = vorder.iter().map(|&v| normals[order[v]]).collect();
    Ok((mesh, normals))
}

/// The component (its smallest vertex index) of each of `n` vertices, joined by `quads`.
fn components_of(quads: &[[u32; 4]], n: usize) -> Vec<u32> {
    let mut parent: Vec<u32> = (0..n as u32).collect();
    for q in quads {
        for k in 1..4 {
            let (a, b) = (root(&mut parent, q[0]), root(&mut parent, q[k]));
            if a != b {
                parent[a.max(b) as usize] = a.min(b);
            }
        }
    }
    (0..n as u32).map(|v| root(&mut parent, v)).collect()
}

/// The quad and vertex ranges of each component, from quads and vertices sorted by it.
fn ranges(
    qorder: &[usize],
    vorder: &[usize],
    quad_comp: impl Fn(usize) -> u32,
    vert_comp: impl Fn(usize) -> u32,
) -> Vec<Component> {
    let mut components = Vec::new();
    let (mut q0, mut v0) = (0usize, 0usize);
    while q0 < qorder.len() {
        let c = quad_comp(qorder[q0]);
        let q1 = q0
            + qorder[q0..]
                .iter()
                .take_while(|&&q| quad_comp(q) == c)
                .count();
        let v1 = v0
            + vorder[v0..]
                .iter()
                .take_while(|&&v| vert_comp(v) == c)
                .count();
        components.push(Component {
            quads: q0..q1,
            vertices: v0..v1,
        });
        (q0, v0) = (q1, v1);
    }
    components
}
