//! Position and normal errors of the sub-voxel placement on a phantom, against its
//! analytic solid: `cargo run --release -p luz-normals --example subvoxel_errors -- torus 101 gray`.
//!
//! Arguments: `KIND D [gray|binary] [ALPHA [A]]` (another main blob; the thin-part blob
//! stays), and anywhere `tube=R` for a torus of tube radius R (docs/surface.md's thin-tube
//! table). The smooth surface's normal error is also printed by latitude.

use luz_normals::{ErrorStats, Gman, NormalEstimator, Source, SubVoxel};
use luz_surface::{AnalyticShape, Connectivity, Phantom, PhantomKind, track};
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let all: Vec<String> = std::env::args().skip(1).collect();
    let tube: Option<f64> = match all.iter().find_map(|a| a.strip_prefix("tube=")) {
        Some(r) => Some(r.parse()?),
        None => None,
    };
    let args: Vec<&String> = all.iter().filter(|a| !a.starts_with("tube=")).collect();
    let kind: PhantomKind = args.first().map_or("torus", |s| s.as_str()).parse()?;
    let size: usize = args.get(1).map_or(Ok(61), |s| s.parse())?;
    let gray = args.get(2).is_some_and(|s| *s == "gray");
    let mut phantom = Phantom::new(kind, size)?;
    if let Some(r) = tube {
        phantom = phantom.with_tube(r)?;
    }
    let binary = phantom.binary()?;
    let levels = phantom.gray()?;
    let shape = phantom.shape()?;
    let t = Instant::now();
    let mut mesh = track(&binary, Connectivity::Six)?;
    let track_s = t.elapsed().as_secs_f64();
    let source = if gray {
        Source::with_gray(&binary, &levels)?
    } else {
        Source::binary(&binary)
    };
    let t = Instant::now();
    let corner = Gman::thesis()?.estimate(&source, &mesh)?;
    let gman_s = t.elapsed().as_secs_f64();
    let e = ErrorStats::against_shape(&corner.normals, &mesh, &shape)?;
    report("voxel", &mesh, &shape, &e);
    let t = Instant::now();
    let mut subvoxel = SubVoxel::for_source(&source)?;
    if let Some(alpha) = args.get(3) {
        let alpha: f64 = alpha.parse()?;
        let a = args.get(4).map_or_else(
            || luz_blob::params::a_for(luz_blob::Grid::Cubic, 1.0, alpha, 2),
            |a| Ok(a.parse::<f64>().unwrap_or(f64::NAN)),
        )?;
        subvoxel = subvoxel.with_blob(luz_blob::Blob::new(2, alpha, a)?);
    }
    let kernel = luz_normals::JetKernel::new(subvoxel.blob())?;
    let kernel_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let jets = kernel.jets(source.field(), source.dims(), &mesh);
    println!(
        "jet kernel {kernel_s:.4} s ({} pairs), jets {:.4} s for {}",
        kernel.pairs(),
        t.elapsed().as_secs_f64(),
        jets.len()
    );
    let t = Instant::now();
    let placement = subvoxel.place(&source, &mesh, 0.5)?;
    let place_s = t.elapsed().as_secs_f64();
    placement.apply(&mut mesh)?;
    let e = ErrorStats::against_shape(&placement.normals.normals, &mesh, &shape)?;
    report("smooth", &mesh, &shape, &e);
    by_latitude(&mesh, &shape, &placement.normals.normals);
    println!(
        "{} vertices; track {track_s:.3} s, gman {gman_s:.3} s, placement {place_s:.3} s; held {:?}, max offset {:.3}, fallbacks {}",
        mesh.vertices.len(),
        placement.held,
        placement.max_offset,
        placement.normals.fallbacks
    );
    Ok(())
}

/// The mean normal error by latitude |θ| of the analytic normal (asin |n_z|), in bands of
/// 15°: 0° is where the surface is vertical (a torus's equators), 90° where it is
/// horizontal (the top and bottom of the tube or ball).
fn by_latitude(mesh: &luz_surface::QuadMesh, shape: &dyn AnalyticShape, normals: &[glam::DVec3]) {
    let mut sum = [0.0f64; 6];
    let mut count = [0usize; 6];
    for (&p, n) in mesh.vertices.iter().zip(normals) {
        let a = shape.normal(p);
        let band = ((a.z.abs().min(1.0).asin().to_degrees() / 15.0) as usize).min(5);
        sum[band] += a.dot(*n).clamp(-1.0, 1.0).acos().to_degrees();
        count[band] += 1;
    }
    let bands: Vec<String> = (0..6)
        .filter(|&b| count[b] > 0)
        .map(|b| {
            format!(
                "{}–{}°: {:.3}",
                15 * b,
                15 * b + 15,
                sum[b] / count[b] as f64
            )
        })
        .collect();
    println!("  normal mean by latitude: {}", bands.join(", "));
}

fn report(name: &str, mesh: &luz_surface::QuadMesh, shape: &dyn AnalyticShape, e: &ErrorStats) {
    let d: Vec<f64> = mesh
        .vertices
        .iter()
        .map(|&p| shape.signed_distance(p).abs())
        .collect();
    let mean = d.iter().sum::<f64>() / d.len() as f64;
    let max = d.iter().copied().fold(0.0, f64::max);
    println!(
        "{name:>7}: position mean {mean:.4} max {max:.4}; normal mean {:.3} p95 {:.3} max {:.2} deg",
        e.mean_deg, e.p95_deg, e.max_deg
    );
}
