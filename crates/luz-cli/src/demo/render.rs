//! The "Rendering" part of `luz demo`: the built-in scenes (diffraction, polarization filter
//! scenes and their polarization visualizations, the bunny scenes).

use super::{DemoContext, Figure};
use crate::scenes;
use anyhow::Context as _;
use luz_polar::Stokes;
use luz_polar::visualize::{DopRamp, aolp_rgb, dop_rgb, to_rgb8};
use luz_trace::{Image, ToneMap};
use std::path::Path;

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
        let mut scene = scenes::example(name, &ctx.data)?;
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
