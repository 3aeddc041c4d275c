//! `luz render`: renders a TOML scene file or a built-in example scene with luz-trace,
//! and the rendering part of `luz demo` (diffraction renders, polarization filter scenes
//! and their polarization visualizations, the bunny scenes).

use crate::demo::{DemoContext, Figure};
use anyhow::Context as _;
use glam::Vec3;
use indicatif::{ProgressBar, ProgressStyle};
use luz_fraunhofer::{Aperture, FarField, Form, Normalisation, thesis_composite};
use luz_polar::Stokes;
use luz_polar::visualize::{DopRamp, aolp_rgb, dop_rgb, to_rgb8};
use luz_trace::{
    Camera, Diffraction, Image, IntegratorKind, LinearPolarization, Material, Mesh, PatternTexture,
    PointLight, PolarizationMode, Primitive, RenderSettings, RenderStats, Scene, SceneBuilder,
    ToneMap,
};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Arguments of `luz render`.
#[derive(clap::Args)]
pub struct Args {
    /// Scene file (TOML); see crates/luz-trace/scenes/.
    pub scene: Option<PathBuf>,
    /// Render a built-in example scene instead (see --list).
    #[arg(long)]
    pub example: Option<String>,
    /// List the built-in example scenes and exit.
    #[arg(long)]
    pub list: bool,
    /// Output image: .png (sRGB) or .exr (linear; polarized renders add s0..s3 layers).
    #[arg(long, default_value = "render.png")]
    pub out: PathBuf,
    /// Samples per pixel (overrides the scene).
    #[arg(long)]
    pub spp: Option<u32>,
    /// Sampler seed (overrides the scene).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Exposure multiplier for the PNG.
    #[arg(long, default_value_t = 1.0)]
    pub exposure: f32,
    /// Print a JSON summary {"seconds","rays","mrays_per_s","polarized"} on stdout.
    #[arg(long)]
    pub json: bool,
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

/// Runs `luz render`.
pub fn run(args: Args) -> anyhow::Result<()> {
    if args.list {
        for (name, what) in EXAMPLES {
            println!("{name:25} {what}");
        }
        return Ok(());
    }
    let mut scene = match (&args.scene, &args.example) {
        (Some(path), None) => luz_trace::scene_file::load(path)?,
        (None, Some(name)) => example(name, &crate::demo::data_dir())?,
        (Some(_), Some(_)) => anyhow::bail!("give either a scene file or --example, not both"),
        (None, None) => anyhow::bail!("give a scene file, --example NAME or --list"),
    };
    if let Some(spp) = args.spp {
        anyhow::ensure!(spp >= 1, "--spp {spp}: must be >= 1");
        scene.settings.spp = spp;
    }
    if let Some(seed) = args.seed {
        scene.settings.seed = seed;
    }
    let bar = if args.json {
        ProgressBar::hidden()
    } else {
        let b = ProgressBar::new(0);
        b.set_style(
            ProgressStyle::with_template("{bar:40} {pos}/{len} tiles {elapsed}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        b
    };
    let (image, stats) = luz_trace::render_with_progress(&scene, &|done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    });
    bar.finish_and_clear();
    image.write(
        &args.out,
        ToneMap::Clamp {
            exposure: args.exposure,
        },
    )?;
    if args.json {
        println!("{}", summary_json(&stats));
    } else {
        eprintln!(
            "luz render: {} ({}x{}, {} spp) in {:.3} s, {} rays, {:.2} Mrays/s{}",
            args.out.display(),
            image.width,
            image.height,
            scene.settings.spp,
            stats.seconds,
            stats.rays,
            stats.mrays_per_s(),
            if stats.polarized { ", polarized" } else { "" }
        );
    }
    Ok(())
}

fn summary_json(s: &RenderStats) -> String {
    serde_json::json!({
        "seconds": s.seconds,
        "rays": s.rays,
        "mrays_per_s": s.mrays_per_s(),
        "polarized": s.polarized,
    })
    .to_string()
}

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

fn stokes_channel(image: &Image, c: usize) -> Vec<Stokes> {
    image
        .stokes
        .as_ref()
        .map(|st| {
            st.iter()
                .map(|p| Stokes::new(p[c].x as f64, p[c].y as f64, p[c].z as f64, p[c].w as f64))
                .collect()
        })
        .unwrap_or_default()
}

fn write_rgb(path: &Path, w: u32, h: u32, rgb: &[[f32; 3]]) -> anyhow::Result<()> {
    let img = image::RgbImage::from_raw(w, h, to_rgb8(rgb)).context("image size")?;
    img.save(path)?;
    Ok(())
}

/// Figures this part contributes to `luz demo`.
pub fn demo(ctx: &DemoContext) -> anyhow::Result<Vec<Figure>> {
    let section = "Rendering";
    let mut figures = Vec::new();
    let list: &[(&str, &str)] = &[
        (
            "bunny",
            "The thesis's scene: Stanford bunny (plastic) on a matte plane under one point light, whitted, 1 spp.",
        ),
        (
            "bunny-local",
            "The same with the local Phong model of SPEC §4 (κd 0.8, κs 0.5, γ 20, I 0.92), no ambient term.",
        ),
        (
            "bunny-area",
            "Lit by a 1×1 quad area light, 16 Monte Carlo samples per shading point (soft shadow).",
        ),
        (
            "bunny-diffraction",
            "The bunny with the CD-pit Fraunhofer pattern (luz-fraunhofer, thesis colour composite) around the specular direction.",
        ),
        (
            "plane-circle",
            "Circle-aperture pattern on the floor around the specular reflection of the back light (the front light's reflection falls below the view).",
        ),
        (
            "sphere-hexagon",
            "Hexagon-aperture pattern on a sphere; the pattern follows the specular direction across the curved surface.",
        ),
        (
            "plane-hexagon",
            "The plane-circle scene with the hexagon aperture: a six-armed star of fringes around the same specular point.",
        ),
        (
            "plane-cd-pit",
            "The plane-circle scene with one CD pit (0.83 × 0.5 µm, along the floor's x axis): elliptical fringes, long across the pit (its narrow direction spreads the light most).",
        ),
        (
            "sphere-circle",
            "The sphere-hexagon scene with the circle aperture: round rings around the sphere's highlight.",
        ),
        (
            "sphere-cd-pit",
            "The sphere-hexagon scene with the CD pit: an elliptical lobe with coloured rings at the highlight.",
        ),
        (
            "bunny-circle",
            "The bunny-diffraction scene with the circle aperture: ring fragments around every highlight, bent by the bumpy surface.",
        ),
        (
            "bunny-hexagon",
            "The bunny-diffraction scene with the hexagon aperture: finer fringes than the CD pit at the same scale.",
        ),
        (
            "plane-circle-light",
            "Compare with plane-circle: the back light moved from (0, 3, −3) to (2.5, 3, −5). The rings move right and up with the specular point, the ball's shadow turns.",
        ),
        (
            "plane-circle-camera",
            "Compare with plane-circle: same lights, camera moved from (0, 2, 5) to (−2, 2.5, 4.5). The rings now sit on another spot of the floor, in front of the red ball and partly cut by its shadow: the pattern follows the mirror direction, it is not painted on the floor.",
        ),
        (
            "sphere-hexagon-light",
            "Compare with sphere-hexagon: the front light moved from the right (3, 4, 4) to the left (−3, 3, 4). The star moves to the sphere's upper left.",
        ),
        (
            "sphere-hexagon-camera",
            "Compare with sphere-hexagon: camera moved right and down, same lights. The star sits where the sphere's normal halves the angle between light and camera, now near the middle of the visible disc.",
        ),
        (
            "bunny-diffraction-light",
            "Compare with bunny-diffraction: the light moved from the right (2, 4, 3) to the left (−2.5, 4, 2). The coloured highlights move to the head and the left flank, the shadow swings to the right.",
        ),
        (
            "bunny-diffraction-camera",
            "Compare with bunny-diffraction: seen from the left, same light. The highlights and their fringes appear on other parts of the body.",
        ),
        (
            "spheres-scales",
            "Hexagon pattern at scale 0.15, 0.3 and 0.6 (left to right; texture widths per unit sine of the angle from the specular direction). A larger scale packs more of the pattern into the same angle: the left sphere shows the magnified central lobe and first ring, the right one the whole star.",
        ),
        (
            "plane-circle-point",
            "One point light (left, out of view): sharp rings around its specular point and a hard shadow of the ball.",
        ),
        (
            "plane-circle-area",
            "One 0.4 × 0.4 quad area light in the mirror position (right), with the point light's intensity along its normal, 32 samples per shading point: the same rings blurred by the lamp's size (slight Monte Carlo noise), and a soft shadow.",
        ),
        (
            "plane-circle-both",
            "Both lights: a sharp pattern (point light) and a blurred one (area light), each at its own light's specular point, and two shadows.",
        ),
        (
            "bunny-polarized",
            "A linear-polarizer plate (90°) covers the left half: unpolarized (depolarized) light loses half its intensity.",
        ),
        (
            "filter-all",
            "0°-polarized light through a 90° filter placed at the light: every channel is blocked, the pattern and the light's highlight vanish (the second, unpolarized light remains).",
        ),
        (
            "filter-red",
            "The same filter acting on red only: the pattern and the lit floor turn cyan (green + blue pass untouched).",
        ),
        (
            "red-diffraction",
            "A filter that passes only red (it blocks green and blue of the 0° light): only the red part of the diffraction pattern remains.",
        ),
        (
            "light-45",
            "Light polarized at 45° through a 0° filter: half the intensity (cos² 45°).",
        ),
        (
            "bunny-polarizer",
            "A bunny made of polarizer material at 180° under 0°-polarized light: parallel axes, the bunny is invisible but for its outline (no shadow).",
        ),
        (
            "bunny-polarizer-90",
            "The polarizer bunny at 90°: crossed with the light, its shadow is black while the bunny itself stays clear.",
        ),
    ];
    // sphere-hexagon stays in quick mode: its light and camera variants are compared with it.
    let quick_skip = ["bunny-area", "bunny-polarizer-90"];
    let mut timings = Vec::new();
    for (name, caption) in list {
        if ctx.quick && quick_skip.contains(name) {
            continue;
        }
        let mut scene = example(name, &ctx.data)?;
        if ctx.quick && !scene.area_lights.is_empty() {
            // Area lights cost `area_samples` shadow rays per shading point: in quick mode
            // render a quarter of the pixels.
            scene.camera.width /= 2;
            scene.camera.height /= 2;
        }
        let (image, stats) = luz_trace::render(&scene);
        let file = format!("render/{name}.png");
        image.write_png(&ctx.file(&file)?, ToneMap::Clamp { exposure: 1.0 })?;
        timings.push((name.to_string(), stats));
        figures.push(
            Figure::new(
                section,
                &file,
                name,
                caption,
                &format!("luz render --example {name} --out {name}.png"),
            )
            .number("size", format!("{}x{}", image.width, image.height))
            .number("seconds", format!("{:.3}", stats.seconds))
            .number("Mrays/s", format!("{:.2}", stats.mrays_per_s()))
            .number("polarized path", stats.polarized),
        );
        if *name == "bunny-polarized" {
            // Polarization visualizations of the plate scene (luz-polar's colour maps).
            let w = image.width as usize;
            let h = image.height as usize;
            let st = stokes_channel(&image, 1);
            let dop = dop_rgb(&st, w, h, DopRamp::Heat)?;
            let aolp = aolp_rgb(&st, w, h, 0.05)?;
            for (kind, rgb, cap) in [
                (
                    "dop",
                    &dop,
                    "Degree of polarization (green channel, heat ramp): the plate's half is fully polarized, the rest unpolarized.",
                ),
                (
                    "aolp",
                    &aolp,
                    "Angle of linear polarization as hue (grey where unpolarized): 90° (cyan) behind the plate.",
                ),
            ] {
                let file = format!("render/bunny-polarized-{kind}.png");
                write_rgb(&ctx.file(&file)?, image.width, image.height, rgb)?;
                figures.push(Figure::new(
                    section,
                    &file,
                    &format!("bunny-polarized: {kind}"),
                    cap,
                    "luz render --example bunny-polarized --out bunny.exr (layers s0..s3)",
                ));
            }
            let exr = "render/bunny-polarized.exr";
            image.write_exr(&ctx.file(exr)?)?;
            figures.push(Figure::new(
                section,
                exr,
                "bunny-polarized: linear EXR with Stokes layers",
                "R, G, B plus s0.R … s3.B in the camera frame (x = image right, y = image up).",
                "luz render --example bunny-polarized --out bunny-polarized.exr",
            ));
        }
    }
    Ok(figures)
}
