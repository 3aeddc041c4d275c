//! Smooth shading of voxel surfaces (the lifted shadow-ray origin, the envelope heights,
//! the near-origin rule's geometry), with the small geometric helpers the queries share.

use super::*;

/// Calls `f(k)` for the set bits `k` of `bits`, highest first (obvhs's primitive order).
#[inline(always)]
pub(crate) fn for_each_bit(mut bits: u32, mut f: impl FnMut(u32)) {
    while bits != 0 {
        let k = 31 - bits.leading_zeros();
        bits &= !(1 << k);
        f(k);
    }
}

/// The shading normal and the shadow-ray origin of a hit at `point` on a face of unit
/// geometric normal `ng`, seen from `wo`, with corners `pos`, unit vertex normals `n`,
/// envelope heights `h` (see [`envelope_heights`]; `[+, −]` side) and interpolation
/// weights `w` (barycentric or bilinear) of the hit.
///
/// The vertex normals are first turned as a whole to the geometric normal's side (so
/// that meshes whose normals disagree with their winding shade as if they agreed), and the
/// shadow-ray origin is lifted on the side of the surface that the viewer (and so every
/// shadow ray of this shading point) is on, whatever the winding:
///
/// * Hanika 2021, "Hacking the shadow terminator" (Ray Tracing Gems II, ch. 4): the point
///   projected onto the tangent plane of each corner (only when it lies below it), the
///   projections blended with the hit's weights;
/// * then, where the corners have envelope heights (voxel staircases), raised along the
///   shading normal onto the blend of the corners' tangent planes moved up by those
///   heights: the envelope of the steps around the face (docs/trace.md).
///
/// Returns `(shading normal, shadow-ray origin, whether the corners have envelope
/// heights, the sign turning the vertex normals to the viewer's side)`. The normals `n` come
/// turned to the mesh's winding as a whole, so the shading normal is on the geometric
/// normal's side except where a vertex normal leans past its face (thin features).
#[inline]
pub(crate) fn smooth_point<const N: usize>(
    point: Vec3,
    ng: Vec3,
    wo: Vec3,
    pos: &[Vec3; N],
    n: &[Vec3; N],
    h: &[[f32; 2]; N],
    w: &[f32; N],
) -> (Vec3, Vec3, bool, f32) {
    let mut ns = Vec3::ZERO;
    for k in 0..N {
        ns += n[k] * w[k];
    }
    let ns = ns.normalize_or_zero();
    if ns == Vec3::ZERO || !ns.is_finite() {
        return (ng, point, false, 1.0);
    }
    // The caller turned the normals to the winding's side with one sign for the whole mesh
    // (MeshData::orientation); `side` turns them on to the viewer's side of the face.
    let side = if ng.dot(wo) < 0.0 { -1.0 } else { 1.0 };
    let hs = usize::from(side < 0.0);
    let mut lifted = point;
    let mut envelope = 0.0f32;
    let mut has_envelope = false;
    for k in 0..N {
        let nk = n[k] * side;
        let d = (point - pos[k]).dot(nk);
        if d < 0.0 {
            lifted -= w[k] * d * nk;
        }
        let hk = h[k][hs];
        has_envelope |= hk > 0.0;
        envelope += w[k] * (hk - d);
    }
    if has_envelope {
        let ns_side = ns * side;
        let above = (lifted - point).dot(ns_side);
        lifted += ns_side * (envelope - above).max(0.0);
    }
    if !lifted.is_finite() {
        lifted = point;
    }
    (ns, lifted, has_envelope, side)
}

/// +1 when the vertex normals of a mesh agree with its winding on the whole (the sum over
/// faces of the face normal · the mean of its vertex normals is ≥ 0), else −1.
pub(crate) fn normal_orientation(
    positions: &[Vec3],
    normals: &[Vec3],
    triangles: &[[u32; 3]],
    quads: &[[u32; 4]],
) -> f32 {
    let mut agreement = 0.0f64;
    let mut face = |idx: &[u32]| {
        let p = |k: usize| positions[idx[k] as usize];
        let ng = (p(1) - p(0)).cross(p(2) - p(0));
        let mean: Vec3 = idx.iter().map(|&i| normals[i as usize]).sum();
        agreement += f64::from(ng.normalize_or_zero().dot(mean));
    };
    for t in triangles {
        face(t);
    }
    for q in quads {
        face(q);
    }
    if agreement < 0.0 { -1.0 } else { 1.0 }
}

/// Radius of the envelope neighbourhood of a vertex, in median edge lengths (docs/trace.md:
/// 1.1, the one-ring, leaves 3.6 % of a tracked torus's pixels in staircase shadows, 2.5
/// leaves 2.2 %, 4 leaves 2.1 % before the near-origin rule).
pub const ENVELOPE_RADIUS: f32 = 2.5;

/// Reach of the near-origin shadow rule ([`SelfShadow`]), in median edge lengths
/// (docs/trace.md: 2 leaves 0.6 % dark pixels on the tracked D = 61 torus, 4 and 8 leave
/// 0.3 %).
pub const SELF_SHADOW_REACH: f32 = 4.0;

/// Envelope heights of a mesh's vertices, `[along n, along −n]` per vertex, and the reach
/// of the near-origin shadow rule for the mesh (0 when every height is 0): how far the
/// tangent plane of vertex `i` must move along its normal (either way round) to pass over
/// every vertex within [`ENVELOPE_RADIUS`] median edge lengths. Only voxel surfaces get
/// heights (faces in three orthogonal directions: [`is_voxel_surface`]); other meshes get
/// zeros, and only Hanika's lift applies to them.
///
/// On a voxel staircase the vertices lie up to half a step off the smooth surface that
/// their normals describe, and the steps' corners poke out of every vertex's tangent
/// plane; the moved planes are the envelope of the steps, from which a shadow ray does not
/// hit the next step.
pub(crate) fn envelope_heights(
    positions: &[Vec3],
    normals: &[Vec3],
    triangles: &[[u32; 3]],
    quads: &[[u32; 4]],
) -> (Vec<[f32; 2]>, f32) {
    let nv = positions.len();
    let mut face_normals = Vec::with_capacity(triangles.len() + quads.len());
    let mut edges = Vec::with_capacity(triangles.len() + quads.len());
    for t in triangles {
        let p = t.map(|i| positions[i as usize]);
        face_normals.push((p[1] - p[0]).cross(p[2] - p[0]).normalize_or_zero());
        edges.push((p[1] - p[0]).length());
    }
    for q in quads {
        let p = q.map(|i| positions[i as usize]);
        face_normals.push((p[2] - p[0]).cross(p[3] - p[1]).normalize_or_zero());
        edges.push((p[1] - p[0]).length());
    }
    if normals.len() != nv || edges.is_empty() || !is_voxel_surface(&face_normals) {
        return (vec![[0.0; 2]; nv], 0.0);
    }
    let mid = edges.len() / 2;
    let median = *edges.select_nth_unstable_by(mid, f32::total_cmp).1;
    let radius = ENVELOPE_RADIUS * median;
    if !(radius > 0.0 && radius.is_finite()) {
        return (vec![[0.0; 2]; nv], 0.0);
    }
    // Vertices sorted by grid cell of edge `radius`.
    let cell = |p: Vec3| (p / radius).floor().as_ivec3();
    let mut order: Vec<(glam::IVec3, u32)> = (0..nv as u32)
        .map(|i| (cell(positions[i as usize]), i))
        .collect();
    let key = |c: glam::IVec3| (c.x, c.y, c.z);
    order.sort_unstable_by_key(|&(c, _)| key(c));
    let r2 = radius * radius;
    let heights = (0..nv)
        .map(|i| {
            let (p, n) = (positions[i], normals[i]);
            let c = cell(p);
            let (mut up, mut down) = (0.0f32, 0.0f32);
            for dz in -1..=1 {
                for dy in -1..=1 {
                    for dx in -1..=1 {
                        let k = key(c + glam::IVec3::new(dx, dy, dz));
                        let lo = order.partition_point(|&(c, _)| key(c) < k);
                        for &(cj, j) in &order[lo..] {
                            if key(cj) != k {
                                break;
                            }
                            let v = positions[j as usize] - p;
                            if v.length_squared() <= r2 {
                                let h = v.dot(n);
                                up = up.max(h);
                                down = down.max(-h);
                            }
                        }
                    }
                }
            }
            [up, down]
        })
        .collect();
    (heights, SELF_SHADOW_REACH * median)
}

/// True if every (non-degenerate) face normal is parallel to one of three orthogonal axes:
/// a tracked voxel surface, at any scale and rotation.
pub(crate) fn is_voxel_surface(face_normals: &[Vec3]) -> bool {
    const PARALLEL: f32 = 0.9999;
    let mut faces = face_normals.iter().filter(|n| **n != Vec3::ZERO);
    let Some(&a) = faces.clone().next() else {
        return false;
    };
    let Some(&b) = faces.clone().find(|n| n.dot(a).abs() < 0.5) else {
        return false;
    };
    if a.dot(b).abs() > 1.0 - PARALLEL {
        return false;
    }
    let c = a.cross(b).normalize();
    faces.all(|n| [a, b, c].iter().any(|axis| n.dot(*axis).abs() > PARALLEL))
}

/// Barycentric coordinates `(b1, b2)` of a point in the plane of a triangle.
pub(crate) fn barycentrics(v0: Vec3, e1: Vec3, e2: Vec3, p: Vec3) -> (f32, f32) {
    let d = p - v0;
    let d11 = e1.dot(e1);
    let d12 = e1.dot(e2);
    let d22 = e2.dot(e2);
    let dp1 = d.dot(e1);
    let dp2 = d.dot(e2);
    let det = d11 * d22 - d12 * d12;
    let b1 = (d22 * dp1 - d12 * dp2) / det;
    let b2 = (d11 * dp2 - d12 * dp1) / det;
    (b1, b2)
}

/// The largest coordinate or size a primitive may have (10¹²): the BVH and the ray
/// intersections run in f32, and past this the arithmetic of a box overflows
/// (docs/limits.md).
pub const MAX_EXTENT: f32 = 1e12;

pub(crate) fn within_extent(field: &str, v: f32) -> Result<()> {
    if v <= MAX_EXTENT {
        Ok(())
    } else {
        Err(TraceError::invalid(
            field,
            v,
            "must be at most 1e12 scene units (the tracer works in f32)",
        ))
    }
}
