//! The built scene: objects, materials, lights and the BVH (obvhs CWBVH), with the
//! closest-hit and shadow queries the integrators use.

use crate::accel::walk::{STACK, Stack};
use crate::camera::Camera;
use crate::error::{Result, TraceError, direction, finite, positive};
use crate::light::{AreaLight, Emitter, LinearPolarization, PointLight};
use crate::material::Material;
use crate::mesh::{Mesh, quad_weights};
use crate::primitive::{QuadGeometry, T_MIN, intersect_sphere, intersect_triangle};
use crate::ray::{Ray, perpendicular};
use crate::triangles::TriangleLanes;
use glam::{Vec3, Vec3A};
use obvhs::BvhBuildParams;
use obvhs::aabb::Aabb;
use obvhs::cwbvh::CwBvh;
use obvhs::cwbvh::builder::build_cwbvh;
use obvhs::cwbvh::node::CwBvhNode;
use std::time::Duration;

mod packet;
mod surfaces;

pub use packet::{LANES, ShadowRay};
pub(crate) use packet::{Lanes, PacketHits, ShadowQueue, for_lanes};
pub(crate) use surfaces::{HitLanes, RecordLanes, V8};

/// Which integrator renders the scene.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IntegratorKind {
    /// The thesis's local Phong model without ambient term (theory §4).
    Local,
    /// Recursive Whitted-style ray tracing (theory §8).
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

/// The largest `max_depth` a scene may ask for: the integrators recurse once per specular
/// bounce (plus [`FILTER_DEPTH`] through thin filters), so the depth bounds the stack a
/// path takes. Renders that need more stack than rayon's default worker threads hold run
/// on threads of their own with the stack they need ([`render_stack_size`]).
pub const MAX_DEPTH: u32 = 1024;

/// Levels that thin filters (polarizers, retarders, diattenuators) may add beyond
/// `max_depth`: light passes through them without counting as a bounce, up to this many.
pub const FILTER_DEPTH: u32 = 8;

/// The stack reserved for one recursion level of the integrators, in bytes: four times
/// and more the 2.3 KiB (RGB) and 3.5 KiB (polarized) one level takes in a release build,
/// as the test `integrator::stack::one_bounce_takes_less_stack_than_the_stated_bound`
/// measures, for the larger frames of other builds.
pub const STACK_PER_LEVEL: usize = 16 << 10;

/// Stack beneath the first recursion level: the render loop, packets, rayon's frames.
pub const STACK_BASE: usize = 512 << 10;

/// The largest samples per pixel (`spp`) a scene or option may ask for.
pub const MAX_SPP: u32 = 65_536;

/// The largest number of samples per area light and shading point (`area_samples`).
pub const MAX_AREA_SAMPLES: u32 = 4096;

/// The most camera samples one render may take (width × height × spp), about a billion:
/// at tens of millions of rays per second, minutes to an hour of work.
pub const MAX_CAMERA_SAMPLES: u64 = 1 << 30;

/// The stack a render thread needs for paths of `max_depth` bounces (at most
/// [`MAX_DEPTH`]): [`STACK_BASE`] plus [`STACK_PER_LEVEL`] for every level, filters
/// included.
pub fn render_stack_size(max_depth: u32) -> usize {
    let levels = max_depth.min(MAX_DEPTH) as usize + FILTER_DEPTH as usize + 1;
    STACK_BASE + levels * STACK_PER_LEVEL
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

impl RenderSettings {
    /// Checks the counts against their limits ([`MAX_DEPTH`], [`MAX_SPP`],
    /// [`MAX_AREA_SAMPLES`]) and the background colour; `field` prefixes the names in
    /// errors (`render` in scene files).
    pub fn validate(&self, field: &str) -> Result<()> {
        let over = |key: &str, value: u64, min: u64, max: u64, why: &str| {
            if (min..=max).contains(&value) {
                Ok(())
            } else {
                Err(TraceError::invalid(
                    format!("{field}.{key}"),
                    value,
                    &format!("must lie in {min}..={max} ({why})"),
                ))
            }
        };
        over(
            "max_depth",
            self.max_depth.into(),
            0,
            MAX_DEPTH.into(),
            "the recursion limit of the integrators",
        )?;
        over(
            "spp",
            self.spp.into(),
            1,
            MAX_SPP.into(),
            "the limit of samples per pixel",
        )?;
        over(
            "area_samples",
            self.area_samples.into(),
            1,
            MAX_AREA_SAMPLES.into(),
            "the limit of samples per area light",
        )?;
        crate::error::colour(&format!("{field}.background"), self.background)?;
        Ok(())
    }
}

/// Checks that a render of `width × height` pixels at `spp` samples stays within
/// [`MAX_CAMERA_SAMPLES`]; `field` names the sample count in the error.
pub fn check_camera_samples(width: u32, height: u32, spp: u32, field: &str) -> Result<()> {
    let n = u64::from(width) * u64::from(height) * u64::from(spp);
    if n > MAX_CAMERA_SAMPLES {
        return Err(TraceError::invalid(
            field,
            spp,
            &format!(
                "{width} × {height} pixels at {spp} samples are {n} camera samples, over the \
                 limit of {MAX_CAMERA_SAMPLES} per render"
            ),
        ));
    }
    Ok(())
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
    /// Vertex positions (the corners of quads for shading).
    positions: Vec<Vec3>,
    /// Envelope heights per vertex (see [`envelope_heights`]); empty without normals.
    heights: Vec<[f32; 2]>,
    /// Distance of the near-origin shadow rule ([`SelfShadow`]); 0 without heights.
    skip: f32,
    /// +1 when the vertex normals agree with the winding over the mesh as a whole, −1 when
    /// they point against it (an inward-wound file with outward normals, or the reverse).
    /// One sign per mesh: a few normals that lean past their face at a thin feature keep
    /// their direction instead of being flipped into the object.
    orientation: f32,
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

/// A quad primitive: its edges, the precomputed intersection data and its unit normal.
#[derive(Debug, Clone, Copy)]
struct Quad {
    u: Vec3A,
    v: Vec3A,
    geometry: QuadGeometry,
    /// `u × v` normalized, the geometric and shading normal of every hit.
    normal: Vec3,
}

/// Reusable BVH traversal state for a sequence of ray queries on one thread (theory §8
/// timings): reusing it saves clearing a fresh traversal stack for every ray.
pub struct RayQuery {
    /// Node groups still to visit: (first child index, hit bits | child-slot bits).
    stack: Stack,
}

impl Default for RayQuery {
    fn default() -> Self {
        RayQuery {
            stack: [(0, 0); STACK],
        }
    }
}

impl std::fmt::Debug for RayQuery {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("RayQuery")
    }
}

/// A pass-through polarizing filter object, ready to apply (theory §7): the object's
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

/// A polarizing filter crossed by a ray (theory §7).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilterHit {
    /// Ray parameter of the crossing.
    pub t: f32,
    /// Primitive index (a primitive is recorded once even if the BVH meets it twice).
    pub prim: u32,
    /// The filter.
    pub filter: Filter,
}

/// Where a shadow segment towards a light at distance `dist` ends: just short of the
/// light, so that the emitter's own surface never blocks it.
#[inline(always)]
fn shadow_end(dist: f32) -> f32 {
    dist * (1.0 - 1e-4)
}

/// The traversal-order octant code of a direction (obvhs's CWBVH child ordering).
#[inline(always)]
fn octant_inv4(d: Vec3A) -> u32 {
    octant_code([d.x < 0.0, d.y < 0.0, d.z < 0.0])
}

/// The octant code of a direction whose x, y, z components are `negative` or not.
#[inline(always)]
fn octant_code(negative: [bool; 3]) -> u32 {
    (if negative[0] { 0 } else { 0x0404_0404 })
        | (if negative[1] { 0 } else { 0x0202_0202 })
        | (if negative[2] { 0 } else { 0x0101_0101 })
}

/// True if the BVH walk runs the eight-wide node and triangle tests ([`node_hits_avx2`],
/// [`TriangleLanes::hits8`]): the crate's vector level ([`crate::accel::simd`]) is AVX2
/// or wider (AVX2 and FMA, and the bit-count instructions of the same CPU generations for
/// the traversal's masks). At the scalar level (`LUZ_SIMD=scalar`, or `LUZ_TRACE_NARROW`)
/// the walk uses obvhs's 4-wide node test and one triangle at a time.
fn wide_node_test() -> bool {
    crate::accel::simd::avx2()
}

/// The hit mask of a CWBVH node's children for `ray` (obvhs's layout): the 4-wide SSE
/// test of obvhs, or (`WIDE`, inside functions compiled for AVX2 and FMA) all eight
/// children at once with the same slab parameters, each a fused multiply-add where obvhs
/// rounds the product first: the masks can differ only for a ray that grazes a child's
/// box within a rounding of its planes, and a box bounds its primitives with its
/// quantization's margin, so the hits do not.
#[inline(always)]
fn node_hits<const WIDE: bool>(node: &CwBvhNode, ray: &obvhs::ray::Ray, oct_inv4: u32) -> u32 {
    #[cfg(target_arch = "x86_64")]
    if WIDE {
        // SAFETY: `WIDE` is only instantiated inside functions compiled for AVX2.
        return unsafe { node_hits_avx2(node, ray, oct_inv4) };
    }
    node.intersect_ray(ray, oct_inv4)
}

/// Byte offset of a node's child bounds (x min, x max, y min, …: 8 bytes each).
const CHILD_BOUNDS: usize = std::mem::offset_of!(CwBvhNode, child_min_x);
const _: () = assert!(
    std::mem::offset_of!(CwBvhNode, child_max_x) == CHILD_BOUNDS + 8
        && std::mem::offset_of!(CwBvhNode, child_min_y) == CHILD_BOUNDS + 16
        && std::mem::offset_of!(CwBvhNode, child_max_y) == CHILD_BOUNDS + 24
        && std::mem::offset_of!(CwBvhNode, child_min_z) == CHILD_BOUNDS + 32
        && std::mem::offset_of!(CwBvhNode, child_max_z) == CHILD_BOUNDS + 40
        && std::mem::size_of::<CwBvhNode>() == CHILD_BOUNDS + 48
);

/// Eight-wide CWBVH node test (Ylitie et al. 2017 layout): children's quantized bounds
/// widened from bytes with one instruction per axis and side (the near and far side of
/// each axis picked by the ray's direction signs, without branches), slabs in 8 lanes,
/// and the hit mask (obvhs's `get_child_and_index_bits` and per-child shifts) built in
/// the same 8 lanes and OR-reduced. The slab parameters `q·(e·inv) + (p − o)·inv` of
/// obvhs's 4-wide test, each one fused multiply-add (one rounding instead of two, half
/// the instructions on the slabs).
///
/// # Safety
/// The CPU must support AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[inline]
#[target_feature(enable = "avx2,fma")]
unsafe fn node_hits_avx2(node: &CwBvhNode, ray: &obvhs::ray::Ray, oct_inv4: u32) -> u32 {
    use crate::accel::walk::BOX_T_MIN;
    use std::arch::x86_64::*;
    let inv = node.compute_extent() * ray.inv_direction;
    let org = (Vec3A::from(node.p) - ray.origin) * ray.inv_direction;
    let d = ray.direction;
    // Byte offsets of the near (entry) bounds per axis; the far ones are the other 8.
    let near = [d.x, d.y, d.z].map(|c| 8 * usize::from(c < 0.0));
    let bytes: *const u8 = (node as *const CwBvhNode).cast();
    // SAFETY: 8-byte loads inside the node (offsets from `CHILD_BOUNDS`, checked against
    // the layout above; `near` is 0 or 8); AVX2 is enabled.
    unsafe {
        let widen = |offset: usize| {
            let b = _mm_loadl_epi64(bytes.add(CHILD_BOUNDS + offset).cast());
            _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(b))
        };
        let slab = |axis: usize, inv: f32, org: f32| {
            let (i, o) = (_mm256_set1_ps(inv), _mm256_set1_ps(org));
            let n = 16 * axis + near[axis];
            let f = 16 * axis + 8 - near[axis];
            (
                _mm256_fmadd_ps(widen(n), i, o),
                _mm256_fmadd_ps(widen(f), i, o),
            )
        };
        let (tx0, tx1) = slab(0, inv.x, org.x);
        let (ty0, ty1) = slab(1, inv.y, org.y);
        let (tz0, tz1) = slab(2, inv.z, org.z);
        let tmin = _mm256_max_ps(tx0, _mm256_max_ps(ty0, tz0));
        let tmax = _mm256_min_ps(tx1, _mm256_min_ps(ty1, tz1));
        let tmin = _mm256_max_ps(tmin, _mm256_set1_ps(BOX_T_MIN));
        let tmax = _mm256_min_ps(tmax, _mm256_set1_ps(ray.tmax));
        child_mask(node, _mm256_cmp_ps::<_CMP_LE_OQ>(tmin, tmax), oct_inv4)
    }
}

/// A CWBVH node's hit mask from the children met (`hit`, all-ones in child `c`'s lane),
/// in obvhs's layout: inner children (offset 24..32) shift 1 to their slot (turned by the
/// octant code `oct_inv4`), leaves their unary primitive count to their primitive offset,
/// OR-reduced over the eight children.
///
/// # Safety
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
#[inline]
#[target_feature(enable = "avx2")]
unsafe fn child_mask(node: &CwBvhNode, hit: std::arch::x86_64::__m256, oct_inv4: u32) -> u32 {
    use std::arch::x86_64::*;
    let hit = _mm256_castps_si256(hit);
    // SAFETY: an 8-byte load of the node's child metadata; AVX2 is enabled.
    unsafe {
        let meta = _mm256_cvtepu8_epi32(_mm_loadl_epi64(node.child_meta.as_ptr().cast()));
        let bit4 = _mm256_set1_epi32(0x10);
        let inner = _mm256_and_si256(_mm256_and_si256(meta, _mm256_slli_epi32::<1>(meta)), bit4);
        let inner = _mm256_cmpeq_epi32(inner, bit4);
        let oct = _mm256_and_si256(_mm256_set1_epi32((oct_inv4 & 0xff) as i32), inner);
        let bit_index = _mm256_and_si256(_mm256_xor_si256(meta, oct), _mm256_set1_epi32(0x1f));
        let child_bits = _mm256_and_si256(_mm256_srli_epi32::<5>(meta), _mm256_set1_epi32(7));
        let bits = _mm256_and_si256(_mm256_sllv_epi32(child_bits, bit_index), hit);
        let x = _mm_or_si128(
            _mm256_castsi256_si128(bits),
            _mm256_extracti128_si256::<1>(bits),
        );
        let x = _mm_or_si128(x, _mm_shuffle_epi32::<0b01_00_11_10>(x));
        let x = _mm_or_si128(x, _mm_shuffle_epi32::<0b10_11_00_01>(x));
        _mm_cvtsi128_si32(x) as u32
    }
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
    /// Unit shading normal (interpolated vertex normals when the mesh has them), on the
    /// geometric normal's side of the face.
    pub shading_normal: Vec3,
    /// Object index.
    pub object: u32,
    /// Material index.
    pub material: u32,
    /// The object's reference axis (orientation of polarizers and patterns).
    pub axis: Vec3,
    /// Origin for shadow rays: for smooth-shaded meshes the hit point lifted, on the side
    /// the ray came from (whatever the winding), onto the vertices' tangent planes (Hanika
    /// 2021, "Hacking the shadow terminator"), so coarse meshes show no faceted
    /// terminator, and on voxel staircases onto the envelope of the steps; elsewhere the
    /// hit point (docs/trace.md, "Shadows on smooth-normal surfaces").
    pub shadow_point: Vec3,
    /// How shadow rays of this point treat the surface they leave (voxel staircases; see
    /// [`SelfShadow`]).
    pub self_shadow: SelfShadow,
}

/// The near-origin rule for shadow rays leaving a smooth-normal staircase: hits on the
/// same object closer than `distance` block the ray only where it *enters* the smooth
/// surface that the vertex normals describe (interpolated normal, turned by `side`,
/// against the ray). Steps of the staircase that the ray grazes on its way out of that
/// surface do not cast shadows; other objects, and the same object farther away, always
/// do. `distance` 0 (every surface without envelope heights) turns the rule off.
///
/// Besides, the objects `exempt` never block the rays, and are not tested: the quad that
/// the rays leave (a plane that a segment starting off it cannot meet again) and the
/// area light that they end at (the segment ends short of the emitter's surface, which
/// a line from outside meets there first), `u32::MAX` for none.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SelfShadow {
    /// The object the shadow rays leave.
    pub object: u32,
    /// Ray parameter below which the rule applies (0: off).
    pub distance: f32,
    /// Sign that turns the mesh's vertex normals to the side the rays leave from.
    pub side: f32,
    /// The quad the rays leave and the emitter they end at (`u32::MAX`: none).
    pub exempt: [u32; 2],
}

impl SelfShadow {
    /// The rule switched off.
    pub const OFF: SelfShadow = SelfShadow {
        object: u32::MAX,
        distance: 0.0,
        side: 1.0,
        exempt: [u32::MAX; 2],
    };

    /// The same rule for rays that end at the area light of object `light`.
    #[inline(always)]
    pub fn towards(self, light: u32) -> SelfShadow {
        SelfShadow {
            exempt: [self.exempt[0], light],
            ..self
        }
    }

    /// True if hits must be checked against the rule: it is on, or some object is
    /// exempt.
    #[inline(always)]
    pub fn is_on(&self) -> bool {
        self.distance > 0.0 || self.exempt != [u32::MAX; 2]
    }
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
    /// The triangles of `prims` in lanes for the 8-wide test.
    lanes: TriangleLanes,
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
    /// Whether BVH traversal uses the AVX2 node test (detected when the scene is built).
    wide: bool,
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

    /// The number of shapes added so far (the next shape is `shapes[shape_count]` in
    /// errors).
    pub fn shape_count(&self) -> usize {
        self.shapes.len()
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
                within_extent(&format!("{field}.center"), center.abs().max_element())?;
                within_extent(&format!("{field}.radius"), *radius)?;
            }
            Primitive::Quad { corner, u, v } => {
                finite(&format!("{field}.corner"), *corner)?;
                finite(&format!("{field}.u"), *u)?;
                finite(&format!("{field}.v"), *v)?;
                let reach = corner.abs() + u.abs() + v.abs();
                within_extent(&format!("{field}.corner/u/v"), reach.max_element())?;
                if u.cross(*v).length_squared() < 1e-20 {
                    return Err(TraceError::invalid(
                        format!("{field}.u/v"),
                        format!("{u:?}, {v:?}"),
                        "edges must span a parallelogram (not parallel, not zero)",
                    ));
                }
            }
            Primitive::Mesh(mesh) => {
                mesh.validate(&field)?;
                let reach = mesh
                    .positions
                    .iter()
                    .fold(0.0f32, |m, p| m.max(p.abs().max_element()));
                within_extent(&format!("{field}.positions"), reach)?;
            }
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
        self.settings.validate("render")?;
        check_camera_samples(
            self.camera.width,
            self.camera.height,
            self.settings.spp,
            "render.spp",
        )?;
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
                    let geometry = QuadGeometry::new(corner, u, v);
                    quads.push(Quad {
                        u: u.into(),
                        v: v.into(),
                        geometry,
                        normal: Vec3::from(geometry.n).normalize(),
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
                    let (heights, skip) = match &mesh.normals {
                        Some(n) => {
                            envelope_heights(&mesh.positions, n, &mesh.triangles, &mesh.quads)
                        }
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
                    meshes.push(MeshData {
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
        let lanes = TriangleLanes::new(&bvh, prims.len(), |i| match prims[i] {
            Prim::Tri { v0, e1, e2, .. } => Some((v0, e1, e2)),
            _ => None,
        });
        Ok(Scene {
            camera: self.camera,
            settings: self.settings,
            materials: self.materials,
            objects,
            meshes,
            prims,
            lanes,
            quads,
            bvh,
            point_lights: self.point_lights,
            area_lights,
            has_filters,
            prim_filter,
            filters,
            wide: wide_node_test(),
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

    /// True if the scene needs the polarized radiance type (theory §8): a polarized light or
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
        #[cfg(target_arch = "x86_64")]
        if self.wide {
            // SAFETY: `wide` is set only when the CPU has AVX2.
            let hit = unsafe { self.closest_hit_avx2(q, ray) };
            return hit.map(|(id, t)| self.surface(ray, id, t));
        }
        self.closest_hit::<false>(q, ray)
            .map(|(id, t)| self.surface(ray, id, t))
    }

    /// [`Scene::closest_hit`] compiled for AVX2.
    ///
    /// # Safety
    /// The CPU must support AVX2, FMA, POPCNT, LZCNT and BMI1 ([`wide_node_test`]).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma,popcnt,lzcnt,bmi1")]
    unsafe fn closest_hit_avx2(&self, q: &mut RayQuery, ray: &Ray) -> Option<(usize, f32)> {
        self.closest_hit::<true>(q, ray)
    }

    /// The primitive and ray parameter of the closest hit along `ray`.
    #[inline(always)]
    fn closest_hit<const WIDE: bool>(&self, q: &mut RayQuery, ray: &Ray) -> Option<(usize, f32)> {
        if self.prims.is_empty() {
            return None;
        }
        let (o, d) = (Vec3A::from(ray.origin), Vec3A::from(ray.dir));
        let mut best = u32::MAX;
        let t = self.walk::<WIDE>(q, o, d, ray.tmax, |base, bits, node, tmax| {
            self.leaf_hits::<WIDE>(base, bits, node, o, d, tmax, |id, t| {
                best = id as u32;
                t
            })
        });
        (best != u32::MAX).then_some((best as usize, t))
    }

    /// The closest hit along `ray` that is not a pass-through filter, in one traversal;
    /// the filters crossed before it (or before `ray.tmax` when nothing is hit) are
    /// appended to `filters`, nearest first (theory §7).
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
        let hit = if self.prims.is_empty() {
            None
        } else {
            let mut best = u32::MAX;
            let t = self.walk::<false>(q, o, d, ray.tmax, |base, bits, _, mut tmax| {
                for_each_bit(bits, |k| {
                    let id = (base + k) as usize;
                    let t = self.filter_or_intersect(id, o, d, tmax, filters);
                    if t < tmax {
                        best = id as u32;
                        tmax = t;
                    }
                });
                tmax
            });
            (best != u32::MAX).then_some((best as usize, t))
        };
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
        self.shadow_ray_from(q, SelfShadow::OFF, p, d, dist, filters)
    }

    /// As [`Scene::shadow_ray`] for a shadow ray leaving a surface with the near-origin
    /// rule `rule` (an [`Interaction::self_shadow`]).
    pub fn shadow_ray_from(
        &self,
        q: &mut RayQuery,
        rule: SelfShadow,
        p: Vec3,
        d: Vec3,
        dist: f32,
        filters: &mut Vec<FilterHit>,
    ) -> bool {
        filters.clear();
        let tmax = shadow_end(dist);
        let (o, d) = (Vec3A::from(p), Vec3A::from(d));
        let free = if self.has_filters {
            self.any_hit(q, o, d, tmax, |id| {
                let t = self.filter_or_intersect(id, o, d, tmax, filters);
                self.apply_rule(rule, id, o, d, t)
            })
        } else {
            #[cfg(target_arch = "x86_64")]
            if self.wide {
                // SAFETY: `wide` is set only when the CPU has AVX2.
                return unsafe { self.occluded_avx2(q, rule, o, d, tmax) };
            }
            self.unblocked::<false>(q, rule, o, d, tmax)
        };
        if free {
            self.finish_filters(filters, 0, tmax);
        }
        free
    }

    /// [`Scene::unblocked`] compiled for AVX2 (true if nothing blocks the segment).
    ///
    /// # Safety
    /// The CPU must support AVX2, FMA, POPCNT, LZCNT and BMI1 ([`wide_node_test`]).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma,popcnt,lzcnt,bmi1")]
    unsafe fn occluded_avx2(
        &self,
        q: &mut RayQuery,
        rule: SelfShadow,
        o: Vec3A,
        d: Vec3A,
        tmax: f32,
    ) -> bool {
        self.unblocked::<true>(q, rule, o, d, tmax)
    }

    /// True if no opaque primitive (after the near-origin `rule`) lies on the segment
    /// `o + t·d`, `t < tmax`, of a scene without filters.
    #[inline(always)]
    fn unblocked<const WIDE: bool>(
        &self,
        q: &mut RayQuery,
        rule: SelfShadow,
        o: Vec3A,
        d: Vec3A,
        tmax: f32,
    ) -> bool {
        if self.prims.is_empty() {
            return true;
        }
        const BLOCKED: f32 = f32::NEG_INFINITY;
        let end = if rule.is_on() {
            self.walk::<WIDE>(q, o, d, tmax, |base, bits, node, tmax| {
                self.leaf_hits::<WIDE>(base, bits, node, o, d, tmax, |id, t| {
                    if self.apply_rule(rule, id, o, d, t) < tmax {
                        BLOCKED
                    } else {
                        tmax
                    }
                })
            })
        } else {
            self.walk::<WIDE>(q, o, d, tmax, |base, bits, node, tmax| {
                self.leaf_hits::<WIDE>(base, bits, node, o, d, tmax, |_, _| BLOCKED)
            })
        };
        end != BLOCKED
    }

    /// `t`, or infinity when the rule lets the shadow ray through the hit of primitive
    /// `id` at `t`: an exempt object, or the near-origin rule (the ray leaves the smooth
    /// surface there).
    #[inline(always)]
    fn apply_rule(&self, rule: SelfShadow, id: usize, o: Vec3A, d: Vec3A, t: f32) -> f32 {
        if rule.exempt.contains(&self.prims[id].object()) {
            return f32::INFINITY;
        }
        if t >= rule.distance {
            return t;
        }
        let Prim::Tri {
            v0,
            e1,
            e2,
            object,
            face,
        } = self.prims[id]
        else {
            return t;
        };
        if object != rule.object {
            return t;
        }
        let obj = &self.objects[object as usize];
        let mesh = &self.meshes[obj.mesh.unwrap_or(0) as usize];
        let Some(normals) = &mesh.normals else {
            return t;
        };
        let (idx, kind) = mesh.faces[face as usize];
        let point = Vec3::from(o + d * t);
        let (b1, b2) = barycentrics(v0.into(), e1.into(), e2.into(), point);
        let n: Vec3 = if kind == 0 {
            normals[idx[0] as usize] * (1.0 - b1 - b2)
                + normals[idx[1] as usize] * b1
                + normals[idx[2] as usize] * b2
        } else {
            let w = quad_weights(b1, b2, kind == 2);
            (0..4).map(|k| normals[idx[k] as usize] * w[k]).sum()
        };
        if n.dot(Vec3::from(d)) * rule.side >= 0.0 {
            f32::INFINITY
        } else {
            t
        }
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
        let tmax = shadow_end(dist);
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

    /// CWBVH traversal of the ray `o + t·d`, `t < tmax`, in obvhs's order (its `traverse!`
    /// macro, with the state in registers): nodes are tested with [`node_hits`], and for
    /// each node whose leaf children are hit `leaf(base, bits, node, tmax)` tests
    /// primitives `base + k` for the set bits `k` of `bits` (24 bits; their triangles are
    /// in the blocks of node `node`, see [`TriangleLanes`]) and returns the new `tmax`
    /// (`-∞` stops the traversal). Returns the final `tmax`.
    #[inline(always)]
    fn walk<const WIDE: bool>(
        &self,
        q: &mut RayQuery,
        o: Vec3A,
        d: Vec3A,
        tmax: f32,
        mut leaf: impl FnMut(u32, u32, u32, f32) -> f32,
    ) -> f32 {
        let nodes = &self.bvh.nodes;
        if nodes.is_empty() {
            return tmax;
        }
        let oct_inv4 = octant_inv4(d);
        // `d + 0` turns -0.0 components into +0.0: the octant counts -0.0 as
        // non-negative, so its inverse must be +1/ε (obvhs's `safe_inverse` takes the sign
        // bit and would give -1/ε, and the ray would enter no box it starts inside).
        // Built field by field: `Ray::new` debug-asserts a finite ray, and a non-finite
        // one (which meets no box) must not panic in a debug build either.
        let d = d + Vec3A::ZERO;
        let inv = |x: f32| obvhs::ray::safe_inverse(x);
        let mut ray = obvhs::ray::Ray {
            origin: o,
            direction: d,
            inv_direction: Vec3A::new(inv(d.x), inv(d.y), inv(d.z)),
            tmin: 0.0,
            tmax,
        };
        crate::accel::walk::walk(
            &self.bvh.nodes,
            &mut q.stack,
            oct_inv4,
            &mut ray,
            |node, ray| node_hits::<WIDE>(node, ray, oct_inv4),
            |base, bits, node, ray| {
                ray.tmax = leaf(base, bits, node, ray.tmax);
                ray.tmax == f32::NEG_INFINITY
            },
        );
        ray.tmax
    }

    /// The hits of a node's leaf primitives `base + k` (set bits `k` of `bits`) in
    /// `(T_MIN, tmax)`: for each, in the scalar order (highest `k` first, tested against
    /// the `tmax` so far), `tmax = hit(id, t)`; `-∞` stops. Triangles are tested eight at a
    /// time when `WIDE` ([`TriangleLanes::hits8`], bit-identical ray parameters), spheres
    /// and quads one by one after them.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn leaf_hits<const WIDE: bool>(
        &self,
        base: u32,
        bits: u32,
        node: u32,
        o: Vec3A,
        d: Vec3A,
        mut tmax: f32,
        mut hit: impl FnMut(usize, f32) -> f32,
    ) -> f32 {
        let others = self.lanes.others(base, bits);
        let tris = bits & !others;
        let block = if tris != 0 {
            self.lanes.node_block(node as usize)
        } else {
            0
        };
        #[cfg(target_arch = "x86_64")]
        if WIDE {
            for b in (0..3u32).rev() {
                let m = (tris >> (8 * b)) & 0xff;
                if m == 0 {
                    continue;
                }
                let first = (base + 8 * b) as usize;
                // SAFETY: `WIDE` is only instantiated inside functions compiled for AVX2.
                let (lanes, ts) = unsafe { self.lanes.hits8((block + b) as usize, o, d, tmax) };
                let mut h = lanes & m;
                while h != 0 {
                    let k = 31 - h.leading_zeros();
                    h &= !(1 << k);
                    let t = ts[k as usize];
                    if t < tmax {
                        tmax = hit(first + k as usize, t);
                        if tmax == f32::NEG_INFINITY {
                            return tmax;
                        }
                    }
                }
            }
        }
        if !WIDE {
            let mut m = tris;
            while m != 0 {
                let k = 31 - m.leading_zeros();
                m &= !(1 << k);
                let id = (base + k) as usize;
                let t = self
                    .lanes
                    .hit((block + k / 8) as usize, (k % 8) as usize, o, d, tmax);
                if t < tmax {
                    tmax = hit(id, t);
                    if tmax == f32::NEG_INFINITY {
                        return tmax;
                    }
                }
            }
        }
        let mut m = others;
        while m != 0 {
            let k = 31 - m.leading_zeros();
            m &= !(1 << k);
            let id = (base + k) as usize;
            let t = self.prims[id].intersect(&self.quads, o, d, tmax);
            if t < tmax {
                tmax = hit(id, t);
                if tmax == f32::NEG_INFINITY {
                    return tmax;
                }
            }
        }
        tmax
    }

    /// Any-hit traversal one primitive at a time: true if `prim(id)` is infinite (or at
    /// least `tmax`) for every primitive met.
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
        let end = self.walk::<false>(q, o, d, tmax, |base, bits, _, tmax| {
            let mut blocked = false;
            for_each_bit(bits, |k| {
                if !blocked && prim((base + k) as usize) < tmax {
                    blocked = true;
                }
            });
            if blocked { f32::NEG_INFINITY } else { tmax }
        });
        end != f32::NEG_INFINITY
    }

    /// The surface point of the hit of `ray` with primitive `id` at `t`.
    pub(crate) fn surface(&self, ray: &Ray, id: usize, t: f32) -> Interaction {
        self.surface_of(ray, &self.prims[id], t)
    }

    fn surface_of(&self, ray: &Ray, prim: &Prim, t: f32) -> Interaction {
        let point = ray.at(t);
        let object = prim.object();
        let obj = &self.objects[object as usize];
        let mut shadow_point = point;
        let mut self_shadow = SelfShadow::OFF;
        let (ng, ns) = match *prim {
            Prim::Sphere { center, .. } => {
                let n = (point - Vec3::from(center)).normalize();
                (n, n)
            }
            Prim::Quad { quad, .. } => return self.quad_surface(point, t, quad, object),
            Prim::Tri {
                v0, e1, e2, face, ..
            } => {
                let ng = Vec3::from(e1.cross(e2)).normalize();
                let mesh = &self.meshes[obj.mesh.unwrap_or(0) as usize];
                let ns = match &mesh.normals {
                    None => ng,
                    Some(normals) => {
                        let (idx, kind) = mesh.faces[face as usize];
                        let (b1, b2) = barycentrics(v0.into(), e1.into(), e2.into(), point);
                        // Corner k's normal (turned to the winding) and envelope heights.
                        // Arrays are built element by element: `[_; N].map` is not
                        // always inlined, and costs a call per hit when it is not.
                        let n = |k: usize| normals[idx[k] as usize] * mesh.orientation;
                        let h = |k: usize| mesh.heights[idx[k] as usize];
                        let lifted = if kind == 0 {
                            let v0: Vec3 = v0.into();
                            let pos = [v0, v0 + Vec3::from(e1), v0 + Vec3::from(e2)];
                            let (n, h) = ([n(0), n(1), n(2)], [h(0), h(1), h(2)]);
                            let w = [1.0 - b1 - b2, b1, b2];
                            smooth_point(point, ng, -ray.dir, &pos, &n, &h, &w)
                        } else {
                            // Quads as quads: bilinear weights of the four corners.
                            let p = |k: usize| self.mesh_position(obj, idx[k]);
                            let pos = [p(0), p(1), p(2), p(3)];
                            let (n, h) = ([n(0), n(1), n(2), n(3)], [h(0), h(1), h(2), h(3)]);
                            let w = quad_weights(b1, b2, kind == 2);
                            smooth_point(point, ng, -ray.dir, &pos, &n, &h, &w)
                        };
                        shadow_point = lifted.1;
                        if lifted.2 {
                            self_shadow = SelfShadow {
                                object,
                                distance: mesh.skip,
                                side: lifted.3,
                                exempt: [u32::MAX; 2],
                            };
                        }
                        lifted.0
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
            self_shadow,
        }
    }

    /// The surface point `point`, at ray parameter `t`, of quad `quad` of object `object`:
    /// the quad's normal, and shadow rays that leave it exempt from it.
    #[inline(always)]
    fn quad_surface(&self, point: Vec3, t: f32, quad: u32, object: u32) -> Interaction {
        let obj = &self.objects[object as usize];
        let n = self.quads[quad as usize].normal;
        Interaction {
            t,
            point,
            geometric_normal: n,
            shading_normal: n,
            object,
            material: obj.material,
            axis: obj.axis,
            shadow_point: point,
            self_shadow: SelfShadow {
                exempt: [object, u32::MAX],
                ..SelfShadow::OFF
            },
        }
    }

    /// Position of vertex `i` of the mesh of `obj`.
    #[inline]
    fn mesh_position(&self, obj: &Object, i: u32) -> Vec3 {
        self.meshes[obj.mesh.unwrap_or(0) as usize].positions[i as usize]
    }

    /// The reference axis of `object` projected perpendicular to `dir` (unit).
    pub fn object_axis(&self, axis: Vec3, dir: Vec3) -> Vec3 {
        perpendicular(axis, dir)
    }
}

/// Calls `f(k)` for the set bits `k` of `bits`, highest first (obvhs's primitive order).
#[inline(always)]
fn for_each_bit(mut bits: u32, mut f: impl FnMut(u32)) {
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
fn smooth_point<const N: usize>(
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
fn normal_orientation(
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

/// The largest coordinate or size a primitive may have (10¹²): the BVH and the ray
/// intersections run in f32, and past this the arithmetic of a box overflows
/// (docs/limits.md).
pub const MAX_EXTENT: f32 = 1e12;

fn within_extent(field: &str, v: f32) -> Result<()> {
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

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn voxel_surfaces_are_recognised_at_any_rotation() {
        let axes = [Vec3::X, -Vec3::X, Vec3::Y, Vec3::Z, -Vec3::Z];
        assert!(is_voxel_surface(&axes));
        let r = glam::Quat::from_euler(glam::EulerRot::XYZ, 0.3, -0.7, 1.1);
        let turned: Vec<Vec3> = axes.iter().map(|a| r * *a).collect();
        assert!(is_voxel_surface(&turned));
        let mut bent = turned.clone();
        bent.push((turned[0] + turned[2]).normalize());
        assert!(!is_voxel_surface(&bent));
        assert!(!is_voxel_surface(&[Vec3::Z, -Vec3::Z]));
    }

    #[test]
    fn wide_and_narrow_node_tests_find_the_same_hits() {
        let mut sampler = crate::Sampler::new(7, 0);
        let mut r = || sampler.next_f32() * 2.0 - 1.0;
        let mut positions = Vec::new();
        let mut triangles = Vec::new();
        for i in 0..300u32 {
            let c = Vec3::new(r(), r(), r()) * 3.0;
            for _ in 0..3 {
                positions.push(c + Vec3::new(r(), r(), r()) * 0.3);
            }
            triangles.push([3 * i, 3 * i + 1, 3 * i + 2]);
        }
        let cam = Camera::look_at(Vec3::Z * 9.0, Vec3::ZERO, Vec3::Y, 40.0, 8, 8).unwrap();
        let mut b = SceneBuilder::new(cam);
        let m = b.material(Material::Matte { albedo: Vec3::ONE }).unwrap();
        let mesh = Mesh::new(positions, None, triangles, Vec::new()).unwrap();
        b.shape(Primitive::Mesh(mesh), m, None).unwrap();
        b.shape(
            Primitive::Sphere {
                center: Vec3::X,
                radius: 0.7,
            },
            m,
            None,
        )
        .unwrap();
        let wide = b.build().unwrap();
        if !wide.wide {
            return; // No AVX2 here: nothing to compare.
        }
        let mut narrow = wide.clone();
        narrow.wide = false;
        let mut q = RayQuery::default();
        for _ in 0..4000 {
            let o = Vec3::new(r(), r(), r()) * 6.0;
            let Some(d) = Vec3::new(r(), r(), r()).try_normalize() else {
                continue;
            };
            let ray = Ray::new(o, d);
            let (a, b) = (
                wide.intersect_with(&mut q, &ray),
                narrow.intersect_with(&mut q, &ray),
            );
            assert_eq!(a, b);
            let (a, b) = (
                wide.shadow_ray(&mut q, o, d, 4.0, &mut Vec::new()),
                narrow.shadow_ray(&mut q, o, d, 4.0, &mut Vec::new()),
            );
            assert_eq!(a, b);
        }
    }

    /// Closest hit by obvhs's own traversal macro and node test (the tracer's traversal
    /// before its 8-wide triangle tests).
    fn reference_closest(scene: &Scene, o: Vec3A, d: Vec3A) -> Option<(usize, f32)> {
        use glam::UVec2;
        let mut state = scene.bvh.new_traversal(d);
        let mut ray = obvhs::ray::Ray::new(o, d, 0.0, f32::INFINITY);
        let mut best = None;
        let mut node;
        obvhs::traverse!(
            scene.bvh,
            node,
            state,
            node.intersect_ray(&ray, state.oct_inv4),
            {
                let id = state.primitive_id as usize;
                let t = scene.prims[id].intersect(&scene.quads, o, d, ray.tmax);
                if t < ray.tmax {
                    best = Some((id, t));
                    ray.tmax = t;
                }
            }
        );
        best
    }

    /// The first of `rays` whose bit in `free` (a packet's answer) is not the answer the
    /// ray gets alone, if any.
    pub(super) fn shadow_mismatch(
        scene: &Scene,
        q: &mut RayQuery,
        rays: &[ShadowRay],
        free: u32,
    ) -> Option<usize> {
        (0..rays.len()).find(|&i| {
            let r = &rays[i];
            let alone = scene.shadow_ray_from(q, r.rule, r.origin, r.dir, r.dist, &mut Vec::new());
            (free >> i & 1 == 1) != alone
        })
    }

    /// A soup of `n` random triangles (some sharing edges: quads of a mesh), a sphere and
    /// a quad, and the same scene with the scalar tests.
    pub(super) fn soup(seed: u64, n: u32, spread: f32) -> (Scene, Scene) {
        soup_with(seed, n, spread, false)
    }

    /// As [`soup`], with random unit vertex normals on the mesh when `normals`.
    pub(super) fn soup_with(seed: u64, n: u32, spread: f32, normals: bool) -> (Scene, Scene) {
        let mut sampler = crate::Sampler::new(seed, 1);
        let mut r = || sampler.next_f32() * 2.0 - 1.0;
        let (mut positions, mut triangles, mut quads) = (Vec::new(), Vec::new(), Vec::new());
        for i in 0..n {
            let c = Vec3::new(r(), r(), r()) * spread;
            let k = positions.len() as u32;
            for _ in 0..4 {
                positions.push(c + Vec3::new(r(), r(), r()) * 0.4);
            }
            if i % 3 == 0 {
                quads.push([k, k + 1, k + 2, k + 3]);
            } else {
                triangles.push([k, k + 1, k + 2]);
            }
        }
        let cam = Camera::look_at(Vec3::Z * 9.0, Vec3::ZERO, Vec3::Y, 40.0, 8, 8).unwrap();
        let mut b = SceneBuilder::new(cam);
        let m = b.material(Material::Matte { albedo: Vec3::ONE }).unwrap();
        let vertex_normals = normals.then(|| {
            (0..positions.len())
                .map(|_| Vec3::new(r(), r(), r()).normalize_or(Vec3::Z))
                .collect()
        });
        let mesh = Mesh::new(positions, vertex_normals, triangles, quads).unwrap();
        b.shape(Primitive::Mesh(mesh), m, None).unwrap();
        let center = Vec3::new(r(), r(), r());
        b.shape(
            Primitive::Sphere {
                center,
                radius: 0.5,
            },
            m,
            None,
        )
        .unwrap();
        let (corner, u, v) = (Vec3::new(r(), r(), -2.0), Vec3::X * 2.0, Vec3::Y * 1.5);
        b.shape(Primitive::Quad { corner, u, v }, m, None).unwrap();
        let wide = b.build().unwrap();
        let mut narrow = wide.clone();
        narrow.wide = false;
        (wide, narrow)
    }

    #[test]
    fn directions_with_negative_zero_components_find_their_hits() {
        // -0.0 has the sign bit of a negative number and obvhs's safe inverse -1/ε: the
        // octant must count it as negative, or the ray enters no box it starts inside.
        let (wide, narrow) = soup(7, 40, 1.0);
        let mut q = RayQuery::default();
        let mut hits = 0;
        // Shadow rays mix signed zeros and octants.
        let shadow_dirs = [
            (-0.0, -1.0, -0.0),
            (0.0, -1.0, 0.0),
            (0.3, -1.0, -0.0),
            (-0.2, -1.0, 0.4),
        ]
        .map(|(x, y, z)| -Vec3::new(x, y, z).normalize());
        for scene in [&wide, &narrow] {
            // A point inside each triangle.
            let targets: Vec<Vec3> = (scene.prims.iter())
                .filter_map(|p| match *p {
                    Prim::Tri { v0, e1, e2, .. } => Some(Vec3::from(v0 + 0.3 * e1 + 0.3 * e2)),
                    _ => None,
                })
                .collect();
            for &target in &targets {
                for d in [
                    Vec3::new(-0.0, -1.0, -0.0),
                    Vec3::new(0.0, -1.0, 0.0),
                    Vec3::new(1.0, -0.0, 0.0),
                    Vec3::new(-0.0, 0.0, -1.0),
                ] {
                    let o = target - 8.0 * d;
                    let (od, dd) = (Vec3A::from(o), Vec3A::from(d));
                    let brute = (scene.prims.iter())
                        .map(|p| p.intersect(&scene.quads, od, dd, f32::INFINITY))
                        .fold(f32::INFINITY, f32::min);
                    let hit = scene.intersect_with(&mut q, &Ray::new(o, d)).map(|h| h.t);
                    assert_eq!(hit.unwrap_or(f32::INFINITY), brute, "from {o} along {d:?}");
                    hits += usize::from(hit.is_some());
                }
            }
            for (k, group) in targets.chunks(8).enumerate() {
                // Packets of such rays find the same.
                for d in [Vec3::new(-0.0, -1.0, -0.0), Vec3::new(-0.0, 0.0, -1.0)] {
                    let rays: Vec<Ray> = group.iter().map(|&t| Ray::new(t - 8.0 * d, d)).collect();
                    let mut packet = [None; 8];
                    scene.intersect_packet(&mut q, &rays, &mut packet);
                    for (ray, hit) in rays.iter().zip(packet) {
                        let alone = scene.intersect_with(&mut q, ray);
                        assert_eq!(hit.map(|h| h.t), alone.map(|h| h.t));
                        assert!(hit.is_some());
                    }
                }
                // Shadow packets answer as their rays alone.
                let rays: Vec<ShadowRay> = (group.iter().enumerate())
                    .map(|(i, &t)| {
                        let dir = shadow_dirs[(i + k) % 4];
                        ShadowRay {
                            origin: t - 4.0 * dir,
                            dir,
                            dist: 3.0 + i as f32,
                            rule: SelfShadow::OFF,
                        }
                    })
                    .collect();
                let free = scene.unblocked_packet(&mut q, &rays);
                assert_eq!(
                    shadow_mismatch(scene, &mut q, &rays, free),
                    None,
                    "group {k}"
                );
            }
        }
        assert!(hits > 100, "{hits} hits");
    }

    proptest! {
        /// The 8-wide triangle and node tests (AVX2) and the scalar ones find the same
        /// closest hits and the same shadow-ray answers, and the closest hit is the one
        /// of a brute-force loop over every primitive; rays aimed at triangle corners and
        /// edge midpoints test the closed edges.
        #[test]
        fn wide_and_scalar_triangle_tests_agree_on_random_rays(
            seed in 0u64..1_000_000, n in 1u32..160, spread in 0.2f32..4.0,
        ) {
            let (wide, narrow) = soup(seed, n, spread);
            let mut sampler = crate::Sampler::new(seed, 2);
            let mut r = || sampler.next_f32() * 2.0 - 1.0;
            let mut q = RayQuery::default();
            let prims = &wide.prims;
            for i in 0..200 {
                let o = Vec3::new(r(), r(), r()) * 6.0;
                let target = match (i % 3, prims[(i / 3) % prims.len()]) {
                    (0, Prim::Tri { v0, .. }) => Vec3::from(v0),
                    (1, Prim::Tri { v0, e1, .. }) => Vec3::from(v0 + 0.5 * e1),
                    _ => Vec3::new(r(), r(), r()) * spread,
                };
                let Some(d) = (target - o).try_normalize() else {
                    continue;
                };
                let ray = Ray::new(o, d);
                let (a, b) = (wide.intersect_with(&mut q, &ray), narrow.intersect_with(&mut q, &ray));
                prop_assert_eq!(a, b);
                let (od, dd) = (Vec3A::from(o), Vec3A::from(d));
                let reference = reference_closest(&wide, od, dd);
                prop_assert_eq!(a.map(|h| h.t), reference.map(|h| h.1));
                let brute = prims
                    .iter()
                    .map(|p| p.intersect(&wide.quads, od, dd, f32::INFINITY))
                    .fold(f32::INFINITY, f32::min);
                if i % 3 == 2 {
                    // (Rays through a corner can slip past the quantized child boxes in
                    // obvhs's node test, before as now; random rays must not.)
                    prop_assert_eq!(a.map_or(f32::INFINITY, |h| h.t), brute, "ray {}", i);
                }
                let brute = reference.map_or(f32::INFINITY, |h| h.1);
                for dist in [0.5, 3.0, 20.0] {
                    let (a, b) = (
                        wide.shadow_ray(&mut q, o, d, dist, &mut Vec::new()),
                        narrow.shadow_ray(&mut q, o, d, dist, &mut Vec::new()),
                    );
                    prop_assert_eq!(a, b);
                    prop_assert_eq!(a, brute >= shadow_end(dist));
                }
            }
        }

        #[test]
        fn shadow_origin_lies_on_the_viewers_side_whatever_the_winding(
            tilt in -0.6f32..0.6, s in 0.05f32..0.95, w in 0.05f32..0.95,
            from_below in proptest::bool::ANY, reversed in proptest::bool::ANY,
        ) {
            // A unit quad in z = 0 whose vertex normals spread like a bump (tilt > 0) or a
            // bowl (tilt < 0) seen from above.
            let pos = [Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y];
            let n = pos.map(|p| Vec3::new(tilt * (p.x - 0.5), tilt * (p.y - 0.5), 1.0).normalize());
            let n = if reversed { n.map(|v| -v) } else { n };
            let ng = if reversed { -Vec3::Z } else { Vec3::Z };
            let wo = if from_below { -Vec3::Z } else { Vec3::Z };
            let point = Vec3::new(s, w, 0.0);
            let weights = [(1.0 - s) * (1.0 - w), s * (1.0 - w), s * w, (1.0 - s) * w];
            let (ns, origin, _, _) = smooth_point(point, ng, wo, &pos, &n, &[[0.0; 2]; 4], &weights);
            prop_assert!(ns.dot(ng) > 0.0);
            // Never to the far side; seen from above the bump is convex and the point is
            // lifted (from below it is a bowl, whose tangent planes lie below the point).
            prop_assert!((origin - point).dot(wo) >= 0.0);
            if tilt > 0.1 && !from_below {
                prop_assert!((origin - point).dot(wo) > 0.0);
            }
        }
    }
}
