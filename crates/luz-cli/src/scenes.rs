//! The built-in scenes of `luz render --example` and the demo: name, description, and the
//! scene itself.

use anyhow::Context as _;
use glam::Vec3;
use luz_fraunhofer::{Aperture, FarField, Form, Normalisation, thesis_composite};
use luz_trace::{
    Camera, Diffraction, IntegratorKind, LinearPolarization, Material, Mesh, PatternTexture,
    PointLight, PolarizationMode, Primitive, RenderSettings, Scene, SceneBuilder,
};
use std::path::Path;
use std::sync::Arc;

/// One built-in scene.
pub struct BuiltIn {
    /// Its name (`luz render --example NAME`).
    pub name: String,
    /// One line saying what it shows.
    pub description: String,
}

/// Every built-in scene.
pub fn list() -> anyhow::Result<Vec<BuiltIn>> {
    Ok(EXAMPLES
        .iter()
        .map(|(n, d)| BuiltIn {
            name: n.to_string(),
            description: d.to_string(),
        })
        .collect())
}

/// The built-in scene `name`.
pub fn load(name: &str) -> anyhow::Result<Scene> {
    example(name, &crate::paths::data_dir())
}

/// The built-in example scenes: name and description.
pub const EXAMPLES: [(&str, &str); 30] = [
    (
        "bunny",
        "the thesis's set-up: Stanford bunny on a matte plane, one point light, 640x420, whitted",
    ),
    (
        "bunny-local",
        "the bunny scene with the local Phong integrator (SPEC §4)",
    ),
    (
        "bunny-area",
        "the bunny scene lit by a quad area light, 16 samples",
    ),
    (
        "bunny-polarized",
        "the bunny scene with a linear-polarizer plate (90°) between bunny and camera",
    ),
    (
        "bunny-diffraction",
        "the bunny with the CD-pit diffraction material",
    ),
    ("bunny-both", "diffraction bunny behind the polarizer plate"),
    (
        "bunny-polarizer",
        "a bunny of linear-polarizer material (180°) under a 0° polarized light",
    ),
    (
        "bunny-polarizer-90",
        "the polarizer bunny turned to 90°: its shadow goes black",
    ),
    (
        "plane-circle",
        "circle-aperture diffraction pattern on a plane, point light",
    ),
    (
        "sphere-hexagon",
        "hexagon-aperture diffraction pattern on a sphere",
    ),
    (
        "plane-hexagon",
        "the plane-circle scene with the hexagon-aperture pattern",
    ),
    (
        "plane-cd-pit",
        "the plane-circle scene with the CD-pit pattern",
    ),
    (
        "sphere-circle",
        "the sphere-hexagon scene with the circle-aperture pattern",
    ),
    (
        "sphere-cd-pit",
        "the sphere-hexagon scene with the CD-pit pattern",
    ),
    (
        "bunny-circle",
        "the bunny-diffraction scene with the circle-aperture pattern",
    ),
    (
        "bunny-hexagon",
        "the bunny-diffraction scene with the hexagon-aperture pattern",
    ),
    (
        "plane-circle-light",
        "plane-circle with the back light moved right and further back",
    ),
    (
        "plane-circle-camera",
        "plane-circle seen from a camera moved to the left",
    ),
    (
        "sphere-hexagon-light",
        "sphere-hexagon with the front light moved from the right to the left",
    ),
    (
        "sphere-hexagon-camera",
        "sphere-hexagon seen from a camera moved to the right and down",
    ),
    (
        "bunny-diffraction-light",
        "bunny-diffraction with the light moved from the right to the left",
    ),
    (
        "bunny-diffraction-camera",
        "bunny-diffraction seen from a camera moved to the left",
    ),
    (
        "spheres-scales",
        "three hexagon-pattern spheres side by side, pattern scales 0.15, 0.3 and 0.6",
    ),
    (
        "plane-circle-point",
        "circle pattern on a plane under one point light (left)",
    ),
    (
        "plane-circle-area",
        "the same plane under one quad area light with the point light's intensity (right)",
    ),
    (
        "plane-circle-both",
        "the same plane under both lights: a sharp and a blurred pattern",
    ),
    (
        "filter-all",
        "0° polarized light through a 90° filter blocking all channels, over a diffraction plane",
    ),
    (
        "filter-red",
        "0° polarized light through a 90° filter blocking only red",
    ),
    (
        "light-45",
        "light polarized at 45° through a 0° filter (half the intensity)",
    ),
    (
        "red-diffraction",
        "a filter passing only red over a diffraction pattern",
    ),
];

/// A corner-centred colour pattern of an aperture from luz-fraunhofer: 256² bins of a 64²
/// aperture, log display (SPEC §6), thesis composite (red at 645 nm, green and blue scaled).
/// The CD pit is 8 pixels long, as in `luz pattern --aperture cd-pit`: a pit of only a
/// pixel or two would give a featureless pattern that fills the whole texture.
pub fn aperture_pattern(kind: &str) -> anyhow::Result<PatternTexture> {
    let ap = match kind {
        "circle" => Aperture::circle(64, 5.0, 1e-6, 4)?,
        "hexagon" => Aperture::hexagon(64, 6.0, 1e-6, 4)?,
        "cd-pit" => Aperture::cd_pit(64, luz_fraunhofer::aperture::cd::SHORTEST_PIT / 8.0, 4)?,
        other => anyhow::bail!("unknown aperture `{other}` (circle, hexagon, cd-pit)"),
    };
    let pattern = FarField::new(64, 64, 4)?.intensity(&ap)?;
    let shown = pattern.display(Form::LogSquared { weight: 2000.0 }, Normalisation::Peak)?;
    let rgb = thesis_composite(&shown);
    let texels = rgb.pixels().iter().map(|p| Vec3::from_array(*p)).collect();
    Ok(PatternTexture::new(rgb.width(), rgb.height(), texels)?.normalized())
}

fn bunny_mesh(data: &Path) -> anyhow::Result<Mesh> {
    let path = data.join("bunny.obj");
    let mut mesh =
        Mesh::load_obj(&path, "bunny").with_context(|| format!("loading {}", path.display()))?;
    mesh.compute_vertex_normals();
    // 9.65 units tall, base at y = 0: scale to about 1.9 units, centred on the origin.
    mesh.transform(glam::Mat4::from_scale(Vec3::splat(0.2)));
    Ok(mesh)
}

fn floor(b: &mut SceneBuilder, material: Material, size: f32) -> anyhow::Result<()> {
    let m = b.material(material)?;
    b.shape(
        Primitive::Quad {
            corner: Vec3::new(-size, 0.0, size),
            u: Vec3::new(2.0 * size, 0.0, 0.0),
            v: Vec3::new(0.0, 0.0, -2.0 * size),
        },
        m,
        None,
    )?;
    Ok(())
}

fn diffraction(pattern: &str, scale: f32, base: Material) -> anyhow::Result<Material> {
    diffraction_with(Arc::new(aperture_pattern(pattern)?), scale, base)
}

/// The examples' diffraction material over `base` with a computed pattern: strength 1.5,
/// falloff from 0.3 to 0.8 (sine of the angle from the specular direction).
fn diffraction_with(
    pattern: Arc<PatternTexture>,
    scale: f32,
    base: Material,
) -> anyhow::Result<Material> {
    let mut d = Diffraction::new(base, pattern, scale)?;
    d.strength = 1.5;
    d.inner = 0.3;
    d.outer = 0.8;
    Ok(Material::Diffraction(d))
}

fn grey() -> Material {
    Material::Matte {
        albedo: Vec3::splat(0.6),
    }
}

fn plastic(c: Vec3) -> Material {
    Material::Plastic {
        diffuse: c,
        specular: Vec3::splat(0.25),
        exponent: 40.0,
    }
}

/// The polarizer plate between bunny and camera: covers the left half of the view.
fn plate(b: &mut SceneBuilder, angle_deg: f32, mask: [bool; 3]) -> anyhow::Result<()> {
    let m = b.material(Material::Polarizer {
        angle_deg,
        mask,
        transmittance: 1.0,
    })?;
    b.shape(
        Primitive::Quad {
            corner: Vec3::new(-2.5, -0.5, 2.2),
            u: Vec3::new(2.5, 0.0, 0.0),
            v: Vec3::new(0.0, 3.5, 0.0),
        },
        m,
        None,
    )?;
    Ok(())
}

/// A built-in example scene by name (see [`EXAMPLES`]).
pub fn example(name: &str, data: &Path) -> anyhow::Result<Scene> {
    let bunny_cam = |position: Vec3| {
        Camera::look_at(position, Vec3::new(0.0, 0.8, 0.0), Vec3::Y, 35.0, 640, 420)
    };
    let bunny_eye = Vec3::new(0.0, 1.6, 5.0);
    let mut settings = RenderSettings::default();
    let b = match name {
        "bunny"
        | "bunny-local"
        | "bunny-area"
        | "bunny-polarized"
        | "bunny-diffraction"
        | "bunny-both"
        | "bunny-circle"
        | "bunny-hexagon"
        | "bunny-diffraction-light"
        | "bunny-diffraction-camera" => {
            if name == "bunny-local" {
                settings.integrator = IntegratorKind::Local;
            }
            let eye = if name == "bunny-diffraction-camera" {
                Vec3::new(-3.0, 2.2, 4.0)
            } else {
                bunny_eye
            };
            let light = if name == "bunny-diffraction-light" {
                Vec3::new(-2.5, 4.0, 2.0)
            } else {
                Vec3::new(2.0, 4.0, 3.0)
            };
            let mut b = SceneBuilder::new(bunny_cam(eye)?).settings(settings);
            floor(&mut b, grey(), 6.0)?;
            let pattern = match name {
                "bunny-circle" => Some("circle"),
                "bunny-hexagon" => Some("hexagon"),
                "bunny-diffraction"
                | "bunny-both"
                | "bunny-diffraction-light"
                | "bunny-diffraction-camera" => Some("cd-pit"),
                _ => None,
            };
            let mat = if let Some(pattern) = pattern {
                diffraction(pattern, 0.6, plastic(Vec3::new(0.5, 0.5, 0.55)))?
            } else if name == "bunny-local" {
                Material::thesis_phong()
            } else {
                plastic(Vec3::new(0.75, 0.7, 0.6))
            };
            let m = b.material(mat)?;
            b.shape(Primitive::Mesh(bunny_mesh(data)?), m, None)?;
            if name == "bunny-area" {
                let lamp = b.material(Material::Emissive {
                    radiance: Vec3::splat(12.0),
                })?;
                b.shape(
                    Primitive::Quad {
                        corner: Vec3::new(1.5, 4.0, 2.5),
                        u: Vec3::new(1.0, 0.0, 0.0),
                        v: Vec3::new(0.0, 0.0, 1.0),
                    },
                    lamp,
                    None,
                )?;
            } else {
                let intensity = if name == "bunny-local" {
                    Vec3::splat(0.92)
                } else {
                    Vec3::splat(25.0)
                };
                b.point_light(PointLight::new(light, intensity)?);
            }
            if name == "bunny-polarized" || name == "bunny-both" {
                plate(&mut b, 90.0, [true; 3])?;
            }
            b
        }
        "bunny-polarizer" | "bunny-polarizer-90" => {
            let mut b = SceneBuilder::new(bunny_cam(bunny_eye)?).settings(settings);
            floor(&mut b, grey(), 6.0)?;
            let angle = if name == "bunny-polarizer" {
                180.0
            } else {
                90.0
            };
            let m = b.material(Material::Polarizer {
                angle_deg: angle,
                mask: [true; 3],
                transmittance: 1.0,
            })?;
            b.shape(Primitive::Mesh(bunny_mesh(data)?), m, None)?;
            let ball = b.material(plastic(Vec3::new(0.2, 0.4, 0.8)))?;
            b.shape(
                Primitive::Sphere {
                    center: Vec3::new(-1.6, 0.5, -1.0),
                    radius: 0.5,
                },
                ball,
                None,
            )?;
            let pol = LinearPolarization::new(Vec3::X, 0.0)?;
            b.point_light(
                PointLight::new(Vec3::new(0.5, 5.0, 1.0), Vec3::splat(30.0))?.polarized(pol),
            );
            b
        }
        "plane-circle"
        | "plane-hexagon"
        | "plane-cd-pit"
        | "plane-circle-light"
        | "plane-circle-camera"
        | "sphere-hexagon"
        | "sphere-circle"
        | "sphere-cd-pit"
        | "sphere-hexagon-light"
        | "sphere-hexagon-camera" => {
            let plane = name.starts_with("plane");
            let pattern = if name.contains("hexagon") {
                "hexagon"
            } else if name.contains("cd-pit") {
                "cd-pit"
            } else {
                "circle"
            };
            let eye = match name {
                "plane-circle-camera" => Vec3::new(-2.0, 2.5, 4.5),
                "sphere-hexagon-camera" => Vec3::new(3.0, 1.2, 4.5),
                _ => Vec3::new(0.0, 2.0, 5.0),
            };
            let cam = Camera::look_at(eye, Vec3::new(0.0, 0.3, 0.0), Vec3::Y, 40.0, 640, 420)?;
            let mut b = SceneBuilder::new(cam).settings(settings);
            if plane {
                floor(&mut b, diffraction(pattern, 0.5, grey())?, 6.0)?;
                let ball = b.material(plastic(Vec3::new(0.7, 0.2, 0.2)))?;
                b.shape(
                    Primitive::Sphere {
                        center: Vec3::new(-1.2, 0.5, -0.5),
                        radius: 0.5,
                    },
                    ball,
                    None,
                )?;
            } else {
                floor(&mut b, grey(), 6.0)?;
                let m = b.material(diffraction(pattern, 0.6, plastic(Vec3::splat(0.3)))?)?;
                b.shape(
                    Primitive::Sphere {
                        center: Vec3::new(0.0, 0.9, 0.0),
                        radius: 0.9,
                    },
                    m,
                    None,
                )?;
            }
            // A back light (its pattern lies on the floor in front of the camera) and a
            // front light (its pattern lies on the sphere's upper right).
            let back = if name == "plane-circle-light" {
                Vec3::new(2.5, 3.0, -5.0)
            } else {
                Vec3::new(0.0, 3.0, -3.0)
            };
            let front = if name == "sphere-hexagon-light" {
                Vec3::new(-3.0, 3.0, 4.0)
            } else {
                Vec3::new(3.0, 4.0, 4.0)
            };
            b.point_light(PointLight::new(back, Vec3::splat(20.0))?);
            b.point_light(PointLight::new(front, Vec3::splat(10.0))?);
            b
        }
        "spheres-scales" => {
            let cam = Camera::look_at(
                Vec3::new(0.0, 1.4, 5.0),
                Vec3::new(0.0, 0.6, 0.0),
                Vec3::Y,
                40.0,
                640,
                420,
            )?;
            let mut b = SceneBuilder::new(cam).settings(settings);
            floor(&mut b, grey(), 6.0)?;
            let pattern = Arc::new(aperture_pattern("hexagon")?);
            for (x, scale) in [(-1.45, 0.15), (0.0, 0.3), (1.45, 0.6)] {
                let m = b.material(diffraction_with(
                    pattern.clone(),
                    scale,
                    plastic(Vec3::splat(0.3)),
                )?)?;
                b.shape(
                    Primitive::Sphere {
                        center: Vec3::new(x, 0.6, 0.0),
                        radius: 0.6,
                    },
                    m,
                    None,
                )?;
            }
            b.point_light(PointLight::new(
                Vec3::new(0.0, 4.0, 4.0),
                Vec3::splat(25.0),
            )?);
            b
        }
        "plane-circle-point" | "plane-circle-area" | "plane-circle-both" => {
            let cam = Camera::look_at(
                Vec3::new(0.0, 4.0, 6.0),
                Vec3::ZERO,
                Vec3::Y,
                45.0,
                640,
                420,
            )?;
            let mut b = SceneBuilder::new(cam).settings(settings);
            b.settings_mut().area_samples = 32;
            let mut d = Diffraction::new(grey(), Arc::new(aperture_pattern("circle")?), 1.5)?;
            d.strength = 1.5;
            d.inner = 0.1;
            d.outer = 0.3;
            floor(&mut b, Material::Diffraction(d), 6.0)?;
            let ball = b.material(plastic(Vec3::new(0.2, 0.4, 0.8)))?;
            b.shape(
                Primitive::Sphere {
                    center: Vec3::new(0.0, 0.4, 0.0),
                    radius: 0.4,
                },
                ball,
                None,
            )?;
            // Mirror-image positions: the point light's pattern lies left, the lamp's right.
            let intensity = 20.0;
            if name != "plane-circle-area" {
                b.point_light(PointLight::new(
                    Vec3::new(-4.0, 3.0, -2.0),
                    Vec3::splat(intensity),
                )?);
            }
            if name != "plane-circle-point" {
                // A downward-facing square whose intensity along its normal matches the
                // point light's (radiance × area).
                let side = 0.4;
                let lamp = b.material(Material::Emissive {
                    radiance: Vec3::splat(intensity / (side * side)),
                })?;
                b.shape(
                    Primitive::Quad {
                        corner: Vec3::new(4.0 - side / 2.0, 3.0, -2.0 - side / 2.0),
                        u: Vec3::new(side, 0.0, 0.0),
                        v: Vec3::new(0.0, 0.0, side),
                    },
                    lamp,
                    None,
                )?;
            }
            b
        }
        "filter-all" | "filter-red" | "light-45" | "red-diffraction" => {
            let cam = Camera::look_at(
                Vec3::new(0.0, 2.0, 5.0),
                Vec3::new(0.0, 0.3, 0.0),
                Vec3::Y,
                40.0,
                640,
                420,
            )?;
            let mut b = SceneBuilder::new(cam).settings(settings);
            floor(&mut b, diffraction("circle", 0.5, grey())?, 6.0)?;
            let ball = b.material(plastic(Vec3::new(0.8, 0.8, 0.8)))?;
            b.shape(
                Primitive::Sphere {
                    center: Vec3::new(1.2, 0.5, 0.5),
                    radius: 0.5,
                },
                ball,
                None,
            )?;
            let (light_angle, filter_angle, mask) = match name {
                "filter-all" => (0.0, 90.0, [true; 3]),
                "filter-red" => (0.0, 90.0, [true, false, false]),
                "light-45" => (45.0, 0.0, [true; 3]),
                _ => (0.0, 90.0, [false, true, true]),
            };
            // The filter: a square in front of the light, covering the floor's view of it.
            let f = b.material(Material::Polarizer {
                angle_deg: filter_angle,
                mask,
                transmittance: 1.0,
            })?;
            let lp = Vec3::new(0.0, 3.0, -3.0);
            b.shape(
                Primitive::Quad {
                    corner: lp + Vec3::new(1.5, -0.3, -1.5),
                    u: Vec3::new(-3.0, 0.0, 0.0),
                    v: Vec3::new(0.0, 0.0, 3.0),
                },
                f,
                None,
            )?;
            let pol = LinearPolarization::new(Vec3::X, light_angle)?;
            b.point_light(PointLight::new(lp, Vec3::splat(20.0))?.polarized(pol));
            b.point_light(PointLight::new(Vec3::new(3.0, 4.0, 4.0), Vec3::splat(6.0))?);
            b
        }
        other => {
            let known: Vec<&str> = EXAMPLES.iter().map(|e| e.0).collect();
            anyhow::bail!("unknown example `{other}` (known: {})", known.join(", "))
        }
    };
    let mut scene = b.build()?;
    if name.starts_with("bunny-polarizer")
        || name.starts_with("filter")
        || name == "light-45"
        || name == "red-diffraction"
    {
        scene.settings.polarization = PolarizationMode::Auto;
    }
    Ok(scene)
}
