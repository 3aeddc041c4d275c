//! SMAN from projections at the scale of the thesis's experiment: the torus of size D
//! (R = D/3, r = D/6, 3 empty voxels around it) seen in `views` parallel projections on a
//! detector covering it (unit pixels, the volume's side + 8), exact chords; blob
//! coefficients fitted by row-action ART (or SART / OS-SART), smoothed on the lattice near
//! the tracked surface, SMAN normals from them and their rms error next to GMAN's from
//! the binary volume (theory §4, §5; docs/art.md "Scale").
//!
//! ```sh
//! cargo run --release -p luz-art --example scale_torus -- [D] [views] [iterations] [solver]
//! ```
//! Defaults: D = 201, 500 views, 1 iteration, solver `art` (λ = 0.5); `sart` or `sart:N`
//! (N views per block, λ = 0.25, the best SMAN rms in docs/art.md's sweep); a fifth
//! argument sets λ. It prints each stage's wall and CPU time, the ray–blob
//! pairs and the peak memory.

use glam::DVec3;
use luz_art::{
    BccGrid, Coefficients, LinearSystem, Order, ParallelBeam, Params, ProjectionSystem,
    Projections, Smoothing, art, hemisphere_directions, sart, solid,
};
use luz_normals::{ErrorStats, Gman, NormalEstimator, Sman, Source};
use luz_surface::{Connectivity, PhantomGrid, Torus, track, voxelize};
use std::time::Instant;

/// CPU seconds of this process (all threads), NaN where the system does not report them.
fn cpu_seconds() -> f64 {
    luz_io::cpu_seconds().unwrap_or(f64::NAN)
}

/// Peak resident memory in MB, NaN where the system does not report it.
fn peak_mb() -> f64 {
    luz_io::peak_resident_bytes().map_or(f64::NAN, |b| b as f64 / (1 << 20) as f64)
}

struct Stage {
    wall: Instant,
    cpu: f64,
}

impl Stage {
    fn start() -> Self {
        Stage {
            wall: Instant::now(),
            cpu: cpu_seconds(),
        }
    }

    fn done(self, what: &str) -> f64 {
        let wall = self.wall.elapsed().as_secs_f64();
        let cpu = cpu_seconds() - self.cpu;
        println!("  {what:<34} wall {wall:8.2} s   cpu {cpu:8.2} s");
        wall
    }
}

/// What one run measured: (GMAN rms, SMAN rms, seconds per iteration).
pub fn run(
    d: usize,
    views: usize,
    iterations: usize,
    solver: &str,
    lambda: Option<f64>,
) -> Result<(f64, f64, f64), Box<dyn std::error::Error>> {
    let torus = Torus::of_size(d)?;
    let grid = PhantomGrid::for_size(d, 3)?;
    let centre = -grid.origin;
    let stage = Stage::start();
    let binary = voxelize(&torus, &grid)?;
    let mesh = track(&binary, Connectivity::Six)?;
    stage.done("voxelize + track");
    let [nx, ny, nz] = binary.dims();
    let side = nx.max(ny).max(nz) + 8;
    let beam = ParallelBeam::new(hemisphere_directions(views)?, side, side, 1.0, centre)?;
    let stage = Stage::start();
    let data = Projections::of_solid(beam, &solid::Torus::new(centre, torus.major, torus.minor)?);
    stage.done("exact projections");
    let blob = Sman::thesis_blob();
    let a = blob.a();
    let lattice = BccGrid::covering(
        DVec3::splat(-a),
        DVec3::new(nx as f64, ny as f64, nz as f64) - 1.0 + a,
        luz_normals::sman::SMAN_SPACING,
    )?;
    let system = ProjectionSystem::new(data, lattice, blob)?;
    println!(
        "torus D = {d}: {views} views of {side}², {} rays, {} blobs, {} vertices, {} threads",
        system.measurements().len(),
        lattice.len(),
        mesh.vertices.len(),
        rayon::current_num_threads()
    );
    let mut c = vec![0.0; lattice.len()];
    let stage = Stage::start();
    let report = match solver.strip_prefix("sart") {
        Some(rest) => {
            let per_block = rest.strip_prefix(':').map_or(Ok(1), str::parse)?;
            let params = Params {
                lambda: lambda.unwrap_or(0.25),
                iterations,
                tolerance: None,
                order: Order::Spread,
            };
            sart(&system, &params, per_block, &mut c)?
        }
        None => {
            let params = Params {
                lambda: lambda.unwrap_or(0.5),
                iterations,
                tolerance: None,
                order: Order::Spread,
            };
            art(&system, &params, &mut c)?
        }
    };
    stage.done(&format!("{solver}: {iterations} it. + residuals"));
    let per_iteration = report.iteration_seconds.iter().sum::<f64>() / iterations as f64;
    println!(
        "  {solver}: {per_iteration:.2} s per iteration (residual evaluation excluded), residual {:.4e} -> {:?}",
        report.initial_residual, report.residuals
    );
    let stage = Stage::start();
    let points: Vec<DVec3> = (0..mesh.vertices.len())
        .map(|i| mesh.vertex_voxel(i))
        .collect();
    let coefficients = Coefficients::from_values(lattice, blob, c)?;
    let smoothed = Smoothing::new(Smoothing::DEFAULT_RADIUS, luz_normals::sman::SMAN_SPACING)?
        .apply_near(&coefficients, &points);
    let sman = Sman::new(smoothed.to_expansion_near(&points)?.with_table(4096)?)?;
    let source = Source::binary(&binary);
    let sman_normals = sman.estimate(&source, &mesh)?.normals;
    stage.done("smoothing R = 4 + SMAN normals");
    let stage = Stage::start();
    let gman_normals = Gman::thesis()?.estimate(&source, &mesh)?.normals;
    stage.done("GMAN normals (binary voxels)");
    let s = ErrorStats::against_shape(&sman_normals, &mesh, &torus)?;
    let g = ErrorStats::against_shape(&gman_normals, &mesh, &torus)?;
    println!(
        "  SMAN from projections: rms {:.3e} (mean {:.2}°, max {:.2}°); GMAN from binary voxels: rms {:.3e}; peak memory {:.0} MB",
        s.rms,
        s.mean_deg,
        s.max_deg,
        g.rms,
        peak_mb()
    );
    Ok((g.rms, s.rms, per_iteration))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let num = |i: usize, default: usize| -> Result<usize, std::num::ParseIntError> {
        args.get(i).map_or(Ok(default), |s| s.parse())
    };
    let (d, views, iterations) = (num(0, 201)?, num(1, 500)?, num(2, 1)?);
    let solver = args.get(3).map_or("art", String::as_str);
    let lambda = args.get(4).map(|s| s.parse::<f64>()).transpose()?;
    run(d, views, iterations, solver, lambda)?;
    Ok(())
}
