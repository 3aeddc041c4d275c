//! Convergence of row-action ART against block-iterative SART / OS-SART on exact
//! projections of a phantom: for each solver and relaxation λ of one sweep, the relative
//! residual ‖y − Ac‖/‖y‖ and the SMAN normal rms (smoothing R = 4) after every iteration,
//! with the time per iteration (docs/art.md "Block-iterative solvers").
//!
//! ```sh
//! cargo run --release -p luz-art --example art_convergence -- [ball|torus] [D] [views] [iterations]
//! ```
//! Defaults: ball 31, 60 views, 8 iterations.

use glam::DVec3;
use luz_art::{
    BccGrid, Coefficients, Order, ParallelBeam, Params, ProjectionSystem, Projections, Smoothing,
    art_observed, hemisphere_directions, sart_observed, solid,
};
use luz_normals::{ErrorStats, NormalEstimator, Sman, Source};
use luz_surface::{AnalyticShape, Ball, Connectivity, PhantomGrid, Torus, track, voxelize};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let shape_name = args.first().map_or("ball", String::as_str);
    let num = |i: usize, default: usize| -> Result<usize, std::num::ParseIntError> {
        args.get(i).map_or(Ok(default), |s| s.parse())
    };
    let (d, views, iterations) = (num(1, 31)?, num(2, 60)?, num(3, 8)?);
    let grid = PhantomGrid::for_size(d, 3)?;
    let centre = -grid.origin;
    let (shape, solid): (Box<dyn AnalyticShape>, Box<dyn solid::Solid>) = match shape_name {
        "torus" => {
            let t = Torus::of_size(d)?;
            let s = solid::Torus::new(centre, t.major, t.minor)?;
            (Box::new(t), Box::new(s))
        }
        _ => {
            let b = Ball::of_size(d)?;
            let s = solid::Ball::new(centre, b.radius)?;
            (Box::new(b), Box::new(s))
        }
    };
    let binary = voxelize(shape.as_ref(), &grid)?;
    let mesh = track(&binary, Connectivity::Six)?;
    let [nx, ny, nz] = binary.dims();
    let side = nx.max(ny).max(nz) + 8;
    let beam = ParallelBeam::new(hemisphere_directions(views)?, side, side, 1.0, centre)?;
    let data = Projections::of_solid(beam, solid.as_ref());
    let blob = Sman::thesis_blob();
    let a = blob.a();
    let lattice = BccGrid::covering(
        DVec3::splat(-a),
        DVec3::new(nx as f64, ny as f64, nz as f64) - 1.0 + a,
        luz_normals::sman::SMAN_SPACING,
    )?;
    let system = ProjectionSystem::new(data, lattice, blob)?;
    let points: Vec<DVec3> = (0..mesh.vertices.len())
        .map(|i| mesh.vertex_voxel(i))
        .collect();
    let smoothing = Smoothing::new(Smoothing::DEFAULT_RADIUS, luz_normals::sman::SMAN_SPACING)?;
    let source = Source::binary(&binary);
    let sman_rms = |c: &[f64]| -> f64 {
        let eval = || -> Result<f64, Box<dyn std::error::Error>> {
            let coefficients = Coefficients::from_values(lattice, blob, c.to_vec())?;
            let smoothed = smoothing.apply_near(&coefficients, &points);
            let sman = Sman::new(smoothed.to_expansion_near(&points)?.with_table(4096)?)?;
            let n = sman.estimate(&source, &mesh)?.normals;
            Ok(ErrorStats::against_shape(&n, &mesh, shape.as_ref())?.rms)
        };
        eval().unwrap_or(f64::NAN)
    };
    println!(
        "{shape_name} D = {d}, {views} views of {side}², {} blobs; per iteration: residual / SMAN rms",
        lattice.len()
    );
    println!("solver, lambda, s/iteration, then per iteration: residual rms");
    for solver in ["art", "sart:1", "sart:10"] {
        for lambda in [0.25, 0.5, 1.0, 1.5] {
            let params = Params {
                lambda,
                iterations,
                tolerance: None,
                order: Order::Spread,
            };
            let mut c = vec![0.0; lattice.len()];
            let mut rms = Vec::new();
            let observe = |_: usize, c: &[f64]| rms.push(sman_rms(c));
            let report = match solver.strip_prefix("sart:") {
                Some(n) => sart_observed(&system, &params, n.parse()?, &mut c, observe)?,
                None => art_observed(&system, &params, &mut c, observe)?,
            };
            let per = report.iteration_seconds.iter().sum::<f64>() / iterations as f64;
            let cells: Vec<String> = report
                .residuals
                .iter()
                .zip(&rms)
                .map(|(r, s)| format!("{r:.4} {s:.2e}"))
                .collect();
            println!("{solver:<8} {lambda:<5} {per:6.3} | {}", cells.join(" | "));
        }
    }
    Ok(())
}
