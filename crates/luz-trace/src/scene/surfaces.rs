//! The hit records of a packet's hits, eight at once: the smooth-shaded mesh faces of a
//! packet ([`Scene::surfaces_of`]) take the arithmetic of [`Scene::surface`] lane by lane in
//! vector registers, with the same operations in the same order, so each record is the
//! one a single ray gets, bit for bit.

use super::{Interaction, Lanes, Leaf, PacketHits, Scene, SelfShadow};
use crate::accel::packet::LANES;
use glam::Vec3;

/// Eight floats, one per lane.
type F8 = [f32; LANES];

/// Eight 3-vectors, one array per axis.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct V8 {
    /// First coordinates.
    pub(crate) x: F8,
    /// Second coordinates.
    pub(crate) y: F8,
    /// Third coordinates.
    pub(crate) z: F8,
}

impl V8 {
    /// Lane `i` set to `v`.
    #[inline(always)]
    pub(crate) fn put(&mut self, i: usize, v: Vec3) {
        (self.x[i], self.y[i], self.z[i]) = (v.x, v.y, v.z);
    }

    /// Lane `i`.
    #[inline(always)]
    pub(crate) fn get(&self, i: usize) -> Vec3 {
        Vec3::new(self.x[i], self.y[i], self.z[i])
    }

    /// The lanes of `mask` (bit `i`: lane `i`) set to those of `from`, the others kept.
    #[inline(always)]
    fn take(&mut self, from: &V8, mask: u32) {
        for i in 0..LANES {
            let m = mask & (1 << i) != 0;
            self.x[i] = if m { from.x[i] } else { self.x[i] };
            self.y[i] = if m { from.y[i] } else { self.y[i] };
            self.z[i] = if m { from.z[i] } else { self.z[i] };
        }
    }

    /// The axes as an array.
    #[inline(always)]
    pub(crate) fn axes(&self) -> [F8; 3] {
        [self.x, self.y, self.z]
    }
}

/// The hit records of a packet in lanes (structure of arrays), for shading eight at
/// once: lane `i` holds the fields of record `i` ([`Scene::record_of`] puts them together;
/// the reference axis is the object's).
#[derive(Debug, Clone, Copy)]
pub(crate) struct RecordLanes {
    /// [`Interaction::t`].
    t: F8,
    /// [`Interaction::point`].
    pub(crate) point: V8,
    /// [`Interaction::geometric_normal`].
    pub(crate) ng: V8,
    /// [`Interaction::shading_normal`].
    pub(crate) ns: V8,
    /// [`Interaction::shadow_point`].
    pub(crate) shadow: V8,
    /// [`Interaction::object`].
    object: [u32; LANES],
    /// [`Interaction::material`].
    pub(crate) material: [u32; LANES],
    /// [`Interaction::self_shadow`].
    pub(crate) rules: [SelfShadow; LANES],
}

impl Default for RecordLanes {
    fn default() -> Self {
        RecordLanes {
            t: [f32::INFINITY; LANES],
            point: V8::default(),
            ng: V8::default(),
            ns: V8::default(),
            shadow: V8::default(),
            object: [u32::MAX; LANES],
            material: [0; LANES],
            rules: [SelfShadow::OFF; LANES],
        }
    }
}

impl RecordLanes {
    /// Lane `i` set to the record `r`.
    #[inline(always)]
    fn put(&mut self, i: usize, r: &Interaction) {
        self.t[i] = r.t;
        self.point.put(i, r.point);
        self.ng.put(i, r.geometric_normal);
        self.ns.put(i, r.shading_normal);
        self.shadow.put(i, r.shadow_point);
        (self.object[i], self.material[i]) = (r.object, r.material);
        self.rules[i] = r.self_shadow;
    }
}

/// The smooth-shaded faces of a packet with `N` corners to interpolate (3: triangles,
/// 4: quad halves), gathered per lane.
#[derive(Debug, Clone, Copy)]
struct Faces<const N: usize> {
    /// Lanes in the group (bit `i`: lane `i`).
    mask: u32,
    /// The hit triangles (first corner, edges).
    v0: V8,
    e1: V8,
    e2: V8,
    /// Corner positions and unit normals, turned to the winding ([`super::MeshData`]).
    pos: [V8; N],
    n: [V8; N],
    /// Corner envelope heights `[along n, along −n]`.
    h: [[F8; 2]; N],
    /// Quad halves: 1 when the hit is in the second half `(0, 2, 3)`, else 0.
    second: [u8; LANES],
    /// Objects, and their meshes' near-origin reach ([`super::MeshData`]).
    object: [u32; LANES],
    skip: F8,
}

impl<const N: usize> Faces<N> {
    fn empty() -> Self {
        Faces {
            mask: 0,
            v0: V8::default(),
            e1: V8::default(),
            e2: V8::default(),
            pos: [V8::default(); N],
            n: [V8::default(); N],
            h: [[[0.0; LANES]; 2]; N],
            second: [0; LANES],
            object: [0; LANES],
            skip: [0.0; LANES],
        }
    }
}

/// The geometry of a group's hits: `(point, geometric normal, shading normal, shadow-ray
/// origin, whether the corners have envelope heights, side)` per lane, as
/// [`Scene::surface`] and [`super::smooth_point`] compute them.
struct Shading {
    point: V8,
    ng: V8,
    ns: V8,
    lifted: V8,
    /// Bit `i`: lane `i`'s corners have envelope heights.
    envelope: u32,
    side: F8,
}

/// Scratch space for the hit records of a packet ([`Scene::surfaces_of`]), reused from
/// packet to packet: lanes not in use keep the values of earlier packets, which no result
/// reads.
#[derive(Debug, Clone)]
pub(crate) struct HitLanes {
    tris: Faces<3>,
    quads: Faces<4>,
    /// The records.
    pub(crate) records: RecordLanes,
}

impl Default for HitLanes {
    fn default() -> Self {
        HitLanes {
            tris: Faces::empty(),
            quads: Faces::empty(),
            records: RecordLanes::default(),
        }
    }
}

impl Scene {
    /// The hit records of the hits `hits` of the rays in `lanes` (as set, before
    /// traversal), into `scratch.records`: record `i` ([`Scene::record_of`]) is
    /// [`Scene::surface`] of ray `i` for each lane that hits, bit for bit.
    /// Triangles and quad halves of meshes with vertex normals are taken in lanes, quads
    /// in line, spheres and faces without normals one by one. Records of lanes that miss
    /// are left as they are.
    pub(crate) fn surfaces_of(&self, lanes: &Lanes, hits: &PacketHits, scratch: &mut HitLanes) {
        let HitLanes {
            tris,
            quads,
            records,
        } = scratch;
        (tris.mask, quads.mask) = (0, 0);
        for i in 0..LANES {
            let Some((id, ti)) = hits.get(i) else {
                continue;
            };
            match self.prims[id] {
                Leaf::Quad { quad, object } => {
                    let point = lanes.ray_of(i).at(ti);
                    records.put(i, &self.quad_surface(point, ti, quad, object));
                }
                _ if self.wide && self.gather(i, id, tris, quads) => records.t[i] = ti,
                _ => records.put(i, &self.surface(&lanes.ray_of(i), id, ti)),
            }
        }
        #[cfg(target_arch = "x86_64")]
        {
            if tris.mask != 0 {
                self.write_group(lanes, tris, records);
            }
            if quads.mask != 0 {
                self.write_group(lanes, quads, records);
            }
        }
    }

    /// Lane `i`'s face data into `tris` or `quads` when primitive `id` is a face of a
    /// mesh with vertex normals; false otherwise.
    #[inline(always)]
    fn gather(&self, i: usize, id: usize, tris: &mut Faces<3>, quads: &mut Faces<4>) -> bool {
        let Leaf::Tri {
            v0,
            e1,
            e2,
            object,
            face,
        } = self.prims[id]
        else {
            return false;
        };
        let obj = &self.objects[object as usize];
        let mesh = &self.meshes[obj.mesh.unwrap_or(0) as usize];
        let Some(normals) = &mesh.normals else {
            return false;
        };
        let (idx, kind) = mesh.faces[face as usize];
        let n = |k: usize| normals[idx[k] as usize] * mesh.orientation;
        let h = |k: usize| mesh.heights[idx[k] as usize];
        let (v0, e1, e2) = (Vec3::from(v0), Vec3::from(e1), Vec3::from(e2));
        if kind == 0 {
            let pos = [v0, v0 + e1, v0 + e2];
            put_face(tris, i, (v0, e1, e2), |k| (pos[k], n(k), h(k)));
        } else {
            let p = |k: usize| mesh.positions[idx[k] as usize];
            put_face(quads, i, (v0, e1, e2), |k| (p(k), n(k), h(k)));
            quads.second[i] = u8::from(kind == 2);
            quads.object[i] = object;
            quads.skip[i] = mesh.skip;
            return true;
        }
        tris.object[i] = object;
        tris.skip[i] = mesh.skip;
        true
    }

    /// The records of a group's lanes (their ray parameters set) into `out`.
    #[cfg(target_arch = "x86_64")]
    fn write_group<const N: usize>(&self, lanes: &Lanes, faces: &Faces<N>, out: &mut RecordLanes) {
        // SAFETY: faces are gathered only when `wide`, which is set only when the CPU has
        // AVX2.
        let s = unsafe { shade_faces_avx2(lanes, &out.t, faces) };
        out.point.take(&s.point, faces.mask);
        out.ng.take(&s.ng, faces.mask);
        out.ns.take(&s.ns, faces.mask);
        out.shadow.take(&s.lifted, faces.mask);
        crate::accel::packet::for_lanes(faces.mask, |i| {
            let object = faces.object[i];
            out.object[i] = object;
            out.material[i] = self.objects[object as usize].material;
            out.rules[i] = if s.envelope & (1 << i) != 0 {
                SelfShadow {
                    object,
                    distance: faces.skip[i],
                    side: s.side[i],
                    exempt: [u32::MAX; 2],
                }
            } else {
                SelfShadow::OFF
            };
        });
    }

    /// The hit record of lane `i` of `records` ([`Scene::surfaces_of`]; a lane that hits).
    #[inline(always)]
    pub(crate) fn record_of(&self, records: &RecordLanes, i: usize) -> Interaction {
        let object = records.object[i];
        Interaction {
            t: records.t[i],
            point: records.point.get(i),
            geometric_normal: records.ng.get(i),
            shading_normal: records.ns.get(i),
            object,
            material: records.material[i],
            axis: self.objects[object as usize].axis,
            shadow_point: records.shadow.get(i),
            self_shadow: records.rules[i],
        }
    }
}

/// Lane `i` of `faces`: the triangle `tri` and corners `corner(k) = (position, normal,
/// heights)`.
#[inline(always)]
fn put_face<const N: usize>(
    faces: &mut Faces<N>,
    i: usize,
    tri: (Vec3, Vec3, Vec3),
    corner: impl Fn(usize) -> (Vec3, Vec3, [f32; 2]),
) {
    faces.mask |= 1 << i;
    faces.v0.put(i, tri.0);
    faces.e1.put(i, tri.1);
    faces.e2.put(i, tri.2);
    for k in 0..N {
        let (p, n, h) = corner(k);
        faces.pos[k].put(i, p);
        faces.n[k].put(i, n);
        faces.h[k][0][i] = h[0];
        faces.h[k][1][i] = h[1];
    }
}

/// The geometry of the hits of `faces` at ray parameters `t` of the rays in `lanes`:
/// [`Scene::surface`]'s hit point and geometric normal, and [`super::smooth_point`]'s
/// shading normal and shadow-ray origin, eight lanes at once with the same operations in
/// the same order as for one hit (glam's `Vec3` arithmetic: dot products summed x + y,
/// then + z; `normalize` as a product with `1 / length`).
///
/// # Safety
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn shade_faces_avx2<const N: usize>(lanes: &Lanes, t: &F8, f: &Faces<N>) -> Shading {
    use crate::accel::simd::F32x8 as X;
    type V = [X; 3];
    let s1 = X::splat;
    let ld = X::load;
    let v = |a: &V8| [ld(&a.x), ld(&a.y), ld(&a.z)];
    let vadd = |a: V, b: V| [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
    let vsub = |a: V, b: V| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let scale = |a: V, s: X| [a[0] * s, a[1] * s, a[2] * s];
    let dot = |a: V, b: V| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let select = |no: V, yes: V, m: X| {
        [
            m.select(yes[0], no[0]),
            m.select(yes[1], no[1]),
            m.select(yes[2], no[2]),
        ]
    };
    let length_recip = |a: V| s1(1.0) / dot(a, a).sqrt();
    let abs = |a: X| s1(-0.0).and_not(a);
    let finite = |a: X| abs(a).lt(s1(f32::INFINITY));
    let all_finite = |a: V| finite(a[0]) & finite(a[1]) & finite(a[2]);
    let zero = X::zero();
    let (o, d, t) = (
        [ld(&lanes.o[0]), ld(&lanes.o[1]), ld(&lanes.o[2])],
        [ld(&lanes.d[0]), ld(&lanes.d[1]), ld(&lanes.d[2])],
        ld(t),
    );
    let (v0, e1, e2) = (v(&f.v0), v(&f.e1), v(&f.e2));
    // Ray::at and the unit face normal (glam's cross product).
    let point = vadd(o, scale(d, t));
    let c = [
        e1[1] * e2[2] - e2[1] * e1[2],
        e1[2] * e2[0] - e2[2] * e1[0],
        e1[0] * e2[1] - e2[0] * e1[1],
    ];
    let ng = scale(c, length_recip(c));
    // barycentrics().
    let dp = vsub(point, v0);
    let (d11, d12, d22) = (dot(e1, e1), dot(e1, e2), dot(e2, e2));
    let (dp1, dp2) = (dot(dp, e1), dot(dp, e2));
    let det = d11 * d22 - d12 * d12;
    let b1 = (d22 * dp1 - d12 * dp2) / det;
    let b2 = (d11 * dp2 - d12 * dp1) / det;
    // The corners' weights: barycentric, or bilinear (quad_weights()).
    let mut w = [zero; N];
    if N == 3 {
        w[0] = s1(1.0) - b1 - b2;
        w[1] = b1;
        w[2] = b2;
    } else {
        let second = X::bytes_nonzero(&f.second);
        let sum = b1 + b2;
        let (s, tt) = (second.select(b1, sum), second.select(sum, b2));
        let (s_, t_) = (s1(1.0) - s, s1(1.0) - tt);
        w[0] = s_ * t_;
        w[1] = s * t_;
        w[2] = s * tt;
        w[3] = s_ * tt;
    }
    // smooth_point(): the interpolated normal, normalize_or_zero.
    let mut ns = [zero; 3];
    for (n, &wk) in f.n.iter().zip(&w) {
        ns = vadd(ns, scale(v(n), wk));
    }
    let rcp = length_recip(ns);
    let ns = select([zero; 3], scale(ns, rcp), finite(rcp) & rcp.gt(zero));
    let is_zero = ns[0].eq(zero) & ns[1].eq(zero) & ns[2].eq(zero);
    let smooth = is_zero.and_not(all_finite(ns));
    // The viewer's side, Hanika's lift and the envelope.
    let wo = [d[0] ^ s1(-0.0), d[1] ^ s1(-0.0), d[2] ^ s1(-0.0)];
    let back = dot(ng, wo).lt(zero);
    let side = back.select(s1(-1.0), s1(1.0));
    let mut lifted = point;
    let mut envelope = zero;
    let mut has_envelope = zero;
    for (((n, pos), h), &wk) in f.n.iter().zip(&f.pos).zip(&f.h).zip(&w) {
        let nk = scale(v(n), side);
        let dk = dot(vsub(point, v(pos)), nk);
        lifted = select(lifted, vsub(lifted, scale(nk, wk * dk)), dk.lt(zero));
        let hk = back.select(ld(&h[1]), ld(&h[0]));
        has_envelope = has_envelope | hk.gt(zero);
        envelope = envelope + wk * (hk - dk);
    }
    let ns_side = scale(ns, side);
    let above = dot(vsub(lifted, point), ns_side);
    let rise = (envelope - above).max(zero);
    lifted = select(lifted, vadd(lifted, scale(ns_side, rise)), has_envelope);
    lifted = select(point, lifted, all_finite(lifted));
    let store = |a: V| V8 {
        x: a[0].to_array(),
        y: a[1].to_array(),
        z: a[2].to_array(),
    };
    let side_out = side.to_array();
    Shading {
        point: store(point),
        ng: store(ng),
        ns: store(select(ng, ns, smooth)),
        lifted: store(select(point, lifted, smooth)),
        envelope: (smooth & has_envelope).bitmask(),
        side: side_out,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Mesh;
    use crate::ray::Ray;
    use crate::scene::tests::soup_with;
    use crate::scene::{Primitive, RayQuery, SceneBuilder};
    use crate::{Camera, Material, Sampler};
    use proptest::prelude::*;
    use std::collections::HashMap;

    /// The faces of a voxelized torus about z, radii `big` and `small` in voxels (a
    /// tracked voxel surface: quads in three directions, wound outwards), with the torus's
    /// normals at its vertices, so that its vertices get envelope heights; its centre at
    /// the origin. It has convex and saddle-shaped parts.
    fn voxel_torus(big: f32, small: f32) -> Mesh {
        let r = (big + small).ceil() as i32 + 1;
        let c = |a: i32| a as f32 + 0.5;
        let inside = |x: i32, y: i32, z: i32| {
            let ring = (c(x) * c(x) + c(y) * c(y)).sqrt() - big;
            ring * ring + c(z) * c(z) <= small * small
        };
        let mut index = HashMap::new();
        let (mut positions, mut quads) = (Vec::new(), Vec::new());
        let mut vertex = |p: [i32; 3]| {
            *index.entry(p).or_insert_with(|| {
                positions.push(Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32));
                positions.len() as u32 - 1
            })
        };
        for x in -r - 1..=r {
            for y in -r - 1..=r {
                for z in -r - 1..=r {
                    if !inside(x, y, z) {
                        continue;
                    }
                    for axis in 0..3 {
                        for dir in [-1, 1] {
                            let mut q = [x, y, z];
                            q[axis] += dir;
                            if inside(q[0], q[1], q[2]) {
                                continue;
                            }
                            // The face's corners, counter-clockwise seen from outside.
                            let (a, b) = ((axis + 1) % 3, (axis + 2) % 3);
                            let mut base = [x, y, z];
                            base[axis] += i32::from(dir > 0);
                            let corner = |da: i32, db: i32| {
                                let mut p = base;
                                p[a] += da;
                                p[b] += db;
                                p
                            };
                            let mut face = [corner(0, 0), corner(1, 0), corner(1, 1), corner(0, 1)];
                            if dir < 0 {
                                face.reverse();
                            }
                            quads.push(face.map(&mut vertex));
                        }
                    }
                }
            }
        }
        let normal = |p: &Vec3| {
            let ring = Vec3::new(p.x, p.y, 0.0).normalize_or(Vec3::X) * big;
            (*p - ring).normalize_or(Vec3::Z)
        };
        let normals = positions.iter().map(normal).collect();
        Mesh::new(positions, Some(normals), Vec::new(), quads).unwrap()
    }

    /// A voxel torus on a quad floor, tilted towards the camera, with a sphere beside it.
    fn torus_scene() -> Scene {
        let cam = Camera::look_at(Vec3::Z * 12.0, Vec3::ZERO, Vec3::Y, 40.0, 8, 8).unwrap();
        let mut b = SceneBuilder::new(cam);
        let m = b.material(Material::Matte { albedo: Vec3::ONE }).unwrap();
        b.shape(Primitive::Mesh(voxel_torus(4.0, 2.0)), m, None)
            .unwrap();
        let (corner, u, v) = (Vec3::new(-8.0, -5.0, 8.0), Vec3::X * 16.0, Vec3::Z * -16.0);
        b.shape(Primitive::Quad { corner, u, v }, m, None).unwrap();
        let (centre, radius) = (Vec3::new(5.0, 0.0, 0.0), 1.0);
        b.shape(Primitive::Sphere { centre, radius }, m, None)
            .unwrap();
        b.build().unwrap()
    }

    /// `surfaces_of` of random packets against `surface` of each ray, compared by their
    /// printed values (which tell every two floats apart, signed zeros included).
    fn check(scene: &Scene, seed: u64, count: usize, spread: f32) -> Result<usize, TestCaseError> {
        let mut s = Sampler::new(seed, 5);
        let mut r = || s.next_f32() * 2.0 - 1.0;
        let (mut q, mut scratch, mut hit_lanes) = (RayQuery::default(), HitLanes::default(), 0);
        for _ in 0..30 {
            let o = Vec3::new(r(), r(), r()) * 12.0;
            let rays: Vec<Ray> = (0..count)
                .map(|_| {
                    let aim = Vec3::new(r(), r(), r()) * spread - o;
                    Ray::new(o, aim.normalize_or(Vec3::Z))
                })
                .collect();
            let mut lanes = Lanes::of_rays(&rays);
            let hits = scene.closest_hits_in_lanes(&mut q, &mut lanes, rays.len());
            scene.surfaces_of(&lanes, &hits, &mut scratch);
            for (i, ray) in rays.iter().enumerate() {
                if let Some((id, t)) = hits.get(i) {
                    let record = scene.record_of(&scratch.records, i);
                    hit_lanes += usize::from(record.self_shadow.distance > 0.0);
                    let single = format!("{:?}", scene.surface(ray, id, t));
                    prop_assert_eq!(format!("{record:?}"), single);
                }
            }
        }
        Ok(hit_lanes)
    }

    proptest! {
        /// The hit records of a packet are those of its rays taken one by one, bit for
        /// bit: triangles and quad halves with random vertex normals, spheres and quads
        /// mixed in one packet, and a voxel surface whose corners have envelope heights.
        #[test]
        fn packet_records_are_the_records_of_single_rays(
            seed in 0u64..1_000_000, n in 1u32..120, spread in 0.2f32..4.0, count in 1usize..=8,
        ) {
            let (soup, _) = soup_with(seed, n, spread, true);
            check(&soup, seed, count, spread)?;
            let torus = torus_scene();
            prop_assert!(torus.meshes[0].skip > 0.0, "the torus has envelope heights");
            let lifted = check(&torus, seed, count, 6.0)?;
            prop_assert!(lifted > 0, "some hits are lifted onto the envelope");
        }
    }

    /// `shade_faces_avx2` of `N`-corner faces with random corners, normals, heights and
    /// rays against the single-hit arithmetic of [`Scene::surface`] lane by lane; in lanes
    /// 6 and 7 the fallbacks for normals that do not normalize and for a lifted point that
    /// is not finite.
    #[allow(clippy::needless_range_loop)] // `i` indexes the lanes of several arrays.
    fn check_lanes<const N: usize>(seed: u64) -> Result<(), TestCaseError> {
        let mut s = Sampler::new(seed, 7);
        let r = |s: &mut Sampler| s.next_f32() * 2.0 - 1.0;
        let v = |s: &mut Sampler| Vec3::new(r(s), r(s), r(s));
        let mut faces = Faces::<N>::empty();
        let (mut o, mut d, mut t) = (V8::default(), V8::default(), [0.0f32; LANES]);
        for i in 0..LANES {
            let (v0, e1, e2) = (v(&mut s), v(&mut s), v(&mut s));
            // The hit: a point of the face's plane near the triangle, seen from `origin`.
            let (a, b) = (0.5 + 0.8 * r(&mut s), 0.5 + 0.8 * r(&mut s));
            let point = v0 + e1 * a * 0.5 + e2 * b * 0.5;
            let origin = point + v(&mut s) * 3.0;
            t[i] = (point - origin).length();
            o.put(i, origin);
            d.put(i, (point - origin).normalize_or(Vec3::Z));
            let pos = [v0, v0 + e1, v0 + e2, v0 + e1 + e2];
            let corners: [(Vec3, Vec3, [f32; 2]); 4] = std::array::from_fn(|k| {
                let n = (v(&mut s) * 0.6 + Vec3::new(0.2, 0.3, 1.0)).normalize_or(Vec3::Z);
                let h = [
                    (r(&mut s) + 1.0) * 0.2 * r(&mut s).max(0.0),
                    (r(&mut s) + 1.0) * 0.2,
                ];
                // Degenerate lanes: no normal to interpolate, and heights so large that
                // the lifted point overflows.
                let (n, h) = match i {
                    6 => (Vec3::ZERO, h),
                    7 => (n, [f32::MAX; 2]),
                    _ => (n, h),
                };
                (pos[k] + v(&mut s) * 0.05 * k as f32, n, h)
            });
            put_face(&mut faces, i, (v0, e1, e2), |k| corners[k]);
            faces.second[i] = u8::from(r(&mut s) < 0.0);
        }
        let rays: Vec<Ray> = (0..LANES).map(|i| Ray::new(o.get(i), d.get(i))).collect();
        if !crate::accel::simd::avx2_detected() {
            return Ok(());
        }
        // SAFETY: the CPU has AVX2.
        let lanes_out = unsafe { shade_faces_avx2(&Lanes::of_rays(&rays), &t, &faces) };
        for i in 0..LANES {
            let ray = Ray::new(o.get(i), d.get(i));
            let point = ray.at(t[i]);
            let (v0, e1, e2) = (faces.v0.get(i), faces.e1.get(i), faces.e2.get(i));
            let ng = Vec3::from(glam::Vec3A::from(e1).cross(glam::Vec3A::from(e2))).normalize();
            let (b1, b2) = super::super::barycentrics(v0, e1, e2, point);
            let w: [f32; N] = if N == 3 {
                std::array::from_fn(|k| [1.0 - b1 - b2, b1, b2][k])
            } else {
                let q = crate::mesh::quad_weights(b1, b2, faces.second[i] == 1);
                std::array::from_fn(|k| q[k])
            };
            let pos = std::array::from_fn(|k| faces.pos[k].get(i));
            let n = std::array::from_fn(|k| faces.n[k].get(i));
            let h = std::array::from_fn(|k| [faces.h[k][0][i], faces.h[k][1][i]]);
            let (ns, lifted, envelope, side) =
                super::super::smooth_point(point, ng, -ray.dir, &pos, &n, &h, &w);
            let single = format!("{point:?} {ng:?} {ns:?} {lifted:?} {envelope} {side:?}");
            let packed = format!(
                "{:?} {:?} {:?} {:?} {} {:?}",
                lanes_out.point.get(i),
                lanes_out.ng.get(i),
                lanes_out.ns.get(i),
                lanes_out.lifted.get(i),
                lanes_out.envelope >> i & 1 == 1,
                if envelope { lanes_out.side[i] } else { side },
            );
            prop_assert_eq!(packed, single, "lane {}", i);
        }
        Ok(())
    }

    proptest! {
        /// The lane arithmetic of smooth-shaded faces is the single-hit arithmetic bit for
        /// bit, for triangles and quad halves with random corners, normals, envelope
        /// heights and rays (lifts onto the envelope that the clamp at zero cuts off
        /// included).
        #[test]
        fn lane_arithmetic_is_the_single_hit_arithmetic(seed in 0u64..1_000_000) {
            check_lanes::<3>(seed)?;
            check_lanes::<4>(seed)?;
        }
    }
}
