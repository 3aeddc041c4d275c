//! The built scene: objects, materials, lights and the BVH (obvhs CWBVH), with the
//! closest-hit and shadow queries the integrators use.

use crate::accel::walk::{STACK, Stack};
use crate::camera::Camera;
use crate::error::{Result, TraceError, direction, finite, positive};
use crate::light::{AreaLight, PointLight};
use crate::material::Material;
use crate::mesh::quad_weights;
use crate::ray::{Ray, perpendicular};
use crate::shape::{Leaf, MeshData, Object, Quad};
use crate::triangles::TriangleLanes;
use glam::{Vec3, Vec3A};
use obvhs::BvhBuildParams;
use obvhs::aabb::Aabb;
use obvhs::cwbvh::CwBvh;
use obvhs::cwbvh::builder::build_cwbvh;
use std::time::Duration;

mod builder;
mod query;
pub(crate) mod smooth;
mod surfaces;

use crate::accel::node::*;
pub use crate::shape::Primitive;
use smooth::*;
pub use smooth::{ENVELOPE_RADIUS, MAX_EXTENT, SELF_SHADOW_REACH};

pub use crate::accel::packet::{LANES, ShadowRay};
pub(crate) use crate::accel::packet::{Lanes, PacketHits, ShadowQueue, for_lanes};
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
        crate::error::check_colour(&format!("{field}.background"), self.background)?;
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

/// Reusable BVH traversal state for a sequence of ray queries on one thread (theory §8
/// timings): reusing it saves clearing a fresh traversal stack for every ray.
pub struct RayQuery {
    /// Node groups still to visit: (first child index, hit bits | child-slot bits).
    pub(crate) stack: Stack,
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
pub(crate) fn shadow_end(dist: f32) -> f32 {
    dist * (1.0 - 1e-4)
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
    pub(crate) materials: Vec<Material>,
    pub(crate) objects: Vec<Object>,
    pub(crate) meshes: Vec<MeshData>,
    pub(crate) prims: Vec<Leaf>,
    /// The triangles of `prims` in lanes for the 8-wide test.
    pub(crate) lanes: TriangleLanes,
    pub(crate) quads: Vec<Quad>,
    pub(crate) bvh: CwBvh,
    /// Point lights.
    pub point_lights: Vec<PointLight>,
    /// Area lights (emissive objects).
    pub area_lights: Vec<AreaLight>,
    pub(crate) has_filters: bool,
    /// Per primitive (BVH order): index into `filters`, or `u32::MAX` for opaque ones.
    pub(crate) prim_filter: Vec<u32>,
    /// The filter objects.
    pub(crate) filters: Vec<Filter>,
    /// Whether BVH traversal uses the AVX2 node test (detected when the scene is built).
    pub(crate) wide: bool,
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

#[cfg(test)]
pub(crate) mod tests;
