//! The built scene: objects, materials, lights and the BVH (obvhs CWBVH), with the
//! closest-hit and shadow queries the integrators use.

use crate::camera::Camera;
use crate::error::{Result, TraceError, direction, finite, positive};
use crate::light::{AreaLight, Emitter, LinearPolarization, PointLight};
use crate::material::Material;
use crate::mesh::{Mesh, quad_weights};
use crate::primitive::{QuadGeometry, T_MIN, intersect_sphere, intersect_triangle};
use crate::ray::{Ray, perpendicular};
use glam::{UVec2, Vec3, Vec3A};
use obvhs::BvhBuildParams;
use obvhs::aabb::Aabb;
use obvhs::cwbvh::builder::build_cwbvh;
use obvhs::cwbvh::{CwBvh, Traversal};
use obvhs::faststack::FastStack;
use std::time::Duration;

/// Which integrator renders the scene.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IntegratorKind {
    /// The thesis's local Phong model without ambient term (SPEC §4).
    Local,
    /// Recursive Whitted-style ray tracing (SPEC §8).
    Whitted,
}

/// How the radiance type is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PolarizationMode {
    /// Polarized path iff a light or material polarizes.
    Auto,
    /// Always the polarized path (e.g. to see Fresnel polarization of mirrors and glass).
    On,
    /// Always plain RGB.
    Off,
}

/// Render settings stored with the scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RenderSettings {
    /// Integrator.
    pub integrator: IntegratorKind,
    /// Maximum number of specular bounces (whitted).
    pub max_depth: u32,
    /// Samples (camera rays) per pixel.
    pub spp: u32,
    /// Samples per area light per shading point.
    pub area_samples: u32,
    /// Shadow rays on/off (local integrator; whitted always casts them).
    pub shadows: bool,
    /// Seed of the sampler.
    pub seed: u64,
    /// Radiance of rays that leave the scene.
    pub background: Vec3,
    /// Radiance type choice.
    pub polarization: PolarizationMode,
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings {
            integrator: IntegratorKind::Whitted,
            max_depth: 5,
            spp: 1,
            area_samples: 16,
            shadows: true,
            seed: 0,
            background: Vec3::ZERO,
            polarization: PolarizationMode::Auto,
        }
    }
}

/// Handle of a material in a [`SceneBuilder`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MaterialId(pub u32);

/// What an object is made of, geometrically.
#[derive(Debug, Clone, PartialEq)]
pub enum Primitive {
    /// A sphere.
    Sphere {
        /// Centre.
        center: Vec3,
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

#[derive(Debug, Clone)]
struct Object {
    material: u32,
    axis: Vec3,
    mesh: Option<u32>,
}

/// Per-mesh shading data: normals and which triangles are quad halves.
#[derive(Debug, Clone)]
struct MeshData {
    normals: Option<Vec<Vec3>>,
    /// Per BVH triangle of the mesh: vertex indices (4th = quad's last) and kind
    /// (0 triangle, 1 first quad half, 2 second quad half).
    faces: Vec<([u32; 4], u8)>,
}

#[derive(Debug, Clone, Copy)]
enum Prim {
    Tri {
        v0: Vec3A,
        e1: Vec3A,
        e2: Vec3A,
        object: u32,
        face: u32,
    },
    Sphere {
        center: Vec3A,
        radius: f32,
        object: u32,
    },
    Quad {
        /// Index into `Scene::quads`.
        quad: u32,
        object: u32,
    },
}

impl Prim {
    fn object(&self) -> u32 {
        match *self {
            Prim::Tri { object, .. } | Prim::Sphere { object, .. } | Prim::Quad { object, .. } => {
                object
            }
        }
    }

    fn aabb(&self, quads: &[Quad]) -> Aabb {
        match *self {
            Prim::Tri { v0, e1, e2, .. } => Aabb::from_points(&[v0, v0 + e1, v0 + e2]),
            Prim::Sphere { center, radius, .. } => {
                Aabb::new(center - Vec3A::splat(radius), center + Vec3A::splat(radius))
            }
            Prim::Quad { quad, .. } => {
                let q = &quads[quad as usize];
                let (c, u, v) = (q.geometry.corner, q.u, q.v);
                Aabb::from_points(&[c, c + u, c + v, c + u + v])
            }
        }
    }

    /// Ray parameter of the hit in `(T_MIN, tmax)`, or infinity.
    #[inline(always)]
    fn intersect(&self, quads: &[Quad], o: Vec3A, d: Vec3A, tmax: f32) -> f32 {
        match *self {
            Prim::Tri { v0, e1, e2, .. } => {
                intersect_triangle(v0, e1, e2, o, d, T_MIN, tmax).map_or(f32::INFINITY, |h| h.0)
            }
            Prim::Sphere { center, radius, .. } => {
                intersect_sphere(center.into(), radius, o.into(), d.into(), T_MIN, tmax)
                    .unwrap_or(f32::INFINITY)
            }
            Prim::Quad { quad, .. } => quads[quad as usize]
                .geometry
                .intersect(o, d, T_MIN, tmax)
                .map_or(f32::INFINITY, |h| h.0),
        }
    }
}

/// A quad primitive: its edges and the precomputed intersection data.
#[derive(Debug, Clone, Copy)]
struct Quad {
    u: Vec3A,
    v: Vec3A,
    geometry: QuadGeometry,
}

/// Reusable BVH traversal state for a sequence of ray queries on one thread (SPEC §8
/// timings): reusing it saves clearing a fresh traversal stack for every ray.
#[derive(Default)]
pub struct RayQuery {
    state: Traversal,
}

impl std::fmt::Debug for RayQuery {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("RayQuery")
    }
}

/// A pass-through polarizing filter object, ready to apply (SPEC §7): the object's
/// reference axis and its material's angle (as cosine and sine), mask and transmittance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Filter {
    /// The object's reference axis.
    pub axis: Vec3,
    /// Cosine of the transmission axis's angle from the reference axis.
    pub cos: f32,
    /// Sine of that angle.
    pub sin: f32,
    /// Polarized channels (red, green, blue).
    pub mask: [bool; 3],
    /// Transmittance of the polarized channels along the axis.
    pub transmittance: f32,
    /// A retarder's or diattenuator's Mueller matrix in its own frame (x = the turned
    /// axis); `None` for an ideal polarizer (`mask`, `transmittance`).
    pub element: Option<[[f32; 4]; 4]>,
}

impl Filter {
    /// The transmission axis for light propagating along unit `prop`: the reference axis
    /// projected perpendicular to `prop`, turned by the angle right-handedly about `prop`.
    #[inline]
    pub fn axis_across(&self, prop: Vec3) -> Vec3 {
        let p = perpendicular(self.axis, prop);
        p * self.cos + prop.cross(p) * self.sin
    }
}

/// A polarizing filter crossed by a ray (SPEC §7).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilterHit {
    /// Ray parameter of the crossing.
    pub t: f32,
    /// Primitive index (a primitive is recorded once even if the BVH meets it twice).
    pub prim: u32,
    /// The filter.
    pub filter: Filter,
}

/// The traversal-order octant code of a direction (obvhs's CWBVH child ordering).
#[inline(always)]
fn octant_inv4(d: Vec3A) -> u32 {
    (if d.x < 0.0 { 0 } else { 0x0404_0404 })
        | (if d.y < 0.0 { 0 } else { 0x0202_0202 })
        | (if d.z < 0.0 { 0 } else { 0x0101_0101 })
}

/// A surface point found by a ray.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interaction {
    /// Ray parameter.
    pub t: f32,
    /// Position.
    pub point: Vec3,
    /// Unit geometric normal (outward: by winding for meshes/quads, radial for spheres).
    pub geometric_normal: Vec3,
    /// Unit shading normal (interpolated vertex normals when the mesh has them).
    pub shading_normal: Vec3,
    /// Object index.
    pub object: u32,
    /// Material index.
    pub material: u32,
    /// The object's reference axis (orientation of polarizers and patterns).
    pub axis: Vec3,
    /// Origin for shadow rays: for smooth-shaded meshes the hit point lifted onto the
    /// vertices' tangent planes (Hanika 2021, "Hacking the shadow terminator"), so coarse
    /// meshes show no faceted terminator; elsewhere the hit point.
    pub shadow_point: Vec3,
}

/// A scene ready to render.
#[derive(Debug, Clone)]
pub struct Scene {
    /// The camera.
    pub camera: Camera,
    /// Render settings.
    pub settings: RenderSettings,
    materials: Vec<Material>,
    objects: Vec<Object>,
    meshes: Vec<MeshData>,
    prims: Vec<Prim>,
    quads: Vec<Quad>,
    bvh: CwBvh,
    /// Point lights.
    pub point_lights: Vec<PointLight>,
    /// Area lights (emissive objects).
    pub area_lights: Vec<AreaLight>,
    has_filters: bool,
    /// Per primitive (BVH order): index into `filters`, or `u32::MAX` for opaque ones.
    prim_filter: Vec<u32>,
    /// The filter objects.
    filters: Vec<Filter>,
}

/// Builds a [`Scene`] from materials, shapes and lights.
#[derive(Debug, Clone)]
pub struct SceneBuilder {
    camera: Camera,
    settings: RenderSettings,
    materials: Vec<Material>,
    shapes: Vec<(Primitive, u32, Option<Vec3>)>,
    point_lights: Vec<PointLight>,
}

impl SceneBuilder {
    /// An empty scene seen by `camera`.
    pub fn new(camera: Camera) -> Self {
        SceneBuilder {
            camera,
            settings: RenderSettings::default(),
            materials: Vec::new(),
            shapes: Vec::new(),
            point_lights: Vec::new(),
        }
    }

    /// Replaces the settings.
    pub fn settings(mut self, settings: RenderSettings) -> Self {
        self.settings = settings;
        self
    }

    /// Mutable access to the settings.
    pub fn settings_mut(&mut self) -> &mut RenderSettings {
        &mut self.settings
    }

    /// Adds a material (validated) and returns its handle.
    pub fn material(&mut self, m: Material) -> Result<MaterialId> {
        m.validate(&format!("materials[{}]", self.materials.len()))?;
        self.materials.push(m);
        Ok(MaterialId(self.materials.len() as u32 - 1))
    }

    /// Adds a shape made of material `m`; `axis` overrides the object's reference axis
    /// (default: a quad's `u` edge, else world x).
    pub fn shape(&mut self, shape: Primitive, m: MaterialId, axis: Option<Vec3>) -> Result<()> {
        let field = format!("shapes[{}]", self.shapes.len());
        if m.0 as usize >= self.materials.len() {
            return Err(TraceError::invalid(
                format!("{field}.material"),
                m.0,
                "must be a material added to this builder",
            ));
        }
        match &shape {
            Primitive::Sphere { center, radius } => {
                finite(&format!("{field}.center"), *center)?;
                positive(&format!("{field}.radius"), *radius)?;
            }
            Primitive::Quad { corner, u, v } => {
                finite(&format!("{field}.corner"), *corner)?;
                finite(&format!("{field}.u"), *u)?;
                finite(&format!("{field}.v"), *v)?;
                if u.cross(*v).length_squared() < 1e-20 {
                    return Err(TraceError::invalid(
                        format!("{field}.u/v"),
                        format!("{u:?}, {v:?}"),
                        "edges must span a parallelogram (not parallel, not zero)",
                    ));
                }
            }
            Primitive::Mesh(mesh) => mesh.validate(&field)?,
        }
        let axis = match axis {
            Some(a) => Some(direction(&format!("{field}.axis"), a)?),
            None => None,
        };
        self.shapes.push((shape, m.0, axis));
        Ok(())
    }

    /// Adds a point light.
    pub fn point_light(&mut self, l: PointLight) {
        self.point_lights.push(l);
    }

    /// Builds the BVH and the light list.
    pub fn build(self) -> Result<Scene> {
        let mut objects = Vec::new();
        let mut meshes = Vec::new();
        let mut prims = Vec::new();
        let mut quads = Vec::new();
        let mut area_lights = Vec::new();
        for (i, (shape, material, axis)) in self.shapes.into_iter().enumerate() {
            let object = i as u32;
            let (emissive, polarization) = match &self.materials[material as usize] {
                Material::Emissive { radiance } => (Some(*radiance), None),
                Material::PolarizedEmissive {
                    radiance,
                    angle_deg,
                } => (Some(*radiance), Some(*angle_deg)),
                _ => (None, None),
            };
            match shape {
                Primitive::Sphere { center, radius } => {
                    prims.push(Prim::Sphere {
                        center: center.into(),
                        radius,
                        object,
                    });
                    objects.push(Object {
                        material,
                        axis: axis.unwrap_or(Vec3::X),
                        mesh: None,
                    });
                    if let Some(radiance) = emissive {
                        area_lights.push(AreaLight {
                            emitter: Emitter::Sphere { center, radius },
                            radiance,
                            object,
                            polarization: polarization.map(|angle_deg| LinearPolarization {
                                axis: axis.unwrap_or(Vec3::X),
                                angle_deg,
                            }),
                        });
                    }
                }
                Primitive::Quad { corner, u, v } => {
                    prims.push(Prim::Quad {
                        quad: quads.len() as u32,
                        object,
                    });
                    quads.push(Quad {
                        u: u.into(),
                        v: v.into(),
                        geometry: QuadGeometry::new(corner, u, v),
                    });
                    objects.push(Object {
                        material,
                        axis: axis.unwrap_or(u.normalize()),
                        mesh: None,
                    });
                    if let Some(radiance) = emissive {
                        area_lights.push(AreaLight {
                            emitter: Emitter::Quad { corner, u, v },
                            radiance,
                            object,
                            polarization: polarization.map(|angle_deg| LinearPolarization {
                                axis: axis.unwrap_or(u.normalize()),
                                angle_deg,
                            }),
                        });
                    }
                }
                Primitive::Mesh(mesh) => {
                    if emissive.is_some() {
                        return Err(TraceError::invalid(
                            format!("shapes[{i}].material"),
                            "emissive",
                            "meshes cannot be emitters (use quads or spheres)",
                        ));
                    }
                    let mesh_id = meshes.len() as u32;
                    let p = &mesh.positions;
                    let mut faces = Vec::with_capacity(mesh.triangles.len() + 2 * mesh.quads.len());
                    let mut push_tri =
                        |a: u32, b: u32, c: u32, idx: [u32; 4], kind: u8, prims: &mut Vec<Prim>| {
                            let v0 = p[a as usize];
                            let e1 = p[b as usize] - v0;
                            let e2 = p[c as usize] - v0;
                            if e1.cross(e2).length_squared() == 0.0 {
                                return;
                            }
                            prims.push(Prim::Tri {
                                v0: v0.into(),
                                e1: e1.into(),
                                e2: e2.into(),
                                object,
                                face: faces.len() as u32,
                            });
                            faces.push((idx, kind));
                        };
                    for t in &mesh.triangles {
                        push_tri(t[0], t[1], t[2], [t[0], t[1], t[2], 0], 0, &mut prims);
                    }
                    for q in &mesh.quads {
                        push_tri(q[0], q[1], q[2], *q, 1, &mut prims);
                        push_tri(q[0], q[2], q[3], *q, 2, &mut prims);
                    }
                    meshes.push(MeshData {
                        normals: mesh.normals,
                        faces,
                    });
                    objects.push(Object {
                        material,
                        axis: axis.unwrap_or(Vec3::X),
                        mesh: Some(mesh_id),
                    });
                }
            }
        }
        let bvh = if prims.is_empty() {
            CwBvh::default()
        } else {
            let aabbs: Vec<Aabb> = prims.iter().map(|p| p.aabb(&quads)).collect();
            let bvh = build_cwbvh(
                &aabbs,
                BvhBuildParams::medium_build(),
                &mut Duration::default(),
            );
            prims = bvh
                .primitive_indices
                .iter()
                .map(|&i| prims[i as usize])
                .collect();
            bvh
        };
        let has_filters = objects
            .iter()
            .any(|o| self.materials[o.material as usize].is_filter());
        let mut filters = Vec::new();
        let mut filter_of_object = vec![u32::MAX; objects.len()];
        for (i, o) in objects.iter().enumerate() {
            let m = &self.materials[o.material as usize];
            let (angle_deg, mask, transmittance) = match *m {
                Material::Polarizer {
                    angle_deg,
                    mask,
                    transmittance,
                } => (angle_deg, mask, transmittance),
                Material::Retarder { angle_deg, .. } | Material::Diattenuator { angle_deg, .. } => {
                    (angle_deg, [true; 3], 1.0)
                }
                _ => continue,
            };
            let (sin, cos) = angle_deg.to_radians().sin_cos();
            filter_of_object[i] = filters.len() as u32;
            filters.push(Filter {
                axis: o.axis,
                cos,
                sin,
                mask,
                transmittance,
                element: m.element_matrix(),
            });
        }
        let prim_filter = prims
            .iter()
            .map(|p| filter_of_object[p.object() as usize])
            .collect();
        Ok(Scene {
            camera: self.camera,
            settings: self.settings,
            materials: self.materials,
            objects,
            meshes,
            prims,
            quads,
            bvh,
            point_lights: self.point_lights,
            area_lights,
            has_filters,
            prim_filter,
            filters,
        })
    }
}

impl Scene {
    /// The materials, by index.
    pub fn materials(&self) -> &[Material] {
        &self.materials
    }

    /// Number of primitives in the BVH (triangles, spheres, quads).
    pub fn primitive_count(&self) -> usize {
        self.prims.len()
    }

    /// True if the scene needs the polarized radiance type (SPEC §8): a polarized light or
    /// a polarizing material, or polarization forced on.
    pub fn needs_polarization(&self) -> bool {
        match self.settings.polarization {
            PolarizationMode::On => true,
            PolarizationMode::Off => false,
            PolarizationMode::Auto => {
                self.point_lights.iter().any(|l| l.polarization.is_some())
                    || self
                        .objects
                        .iter()
                        .any(|o| self.materials[o.material as usize].is_polarizing())
            }
        }
    }

    /// True if some object is a pass-through filter.
    pub fn has_filters(&self) -> bool {
        self.has_filters
    }

    /// The closest surface hit along `ray` (up to `ray.tmax`), filters included.
    pub fn intersect(&self, ray: &Ray) -> Option<Interaction> {
        self.intersect_with(&mut RayQuery::default(), ray)
    }

    /// As [`Scene::intersect`], reusing the traversal state `q`.
    pub fn intersect_with(&self, q: &mut RayQuery, ray: &Ray) -> Option<Interaction> {
        let (o, d) = (Vec3A::from(ray.origin), Vec3A::from(ray.dir));
        let prims = &self.prims;
        let quads = &self.quads;
        let (id, t) = self.closest(q, o, d, ray.tmax, |id, tmax| {
            prims[id].intersect(quads, o, d, tmax)
        })?;
        Some(self.surface(ray, id, t))
    }

    /// The closest hit along `ray` that is not a pass-through filter, in one traversal;
    /// the filters crossed before it (or before `ray.tmax` when nothing is hit) are
    /// appended to `filters`, nearest first (SPEC §7).
    pub fn intersect_through_filters(
        &self,
        q: &mut RayQuery,
        ray: &Ray,
        filters: &mut Vec<FilterHit>,
    ) -> Option<Interaction> {
        if !self.has_filters {
            return self.intersect_with(q, ray);
        }
        let (o, d) = (Vec3A::from(ray.origin), Vec3A::from(ray.dir));
        let start = filters.len();
        let hit = self.closest(q, o, d, ray.tmax, |id, tmax| {
            self.filter_or_intersect(id, o, d, tmax, filters)
        });
        let end_t = hit.map_or(ray.tmax, |h| h.1);
        self.finish_filters(filters, start, end_t);
        hit.map(|(id, t)| self.surface(ray, id, t))
    }

    /// True if nothing opaque lies on the segment from `p` along unit `d` up to `dist`
    /// (filters are skipped: see [`Scene::shadow_ray`]).
    pub fn unoccluded(&self, p: Vec3, d: Vec3, dist: f32) -> bool {
        self.shadow_ray(&mut RayQuery::default(), p, d, dist, &mut Vec::new())
    }

    /// One traversal of the shadow segment from `p` along unit `d` up to `dist`: true if
    /// nothing opaque blocks it, and then `filters` holds the filters crossed, nearest
    /// first (it is cleared first).
    pub fn shadow_ray(
        &self,
        q: &mut RayQuery,
        p: Vec3,
        d: Vec3,
        dist: f32,
        filters: &mut Vec<FilterHit>,
    ) -> bool {
        filters.clear();
        let tmax = dist * (1.0 - 1e-4);
        let (o, d) = (Vec3A::from(p), Vec3A::from(d));
        let prims = &self.prims;
        let quads = &self.quads;
        let free = if self.has_filters {
            self.any_hit(q, o, d, tmax, |id| {
                self.filter_or_intersect(id, o, d, tmax, filters)
            })
        } else {
            self.any_hit(q, o, d, tmax, |id| prims[id].intersect(quads, o, d, tmax))
        };
        if free {
            self.finish_filters(filters, 0, tmax);
        }
        free
    }

    /// Records a filter primitive's crossing (returning infinity: rays pass through it)
    /// or intersects an opaque one.
    #[inline(always)]
    fn filter_or_intersect(
        &self,
        id: usize,
        o: Vec3A,
        d: Vec3A,
        tmax: f32,
        filters: &mut Vec<FilterHit>,
    ) -> f32 {
        let t = self.prims[id].intersect(&self.quads, o, d, tmax);
        if t == f32::INFINITY {
            // A miss, opaque or not (most tests): no filter lookup.
            return t;
        }
        let f = self.prim_filter[id];
        if f != u32::MAX {
            filters.push(FilterHit {
                t,
                prim: id as u32,
                filter: self.filters[f as usize],
            });
            return f32::INFINITY;
        }
        t
    }

    /// The filters crossed by the segment from `p` along unit `d` up to `dist`, nearest
    /// first, whatever else lies on it (for lighting without shadows).
    pub fn filters_on(
        &self,
        q: &mut RayQuery,
        p: Vec3,
        d: Vec3,
        dist: f32,
        filters: &mut Vec<FilterHit>,
    ) {
        filters.clear();
        if !self.has_filters {
            return;
        }
        let tmax = dist * (1.0 - 1e-4);
        let (o, d) = (Vec3A::from(p), Vec3A::from(d));
        self.any_hit(q, o, d, tmax, |id| {
            if self.prim_filter[id] != u32::MAX {
                self.filter_or_intersect(id, o, d, tmax, filters);
            }
            f32::INFINITY
        });
        self.finish_filters(filters, 0, tmax);
    }

    /// Keeps the filter hits from `start` on that lie before `end_t`, sorted nearest
    /// first, each primitive once.
    #[inline(always)]
    fn finish_filters(&self, filters: &mut Vec<FilterHit>, start: usize, end_t: f32) {
        let n = filters.len() - start;
        if n == 1 {
            // One filter met (the usual case): keep it if it lies before `end_t`.
            if filters[start].t >= end_t {
                filters.truncate(start);
            }
        } else if n > 1 {
            Self::finish_filter_hits(filters, start, end_t);
        }
    }

    /// The body of [`Scene::finish_filters`] when some filter was met.
    fn finish_filter_hits(filters: &mut Vec<FilterHit>, start: usize, end_t: f32) {
        let mut kept = start;
        for i in start..filters.len() {
            if filters[i].t < end_t {
                filters[kept] = filters[i];
                kept += 1;
            }
        }
        filters.truncate(kept);
        let tail = &mut filters[start..];
        if tail.len() > 1 {
            tail.sort_unstable_by(|a, b| a.t.total_cmp(&b.t).then(a.prim.cmp(&b.prim)));
            let mut w = start + 1;
            for i in start + 1..filters.len() {
                if filters[i].prim != filters[w - 1].prim {
                    filters[w] = filters[i];
                    w += 1;
                }
            }
            filters.truncate(w);
        }
    }

    /// Resets the traversal state for a ray of direction `d`.
    #[inline(always)]
    fn begin(&self, q: &mut RayQuery, d: Vec3A) {
        let s = &mut q.state;
        s.stack.clear();
        s.current_group = if self.bvh.nodes.is_empty() {
            UVec2::ZERO
        } else {
            UVec2::new(0, 0x8000_0000)
        };
        s.primitive_group = UVec2::ZERO;
        s.oct_inv4 = octant_inv4(d);
        s.traversal_direction = d;
        s.primitive_id = 0;
        s.hitmask = 0;
    }

    /// Closest-hit traversal; `prim(id, tmax)` returns the hit parameter or infinity.
    #[inline(always)]
    fn closest(
        &self,
        q: &mut RayQuery,
        o: Vec3A,
        d: Vec3A,
        tmax: f32,
        mut prim: impl FnMut(usize, f32) -> f32,
    ) -> Option<(usize, f32)> {
        if self.prims.is_empty() {
            return None;
        }
        self.begin(q, d);
        let mut ray = obvhs::ray::Ray::new(o, d, 0.0, tmax);
        let mut best = u32::MAX;
        let mut node;
        obvhs::traverse!(
            self.bvh,
            node,
            q.state,
            node.intersect_ray(&ray, q.state.oct_inv4),
            {
                let t = prim(q.state.primitive_id as usize, ray.tmax);
                if t < ray.tmax {
                    best = q.state.primitive_id;
                    ray.tmax = t;
                }
            }
        );
        (best != u32::MAX).then_some((best as usize, ray.tmax))
    }

    /// Any-hit traversal: true if `prim(id)` is infinite for every primitive met.
    #[inline(always)]
    fn any_hit(
        &self,
        q: &mut RayQuery,
        o: Vec3A,
        d: Vec3A,
        tmax: f32,
        mut prim: impl FnMut(usize) -> f32,
    ) -> bool {
        if self.prims.is_empty() {
            return true;
        }
        self.begin(q, d);
        let ray = obvhs::ray::Ray::new(o, d, 0.0, tmax);
        let mut node;
        let mut free = true;
        'outer: {
            obvhs::traverse!(
                self.bvh,
                node,
                q.state,
                node.intersect_ray(&ray, q.state.oct_inv4),
                {
                    if prim(q.state.primitive_id as usize) < tmax {
                        free = false;
                        break 'outer;
                    }
                }
            );
        }
        free
    }

    fn surface(&self, ray: &Ray, id: usize, t: f32) -> Interaction {
        self.surface_of(ray, &self.prims[id], t)
    }

    fn surface_of(&self, ray: &Ray, prim: &Prim, t: f32) -> Interaction {
        let point = ray.at(t);
        let object = prim.object();
        let obj = &self.objects[object as usize];
        let mut shadow_point = point;
        let (ng, ns) = match *prim {
            Prim::Sphere { center, .. } => {
                let n = (point - Vec3::from(center)).normalize();
                (n, n)
            }
            Prim::Quad { quad, .. } => {
                let n = Vec3::from(self.quads[quad as usize].geometry.n).normalize();
                (n, n)
            }
            Prim::Tri {
                v0, e1, e2, face, ..
            } => {
                let ng = Vec3::from(e1.cross(e2)).normalize();
                let mesh = &self.meshes[obj.mesh.unwrap_or(0) as usize];
                let ns = match &mesh.normals {
                    None => ng,
                    Some(normals) => {
                        let (idx, kind) = mesh.faces[face as usize];
                        // Barycentrics of the hit in this triangle.
                        let (b1, b2) = barycentrics(v0.into(), e1.into(), e2.into(), point);
                        let n = if kind == 0 {
                            normals[idx[0] as usize] * (1.0 - b1 - b2)
                                + normals[idx[1] as usize] * b1
                                + normals[idx[2] as usize] * b2
                        } else {
                            let w = quad_weights(b1, b2, kind == 2);
                            (0..4).map(|k| normals[idx[k] as usize] * w[k]).sum()
                        };
                        // Shadow-terminator fix on this triangle's three corners.
                        let corner = match kind {
                            0 => [idx[0], idx[1], idx[2]],
                            1 => [idx[0], idx[1], idx[2]],
                            _ => [idx[0], idx[2], idx[3]],
                        };
                        let v0: Vec3 = v0.into();
                        let pos = [v0, v0 + Vec3::from(e1), v0 + Vec3::from(e2)];
                        let b = [1.0 - b1 - b2, b1, b2];
                        let mut lifted = Vec3::ZERO;
                        for k in 0..3 {
                            let nk = normals[corner[k] as usize];
                            let d = (point - pos[k]).dot(nk);
                            lifted += b[k] * (point - d.min(0.0) * nk);
                        }
                        if lifted.is_finite() {
                            shadow_point = lifted;
                        }
                        let n = n.normalize_or_zero();
                        if n == Vec3::ZERO { ng } else { n }
                    }
                };
                (ng, ns)
            }
        };
        Interaction {
            t,
            point,
            geometric_normal: ng,
            shading_normal: ns,
            object,
            material: obj.material,
            axis: obj.axis,
            shadow_point,
        }
    }

    /// The reference axis of `object` projected perpendicular to `dir` (unit).
    pub fn object_axis(&self, axis: Vec3, dir: Vec3) -> Vec3 {
        perpendicular(axis, dir)
    }
}

/// Barycentric coordinates `(b1, b2)` of a point in the plane of a triangle.
fn barycentrics(v0: Vec3, e1: Vec3, e2: Vec3, p: Vec3) -> (f32, f32) {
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
