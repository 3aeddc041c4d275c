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
//! ```
//! use glam::Vec3;
//! use luz_trace::{Camera, Material, PointLight, SceneBuilder, Primitive, render};
//!
//! let cam = Camera::look_at(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y, 30.0, 64, 48)?;
//! let mut b = SceneBuilder::new(cam);
//! let white = b.material(Material::Matte { albedo: Vec3::splat(0.8) })?;
//! b.shape(Primitive::Sphere { center: Vec3::ZERO, radius: 1.0 }, white, None)?;
//! b.point_light(PointLight::new(Vec3::new(0.0, 0.0, 5.0), Vec3::splat(10.0))?);
//! let (image, stats) = render(&b.build()?);
//! assert!(image.pixel(32, 24).x > 0.0 && !stats.polarized);
//! # Ok::<(), luz_trace::TraceError>(())
//! ```

mod accel;
pub mod camera;
pub mod error;
pub mod film;
pub mod integrator;
pub mod light;
pub mod material;
pub mod mesh;
pub mod pattern;
pub mod polarized;
pub mod radiance;
pub mod ray;
pub mod render;
pub mod sampler;
pub mod scene;
pub mod scene_file;
mod shape;
mod triangles;

pub use accel::simd::{NARROW_ENV, SIMD_ENV, SimdLevel};
pub use camera::Camera;
pub use error::TraceError;
pub use film::{Image, ToneMap};
pub use light::{AreaLight, Emitter, LinearPolarization, PointLight};
pub use material::{Diffraction, Material, PatternPoint, PhysicalMapping, SpectralSamples};
pub use mesh::Mesh;
pub use pattern::PatternTexture;
pub use polarized::PolarizedRgb;
pub use radiance::{Radiance, Rgb};
pub use ray::Ray;
pub use render::{RenderStats, render, render_as, render_with_progress};
pub use sampler::Sampler;
pub use scene::{
    FILTER_DEPTH, Filter, FilterHit, IntegratorKind, MAX_AREA_SAMPLES, MAX_CAMERA_SAMPLES,
    MAX_DEPTH, MAX_SPP, MaterialId, PolarizationMode, RayQuery, RenderSettings, Scene,
    SceneBuilder, SelfShadow, ShadowRay, check_camera_samples, render_stack_size,
};
pub use shape::Primitive;
/// Ray tests of the primitive shapes (sphere, quad, triangle).
pub use shape::intersect as primitive;
