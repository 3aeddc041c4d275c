//! Renders a scene file several times and prints one JSON line with the fastest and the
//! median render time and the image mean (the timing half of `benches/mitsuba_trace.py`).
//!
//! ```sh
//! RAYON_NUM_THREADS=2 cargo run --release -p luz-trace --example trace_scene -- \
//!     scene.toml [REPEATS] [OUT.exr|OUT.png|OUT.pfm] [--polarized]
//! ```
//!
//! `--polarized` renders through the polarized path (Stokes vectors) even where the
//! scene does not need it, to measure what that path costs.

use luz_trace::{PolarizedRgb, ToneMap, render, render_as, scene_file};
use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let usage = "usage: trace_scene SCENE.toml [REPEATS] [OUT] [--polarized]";
    let (flags, mut args): (Vec<String>, Vec<String>) =
        std::env::args().skip(1).partition(|a| a.starts_with("--"));
    let polarized = match flags.as_slice() {
        [] => false,
        [f] if f == "--polarized" => true,
        _ => return Err(format!("unknown option among {flags:?}; {usage}").into()),
    };
    if args.is_empty() || args.len() > 3 {
        return Err(usage.into());
    }
    let out = (args.len() == 3).then(|| args.remove(2));
    let repeats: usize = args.get(1).map_or(Ok(5), |s| s.parse())?;
    let scene_path = &args[0];
    if let Some(out) = &out {
        luz_io::check_not_input(out, [scene_path])?;
    }
    let scene = scene_file::load(Path::new(scene_path))?;
    let render = |scene: &luz_trace::Scene| {
        if polarized {
            render_as::<PolarizedRgb>(scene, &|_, _| {})
        } else {
            render(scene)
        }
    };
    // One warm-up render, then the timed ones.
    let (mut image, mut stats) = render(&scene);
    let mut times = Vec::with_capacity(repeats);
    for _ in 0..repeats.max(1) {
        (image, stats) = render(&scene);
        times.push(stats.seconds);
    }
    times.sort_by(f64::total_cmp);
    if let Some(out) = out {
        if out.ends_with(".pfm") {
            write_pfm(&image, Path::new(&out))?;
        } else {
            image.write(Path::new(&out), ToneMap::Clamp { exposure: 1.0 })?;
        }
    }
    let mean = image.mean();
    println!(
        "{{\"min_s\": {:.5}, \"median_s\": {:.5}, \"mean\": {:.6}, \"rays\": {}, \"mrays_per_s\": {:.2}, \"polarized\": {}, \"primitives\": {}}}",
        times[0],
        times[times.len() / 2],
        (mean.x + mean.y + mean.z) / 3.0,
        stats.rays,
        stats.rays as f64 / times[0] / 1e6,
        stats.polarized,
        scene.primitive_count()
    );
    Ok(())
}

/// Writes the linear radiance as a little-endian colour PFM (rows bottom to top), a format
/// numpy reads in two lines, atomically.
fn write_pfm(image: &luz_trace::Image, path: &Path) -> luz_io::Result<()> {
    let mut out = format!("PF\n{} {}\n-1.0\n", image.width, image.height).into_bytes();
    for y in (0..image.height).rev() {
        for x in 0..image.width {
            for c in image.pixel(x, y).to_array() {
                out.extend_from_slice(&c.to_le_bytes());
            }
        }
    }
    luz_io::write_bytes(path, &out)
}
