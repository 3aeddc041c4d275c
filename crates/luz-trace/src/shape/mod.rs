//! Shapes: what the scene's objects are made of ([`Primitive`]: spheres, quads, meshes),
//! what each becomes in the scene (its [`Object`], its BVH [`Leaf`]s, a quad's
//! precomputed geometry, a mesh's shading data, an emissive shape's area light), and the
//! ray tests of the leaves ([`intersect`]).
//!
//! A new shape is added here: a [`Primitive`] variant, its arm in [`Primitive::add_to`]
//! (its leaves and object), and, if it needs one, a [`Leaf`] variant with its bounds and
//! ray test in [`Leaf::aabb`] and [`Leaf::intersect`]; then the scene file's
//! `[[shapes]]` reader (`scene_file/shapes.rs`) and the hit record
//! (`Scene::surface`, `scene/query.rs`) learn its name and its shading frame.

pub mod intersect;

pub(crate) use intersect::{QuadGeometry, T_MIN, intersect_sphere, intersect_triangle};

use crate::error::{Result, TraceError};
use crate::light::{AreaLight, Emitter, LinearPolarization};
use crate::mesh::Mesh;
use crate::scene::smooth::{envelope_heights, normal_orientation};
use glam::{Vec3, Vec3A};
use obvhs::aabb::Aabb;

/// What an object is made of, geometrically.
#[derive(Debug, Clone, PartialEq)]
pub enum Primitive {
    /// A sphere.
    Sphere {
        /// Centre.
        centre: Vec3,
        /// Radius (> 0).
        radius: f32,
    },
    /// The parallelogram `corner + s·u + t·v`, `s, t ∈ [0, 1]`; front side `u × v`.
    Quad {
        /// Corner.
        corner: Vec3,
        /// First edge (also the object's reference axis for polarizers and patterns).
        u: Vec3,
        /// Second edge.
        v: Vec3,
    },
    /// A triangle/quad mesh (possibly with vertex normals).
    Mesh(Mesh),
}

/// One shape of a scene: its material, reference axis (polarizers, patterns) and mesh
/// data, if it is a mesh.
#[derive(Debug, Clone)]
pub(crate) struct Object {
    /// Index into the scene's materials.
    pub(crate) material: u32,
    /// Reference axis of polarizing and pattern materials.
    pub(crate) axis: Vec3,
    /// Index into the scene's meshes.
    pub(crate) mesh: Option<u32>,
}

/// Per-mesh shading data: normals and which triangles are quad halves.
#[derive(Debug, Clone)]
pub(crate) struct MeshData {
    pub(crate) normals: Option<Vec<Vec3>>,
    /// Vertex positions (the corners of quads for shading).
    pub(crate) positions: Vec<Vec3>,
    /// Envelope heights per vertex (see [`envelope_heights`]); empty without normals.
    pub(crate) heights: Vec<[f32; 2]>,
    /// Distance of the near-origin shadow rule ([`crate::scene::SelfShadow`]); 0 without heights.
    pub(crate) skip: f32,
    /// +1 when the vertex normals agree with the winding over the mesh as a whole, −1 when
    /// they point against it (an inward-wound file with outward normals, or the reverse).
    /// One sign per mesh: a few normals that lean past their face at a thin feature keep
    /// their direction instead of being flipped into the object.
    pub(crate) orientation: f32,
    /// Per BVH triangle of the mesh: vertex indices (4th = quad's last) and kind
    /// (0 triangle, 1 first quad half, 2 second quad half).
    pub(crate) faces: Vec<([u32; 4], u8)>,
}

/// A leaf of the BVH: one triangle (of a mesh, quads as two), a sphere or a quad, with
/// its object. The scene's leaf form of a [`Primitive`]: a mesh becomes one leaf per
/// triangle, a sphere or quad one leaf.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Leaf {
    Tri {
        v0: Vec3A,
        e1: Vec3A,
        e2: Vec3A,
        object: u32,
        face: u32,
    },
    Sphere {
        centre: Vec3A,
        radius: f32,
        object: u32,
    },
    Quad {
        /// Index into `Scene::quads`.
        quad: u32,
        object: u32,
    },
}

impl Leaf {
    pub(crate) fn object(&self) -> u32 {
        match *self {
            Leaf::Tri { object, .. } | Leaf::Sphere { object, .. } | Leaf::Quad { object, .. } => {
                object
            }
        }
    }

    pub(crate) fn aabb(&self, quads: &[Quad]) -> Aabb {
        match *self {
            Leaf::Tri { v0, e1, e2, .. } => Aabb::from_points(&[v0, v0 + e1, v0 + e2]),
            Leaf::Sphere { centre, radius, .. } => {
                Aabb::new(centre - Vec3A::splat(radius), centre + Vec3A::splat(radius))
            }
            Leaf::Quad { quad, .. } => {
                let q = &quads[quad as usize];
                let (c, u, v) = (q.geometry.corner, q.u, q.v);
                Aabb::from_points(&[c, c + u, c + v, c + u + v])
            }
        }
    }

    /// Ray parameter of the hit in `(T_MIN, tmax)`, or infinity.
    #[inline(always)]
    pub(crate) fn intersect(&self, quads: &[Quad], o: Vec3A, d: Vec3A, tmax: f32) -> f32 {
        match *self {
            Leaf::Tri { v0, e1, e2, .. } => {
                intersect_triangle(v0, e1, e2, o, d, T_MIN, tmax).map_or(f32::INFINITY, |h| h.0)
            }
            Leaf::Sphere { centre, radius, .. } => {
                intersect_sphere(centre.into(), radius, o.into(), d.into(), T_MIN, tmax)
                    .unwrap_or(f32::INFINITY)
            }
            Leaf::Quad { quad, .. } => quads[quad as usize]
                .geometry
                .intersect(o, d, T_MIN, tmax)
                .map_or(f32::INFINITY, |h| h.0),
        }
    }
}

/// A quad primitive: its edges, the precomputed intersection data and its unit normal.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Quad {
    pub(crate) u: Vec3A,
    pub(crate) v: Vec3A,
    pub(crate) geometry: QuadGeometry,
    /// `u × v` normalized, the geometric and shading normal of every hit.
    pub(crate) normal: Vec3,
}

/// What a scene's shapes become, in the order they are added.
#[derive(Debug, Default)]
pub(crate) struct Parts {
    /// One per shape.
    pub(crate) objects: Vec<Object>,
    /// One per mesh.
    pub(crate) meshes: Vec<MeshData>,
    /// The BVH leaves (in the order added; the BVH build reorders them).
    pub(crate) leaves: Vec<Leaf>,
    /// One per quad.
    pub(crate) quads: Vec<Quad>,
    /// One per emissive sphere or quad.
    pub(crate) area_lights: Vec<AreaLight>,
}

/// How a shape is used: its object index, material and axis, and the emission of its
/// material (radiance, and the polarization angle of a polarized emitter).
#[derive(Debug, Clone, Copy)]
pub(crate) struct ShapeUse {
    /// Object index (the shape's index in the builder).
    pub(crate) object: u32,
    /// Material index.
    pub(crate) material: u32,
    /// Reference axis, if given.
    pub(crate) axis: Option<Vec3>,
    /// Radiance of an emissive material.
    pub(crate) emissive: Option<Vec3>,
    /// Polarization angle (degrees) of a polarized emitter.
    pub(crate) polarization: Option<f32>,
}

impl Primitive {
    /// Adds this shape, used as `at`, to `parts`: its object, its leaves, and its area
    /// light if its material emits (an error for a mesh: meshes cannot be emitters).
    pub(crate) fn add_to(self, parts: &mut Parts, at: &ShapeUse) -> Result<()> {
        match self {
            Primitive::Sphere { centre, radius } => add_sphere(parts, at, centre, radius),
            Primitive::Quad { corner, u, v } => add_quad(parts, at, corner, u, v),
            Primitive::Mesh(mesh) => add_mesh(parts, at, mesh)?,
        }
        Ok(())
    }
}

/// [`Primitive::add_to`] of a sphere.
fn add_sphere(parts: &mut Parts, at: &ShapeUse, centre: Vec3, radius: f32) {
    parts.leaves.push(Leaf::Sphere {
        centre: centre.into(),
        radius,
        object: at.object,
    });
    parts.objects.push(Object {
        material: at.material,
        axis: at.axis.unwrap_or(Vec3::X),
        mesh: None,
    });
    if let Some(radiance) = at.emissive {
        parts.area_lights.push(AreaLight {
            emitter: Emitter::Sphere { centre, radius },
            radiance,
            object: at.object,
            polarization: at.polarization.map(|angle_deg| LinearPolarization {
                axis: at.axis.unwrap_or(Vec3::X),
                angle_deg,
            }),
        });
    }
}

/// [`Primitive::add_to`] of a quad.
fn add_quad(parts: &mut Parts, at: &ShapeUse, corner: Vec3, u: Vec3, v: Vec3) {
    parts.leaves.push(Leaf::Quad {
        quad: parts.quads.len() as u32,
        object: at.object,
    });
    let geometry = QuadGeometry::new(corner, u, v);
    parts.quads.push(Quad {
        u: u.into(),
        v: v.into(),
        geometry,
        normal: Vec3::from(geometry.n).normalize(),
    });
    parts.objects.push(Object {
        material: at.material,
        axis: at.axis.unwrap_or(u.normalize()),
        mesh: None,
    });
    if let Some(radiance) = at.emissive {
        parts.area_lights.push(AreaLight {
            emitter: Emitter::Quad { corner, u, v },
            radiance,
            object: at.object,
            polarization: at.polarization.map(|angle_deg| LinearPolarization {
                axis: at.axis.unwrap_or(u.normalize()),
                angle_deg,
            }),
        });
    }
}

/// [`Primitive::add_to`] of a mesh: one leaf per triangle (two per quad; degenerate ones
/// dropped) and its shading data.
fn add_mesh(parts: &mut Parts, at: &ShapeUse, mesh: Mesh) -> Result<()> {
    if at.emissive.is_some() {
        return Err(TraceError::invalid(
            format!("shapes[{}].material", at.object),
            "emissive",
            "meshes cannot be emitters (use quads or spheres)",
        ));
    }
    let mesh_id = parts.meshes.len() as u32;
    let p = &mesh.positions;
    let mut faces = Vec::with_capacity(mesh.triangles.len() + 2 * mesh.quads.len());
    let mut push_tri = |a: u32, b: u32, c: u32, idx: [u32; 4], kind: u8, leaves: &mut Vec<Leaf>| {
        let v0 = p[a as usize];
        let e1 = p[b as usize] - v0;
        let e2 = p[c as usize] - v0;
        if e1.cross(e2).length_squared() == 0.0 {
            return;
        }
        leaves.push(Leaf::Tri {
            v0: v0.into(),
            e1: e1.into(),
            e2: e2.into(),
            object: at.object,
            face: faces.len() as u32,
        });
        faces.push((idx, kind));
    };
    for t in &mesh.triangles {
        push_tri(
            t[0],
            t[1],
            t[2],
            [t[0], t[1], t[2], 0],
            0,
            &mut parts.leaves,
        );
    }
    for q in &mesh.quads {
        push_tri(q[0], q[1], q[2], *q, 1, &mut parts.leaves);
        push_tri(q[0], q[2], q[3], *q, 2, &mut parts.leaves);
    }
    let (heights, skip) = match &mesh.normals {
        Some(n) => envelope_heights(&mesh.positions, n, &mesh.triangles, &mesh.quads),
        None => (Vec::new(), 0.0),
    };
    let orientation = mesh.normals.as_ref().map_or(1.0, |n| {
        normal_orientation(&mesh.positions, n, &mesh.triangles, &mesh.quads)
    });
    // Heights are per side of the file's normals; the shading turns the normals by
    // `orientation`, so the sides swap with it.
    let heights = if orientation < 0.0 {
        heights.into_iter().map(|[a, b]| [b, a]).collect()
    } else {
        heights
    };
    parts.meshes.push(MeshData {
        heights,
        skip,
        orientation,
        positions: if mesh.normals.is_some() && !mesh.quads.is_empty() {
            mesh.positions.clone()
        } else {
            Vec::new()
        },
        normals: mesh.normals,
        faces,
    });
    parts.objects.push(Object {
        material: at.material,
        axis: at.axis.unwrap_or(Vec3::X),
        mesh: Some(mesh_id),
    });
    Ok(())
}
