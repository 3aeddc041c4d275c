//! The ray–blob kernel against its bound (docs/art.md "Kernels"): the footprint lookup and
//! multiply-add alone, then one ART sweep, one SART sweep and one residual (a forward
//! projection) of a small ball from exact projections. Pairs per second follow from the
//! pair counts the bench prints.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::DVec3;
use luz_art::solid::Ball;
use luz_art::{
    BccGrid, Footprint, LinearSystem, Order, ParallelBeam, ProjectionSystem, Projections,
    hemisphere_directions, residual,
};
use luz_blob::Blob;
use std::hint::black_box;

fn blob() -> Blob {
    Blob::new(2, 13.3633, 2.40).unwrap()
}

/// The bound: a stream of squared pixel distances, each looked up in the footprint table
/// and multiplied into a sum with a coefficient (what one ray–blob pair costs at least).
fn footprint_lookup_fma(c: &mut Criterion) {
    let table = Footprint::new(&blob(), 4096).unwrap();
    let fp = table.in_pixels(1.0);
    let n = 4096usize;
    // distances spread over the disc and a little beyond, as a row's candidates are
    let r2 = (fp.radius() * fp.radius()) as f32;
    let d2: Vec<f32> = (0..n)
        .map(|i| ((i * 2654435761) % n) as f32 / n as f32 * 1.4 * r2)
        .collect();
    let coef: Vec<f32> = (0..n).map(|i| 0.5 + (i % 7) as f32 * 0.01).collect();
    let mut g = c.benchmark_group("footprint");
    g.throughput(Throughput::Elements(n as u64));
    g.bench_function("lookup+fma (4096 pairs)", |b| {
        b.iter(|| {
            let mut s = 0.0f32;
            for (&d, &cj) in black_box(&d2).iter().zip(black_box(&coef)) {
                s += fp.weight(d) * cj;
            }
            s
        })
    });
    g.finish();
}

fn ball_system(size: f64, views: usize) -> ProjectionSystem {
    let radius = size / 2.0;
    let side = size as usize + 8;
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let beam = ParallelBeam::new(
        hemisphere_directions(views).unwrap(),
        side,
        side,
        1.0,
        DVec3::ZERO,
    )
    .unwrap();
    let ball = Ball::new(DVec3::ZERO, radius).unwrap();
    let m = radius + 3.0;
    let grid = BccGrid::covering(DVec3::splat(-m), DVec3::splat(m), h).unwrap();
    ProjectionSystem::new(Projections::of_solid(beam, &ball), grid, blob()).unwrap()
}

fn sweeps(c: &mut Criterion) {
    let system = ball_system(21.0, 40);
    let pairs = system.pair_count();
    eprintln!(
        "ball D = 21, 40 views of 29²: {} rays, {} blobs, {pairs} ray–blob pairs",
        system.measurements().len(),
        system.unknowns()
    );
    let schedule = system.schedule(Order::Spread);
    let start: Vec<f64> = vec![0.05; system.unknowns()];
    let mut g = c.benchmark_group("projector D=21 x40");
    g.sample_size(10);
    g.throughput(Throughput::Elements(pairs));
    g.bench_function("art sweep (row action)", |b| {
        b.iter(|| {
            let mut x = start.clone();
            system.art_sweep(&schedule, 0.5, &mut x);
            x
        })
    });
    let blocks = system.view_blocks(Order::Spread, 1);
    g.bench_function("sart sweep (1 view per block)", |b| {
        b.iter(|| {
            let mut x = start.clone();
            system.block_sweep(&blocks, 0.5, &mut x);
            x
        })
    });
    g.bench_function("residual (forward splat)", |b| {
        b.iter(|| residual(&system, black_box(&start)))
    });
    g.finish();
}

criterion_group!(benches, footprint_lookup_fma, sweeps);
criterion_main!(benches);
