//! Renders a scene file several times and prints one JSON line with the fastest and the
//! median render time and the image mean (the timing half of `benches/mitsuba_trace.py`).
//!
//! ```sh
//! RAYON_NUM_THREADS=2 cargo run --release -p luz-trace --example trace_scene -- \
//!     scene.toml [REPEATS] [OUT.exr|OUT.png|OUT.pfm]
//! ```

use luz_trace::{ToneMap, render, scene_file};
use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let scene_path = args
        .next()
        .ok_or("usage: trace_scene SCENE.toml [REPEATS] [OUT]")?;
    let repeats: usize = args.next().map_or(Ok(5), |s| s.parse())?;
    let out = args.next();
    let scene = scene_file::load(Path::new(&scene_path))?;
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
/// numpy reads in two lines.
fn write_pfm(image: &luz_trace::Image, path: &Path) -> std::io::Result<()> {
    let mut out = format!("PF\n{} {}\n-1.0\n", image.width, image.height).into_bytes();
    for y in (0..image.height).rev() {
        for x in 0..image.width {
            for c in image.pixel(x, y).to_array() {
                out.extend_from_slice(&c.to_le_bytes());
            }
        }
    }
    std::fs::write(path, out)
}
