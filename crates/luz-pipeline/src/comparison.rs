//! The thesis's comparison renders (its Fig 4.3/4.4): the same tracked surface shaded with
//! several normal methods, seen by one camera that frames it, lit by the local Phong model
//! without ambient term (κ_d 0.8, κ_s 0.5, γ 20; theory §4) and one point light near the
//! camera, no shadows.

use crate::error::{PipelineError, Result};
use glam::{DVec3, Vec3};
use luz_surface::QuadMesh;
use luz_trace::{
    Camera, Image, IntegratorKind, Material, Mesh, PointLight, Primitive, RenderSettings,
    RenderStats, Scene, SceneBuilder,
};

/// A camera direction and a light direction relative to it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    /// Viewing direction (from the camera towards the object).
    pub forward: Vec3,
    /// Roughly upwards in the image.
    pub up: Vec3,
    /// Vertical field of view (degrees).
    pub fov_deg: f32,
    /// Light direction from the object towards the light, in camera axes (right, up,
    /// towards the camera): near the camera, slightly up and to the left.
    pub light: Vec3,
}

impl View {
    /// The oblique view of CT volumes (z up), used for the tooth and for user volumes.
    pub fn oblique() -> Self {
        View {
            forward: Vec3::new(0.6, 1.0, -0.25).normalize(),
            up: Vec3::Z,
            fov_deg: 30.0,
            light: Vec3::new(-0.35, 0.45, 0.85).normalize(),
        }
    }

    /// The view of the torus comparison: from above the equator, z up.
    pub fn torus() -> Self {
        View {
            forward: Vec3::new(0.0, 1.0, -0.85).normalize(),
            up: Vec3::Z,
            fov_deg: 30.0,
            light: Vec3::new(-0.5, 0.6, 0.65).normalize(),
        }
    }
}

/// A camera looking along `view.forward` at the centre of `points`, at the distance that
/// just fits them into a `width × height` image (8 % margin), and the position of the
/// light `view.light` at three times that distance.
pub fn framing_camera(
    points: &[Vec3],
    view: &View,
    width: u32,
    height: u32,
) -> Result<(Camera, Vec3)> {
    let (lo, hi) = points.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    if !(lo.is_finite() && hi.is_finite()) {
        return Err(PipelineError::invalid(
            "mesh",
            format!("{} points", points.len()),
            "needs at least one finite vertex to frame",
        ));
    }
    let centre = 0.5 * (lo + hi);
    let forward = view.forward.normalize();
    let right = forward.cross(view.up).normalize();
    let up = right.cross(forward);
    let aspect = (width as f32 / height.max(1) as f32).min(1.0);
    let t = (0.5 * view.fov_deg.to_radians()).tan() / 1.08;
    // A point at offset (u, v, w) from the centre fits if |u| ≤ t·aspect·(dist + w) and
    // |v| ≤ t·(dist + w).
    let dist = points
        .iter()
        .map(|p| {
            let q = *p - centre;
            (q.dot(right).abs() / aspect).max(q.dot(up).abs()) / t - q.dot(forward)
        })
        .fold(0.0f32, f32::max)
        .max(1e-3);
    let eye = centre - dist * forward;
    let camera = Camera::look_at(eye, centre, up, view.fov_deg, width, height)?;
    let l = view.light.normalize();
    let light = centre + 3.0 * dist * (l.x * right + l.y * up - l.z * forward);
    Ok((camera, light))
}

/// The tracer's mesh of a tracked surface with one normal per vertex, in world
/// coordinates. Normals computed in voxel coordinates are carried to the world by the
/// inverse spacing (a gradient's transformation), so anisotropic voxels shade correctly.
pub fn trace_mesh(mesh: &QuadMesh, normals: &[DVec3]) -> Result<Mesh> {
    let positions: Vec<Vec3> = mesh.vertices.iter().map(|v| v.as_vec3()).collect();
    let normals = if mesh.spacing == DVec3::ONE {
        normals.iter().map(|n| n.as_vec3()).collect()
    } else {
        let inv = mesh.spacing.recip();
        normals
            .iter()
            .map(|n| (*n * inv).normalize_or_zero().as_vec3())
            .collect()
    };
    Ok(Mesh::new(
        positions,
        Some(normals),
        Vec::new(),
        mesh.fan_quads(),
    )?)
}

/// The comparison scene of one shaded surface: the thesis's Phong material, the local
/// integrator without shadows, one white point light at `light`, a near-black background.
pub fn comparison_scene(mesh: Mesh, camera: Camera, light: Vec3) -> Result<Scene> {
    let mut b = SceneBuilder::new(camera).settings(RenderSettings {
        integrator: IntegratorKind::Local,
        shadows: false,
        background: Vec3::splat(0.02),
        ..RenderSettings::default()
    });
    let mat = b.material(Material::thesis_phong())?;
    b.shape(Primitive::Mesh(mesh), mat, None)?;
    b.point_light(PointLight::new(light, Vec3::ONE)?);
    Ok(b.build()?)
}

/// Renders `mesh` once per set of normals, every panel with the same camera framing the
/// surface in a `size × size` image and the same light: the images and their stats.
pub fn render_panels(
    mesh: &QuadMesh,
    normals: &[&[DVec3]],
    view: &View,
    size: u32,
) -> Result<Vec<(Image, RenderStats)>> {
    let positions: Vec<Vec3> = mesh.vertices.iter().map(|v| v.as_vec3()).collect();
    let (camera, light) = framing_camera(&positions, view, size, size)?;
    normals
        .iter()
        .map(|n| {
            let scene = comparison_scene(trace_mesh(mesh, n)?, camera, light)?;
            Ok(luz_trace::render(&scene))
        })
        .collect()
}
