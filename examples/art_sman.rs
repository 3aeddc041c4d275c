//! Reconstruct blob coefficients with ART from parallel projections of a ball, then give
//! the tracked voxel surface SMAN normals (SPEC §4, §5) and compare them with GMAN from
//! the binary volume.
//!
//! The projections are exact chords of the ball, so they carry the sub-voxel position of
//! its surface that the binary volume has lost; SMAN turns that into normals.
//!
//! ```sh
//! cargo run --release --example art_sman -- [D] [views] [iterations]
//! ```

use glam::DVec3;
use luz::art::{
    BccGrid, Coefficients, Order, ParallelBeam, Params, ProjectionSystem, Projections, Smoothing,
    art, hemisphere_directions, solid,
};
use luz::normals::{ErrorStats, Gman, NormalEstimator, Sman, Source};
use luz::surface::{Ball, Connectivity, PhantomGrid, track, voxelize};
use std::time::Instant;

/// What one run measured: (GMAN rms, SMAN rms).
fn run(
    d: usize,
    views: usize,
    iterations: usize,
) -> Result<(f64, f64), Box<dyn std::error::Error>> {
    // The phantom: a ball of diameter D in a grid with 3 empty voxels on every side. The
    // tracked surface and SMAN both work in that grid's voxel coordinates, where the
    // world origin (the ball's centre) sits at -grid.origin.
    let ball = Ball::of_size(d)?;
    let grid = PhantomGrid::for_size(d, 3)?;
    let binary = voxelize(&ball, &grid)?;
    let mesh = track(&binary, Connectivity::Six)?;
    let [nx, ny, nz] = binary.dims();
    let centre = -grid.origin;

    // Measurements: `views` parallel projections over the hemisphere, a detector of unit
    // pixels a little wider than the volume, exact chords through the analytic ball.
    let side = nx.max(ny).max(nz) + 8;
    let beam = ParallelBeam::new(hemisphere_directions(views)?, side, side, 1.0, centre)?;
    let data = Projections::of_solid(beam, &solid::Ball::new(centre, ball.radius)?);

    // Unknowns: the SMAN blob (m = 2, a = 2.40, α = 13.3633) on the bcc lattice of spacing
    // 1/√2, covering the volume and one blob radius around it.
    let blob = Sman::thesis_blob();
    let a = blob.a();
    let lattice = BccGrid::covering(
        DVec3::splat(-a),
        DVec3::new(nx as f64, ny as f64, nz as f64) - 1.0 + a,
        luz::normals::sman::SMAN_SPACING,
    )?;
    let system = ProjectionSystem::new(data, lattice, blob)?;

    // ART (Kaczmarz, SPEC §5) from zero, views in the order that spreads them apart.
    let t = Instant::now();
    let mut c = vec![0.0; lattice.len()];
    let params = Params {
        lambda: 0.5,
        iterations,
        tolerance: None,
        order: Order::Spread,
    };
    let report = art(&system, &params, &mut c)?;
    println!(
        "ART: {} rays, {} blobs, {iterations} iterations in {:.2} s, residual {:.3e} -> {:.3e}",
        system.projections().values().len(),
        lattice.len(),
        t.elapsed().as_secs_f64(),
        report.initial_residual,
        report
            .residuals
            .last()
            .copied()
            .unwrap_or(report.initial_residual)
    );

    // Smooth the fit on the lattice (docs/art.md), keep the blobs near the vertices, and
    // take SMAN normals: the gradient of the expansion at every vertex.
    let points: Vec<DVec3> = (0..mesh.vertices.len())
        .map(|i| mesh.vertex_voxel(i))
        .collect();
    let coefficients = Coefficients::from_values(lattice, blob, c)?;
    let smoothed = Smoothing::new(Smoothing::DEFAULT_RADIUS, luz::normals::sman::SMAN_SPACING)?
        .apply_near(&coefficients, &points);
    let sman = Sman::new(smoothed.to_expansion_near(&points)?.with_table(4096)?)?;
    let source = Source::binary(&binary);
    let sman_normals = sman.estimate(&source, &mesh)?.normals;
    let gman_normals = Gman::thesis()?.estimate(&source, &mesh)?.normals;

    let s = ErrorStats::against_shape(&sman_normals, &mesh, &ball)?;
    let g = ErrorStats::against_shape(&gman_normals, &mesh, &ball)?;
    println!("ball D = {d}, {} vertices", mesh.vertices.len());
    println!(
        "  GMAN (binary voxels): rms {:.3e}, mean {:.2}°",
        g.rms, g.mean_deg
    );
    println!(
        "  SMAN ({views} projections): rms {:.3e}, mean {:.2}°",
        s.rms, s.mean_deg
    );
    Ok((g.rms, s.rms))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let mut next = |default: usize| -> Result<usize, std::num::ParseIntError> {
        args.next().map_or(Ok(default), |s| s.parse())
    };
    let (d, views, iterations) = (next(25)?, next(60)?, next(2)?);
    run(d, views, iterations)?;
    Ok(())
}

/// CI runs this example at a small size (`cargo test --example art_sman`).
#[test]
fn sman_from_projections_beats_gman_from_binary_voxels() {
    let (gman, sman) = run(17, 30, 1).unwrap();
    assert!(sman < gman, "SMAN {sman} vs GMAN {gman}");
}
