//! A small, fast Whitted ray tracer with Phong-shaded meshes, a Fraunhofer diffraction
//! material and polarized light transport (theory §4, §7, §8).
//!
//! * [`Camera`] (pinhole), [`Primitive`]s (spheres, quads, triangle/quad [`Mesh`]es with
//!   vertex normals, from OBJ or memory) in an obvhs CWBVH, [`Material`]s (matte, plastic,
//!   conductor, mirror, glass, polarizing filter, [`Diffraction`], emitters), point and
//!   area lights.
//! * Integrators `local` (the thesis's Phong model) and `whitted`, generic over the
//!   [`Radiance`] type: [`Rgb`], or [`PolarizedRgb`] (a luz-polar Stokes vector per
//!   channel with its frame) — chosen from the scene when it is rendered.
//! * [`scene_file`]: TOML scene files with errors that name the field.
//!
//! # Layout
//!
//! * `scene/`: the API ([`Scene::intersect`], [`Scene::shadow_ray`] and their packet
//!   forms), the [`SceneBuilder`], filters, shadow rules and hit records;
//! * `shape/`: what objects are made of ([`Primitive`]) and the BVH leaves they become;
//! * `accel/`: the one CWBVH stack walk, its node tests, the packets (eight rays at
//!   once, closest-hit and shadow), and `simd/`, the crate's one
//!   vector-level detection ([`SimdLevel`]: AVX-512 ▸ AVX2 ▸ scalar, lowered by
//!   `LUZ_SIMD=avx2|scalar`; `LUZ_TRACE_NARROW` is the older name of `LUZ_SIMD=scalar`)
//!   and `F32x8`, the eight-lane type of the shading kernels;
//! * `material/`: the materials and their [`MaterialFlags`]; [`integrator`]: the local
//!   and whitted integrators, light sampling, packets; `light.rs`, `camera.rs`, `film.rs`;
//! * [`scene_file`]: the reader, one file per section.
//!
//! ## Adding a shape
//!
//! In `shape/mod.rs`: a [`Primitive`] variant and its arm of `Primitive::add_to` (the
//! object and BVH leaves it becomes; a mesh-like shape only needs triangles), and for a
//! new kind of leaf its bounds and ray test (`Leaf::aabb`, `Leaf::intersect`) and its hit
//! record (`Scene::surface_of`, `scene/query.rs`). The scene file learns its name in
//! `scene_file/shapes.rs` (`ShapeDesc`) and `scene_file/build.rs` (`shape_of`).
//!
//! ## Adding a material
//!
//! In `material/`: a [`Material`] variant with its validation (`Material::validate`), its
//! [`MaterialFlags`] (`Material::flags`, `material/flags.rs`), and what the flags ask of
//! it: a BRDF (`Material::brdf`, for [`MaterialFlags::DIRECT`]), an emission
//! (`Material::emitted`), a filter's transform (`Material::filtered`), or a reflector's
//! terms (`Material::specular_reflector`). The integrator's `shade` asks the flags and
//! these methods, not the variants (the direct-light loops still look up the diffraction
//! term by its variant, `integrator/lights.rs`). The scene file learns its `type = "…"` in
//! `scene_file/materials.rs` (`MaterialDesc`, `simple_material`).
//!
//! ```
//! use glam::Vec3;
//! use luz_trace::{Camera, Material, PointLight, SceneBuilder, Primitive, render};
//!
//! let cam = Camera::look_at(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y, 30.0, 64, 48)?;
//! let mut b = SceneBuilder::new(cam);
//! let white = b.material(Material::Matte { albedo: Vec3::splat(0.8) })?;
//! b.shape(Primitive::Sphere { centre: Vec3::ZERO, radius: 1.0 }, white, None)?;
//! b.point_light(PointLight::new(Vec3::new(0.0, 0.0, 5.0), Vec3::splat(10.0))?);
//! let (image, stats) = render(&b.build()?);
//! assert!(image.pixel(32, 24).x > 0.0 && !stats.polarized);
//! # Ok::<(), luz_trace::TraceError>(())
//! ```

mod accel;
pub mod camera;
mod error;
mod film;
pub mod integrator;
mod light;
mod material;
mod mesh;
mod pattern;
mod polarized;
mod radiance;
mod ray;
mod render;
mod sampler;
pub mod scene;
pub mod scene_file;
mod shape;
mod triangles;

pub use accel::simd::{NARROW_ENV, SIMD_ENV, SimdLevel};
pub use camera::{Camera, MAX_PIXELS};
pub use error::{Result, TraceError};
pub use film::{Image, MAX_EXR_SIDE, ToneMap, exr_rgb_from_bytes, linear_to_srgb, read_exr_rgb};
pub use light::{AreaLight, Emitter, LightSample, LinearPolarization, PointLight, rotate_about};
pub use material::{
    Diffraction, ElementMatrix, MAX_SPECTRAL_SAMPLES, Material, MaterialFlags, PatternPoint,
    PhysicalMapping, SpectralSamples, any_tangent, wire_grid_split,
};
pub use mesh::{MAX_MTL_BYTES, Mesh, quad_weights};
pub use pattern::PatternTexture;
pub use polarized::{PolarizedRgb, double_angle};
pub use radiance::{Radiance, Rgb, Specular};
pub use ray::{Ray, orthonormal_basis, perpendicular, reflect, refract};
pub use render::{RenderStats, TILE, render, render_as, render_with_progress};
pub use sampler::Sampler;
pub use scene::{
    ENVELOPE_RADIUS, FILTER_DEPTH, Filter, FilterHit, IntegratorKind, Interaction, LANES,
    MAX_AREA_SAMPLES, MAX_CAMERA_SAMPLES, MAX_DEPTH, MAX_EXTENT, MAX_SPP, MaterialId,
    PolarizationMode, RayQuery, RenderSettings, SELF_SHADOW_REACH, STACK_BASE, STACK_PER_LEVEL,
    Scene, SceneBuilder, SelfShadow, ShadowRay, check_camera_samples, render_stack_size,
};
pub use shape::Primitive;
/// Ray tests of the primitive shapes (sphere, quad, triangle).
pub use shape::intersect as primitive;
