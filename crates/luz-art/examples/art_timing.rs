//! Wall and CPU time of one ART sweep, one SART sweep and one residual (a forward
//! projection) on a phantom from exact parallel projections, with the ray–blob pair count
//! and pairs per second per core (docs/art.md "Kernels", docs/BENCHMARKS.md).
//!
//! `cargo run --release -p luz-art --example art_timing -- [ball|torus] [D] [views]`
//! (default: ball 41 100, the geometry of `luz art --phantom ball --size 41 --source
//! projections --projections 100`: unit pixels, detector D + 14 wide, 3 voxels of margin).
//! A fourth argument `art` times the ART sweep alone (no pair count, bound, residual or
//! SART: the run to give `valgrind --tool=callgrind` for instruction counts).

use glam::DVec3;
use luz_art::solid::{Ball, Solid, Torus};
use luz_art::{
    BccGrid, LinearSystem, Order, ParallelBeam, ProjectionSystem, Projections,
    hemisphere_directions, residual,
};
use luz_blob::Blob;
use std::time::Instant;

use luz_io::cpu_seconds;

fn timed(what: &str, pairs: u64, f: impl FnOnce()) {
    let (t, c) = (Instant::now(), cpu_seconds());
    f();
    let wall = t.elapsed().as_secs_f64();
    match (c, cpu_seconds()) {
        (Some(c0), Some(c1)) => {
            let cpu = c1 - c0;
            println!(
                "{what:<28} wall {wall:7.3} s  cpu {cpu:7.3} s  ({:.2} x wall)  {:.1} M pairs/s per cpu-second",
                cpu / wall,
                pairs as f64 / cpu.max(1e-9) / 1e6
            );
        }
        _ => println!("{what:<28} wall {wall:7.3} s"),
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let shape = args.get(1).map_or("ball", String::as_str);
    let d: usize = args.get(2).map_or(Ok(41), |s| s.parse())?;
    let views: usize = args.get(3).map_or(Ok(100), |s| s.parse())?;
    let margin = 3usize;
    let n = d + 2 * margin;
    let centre = DVec3::splat((n as f64 - 1.0) / 2.0);
    let solid: Box<dyn Solid> = match shape {
        "torus" => Box::new(Torus::new(centre, d as f64 / 3.0, d as f64 / 6.0)?),
        _ => Box::new(Ball::new(centre, d as f64 / 2.0)?),
    };
    let side = n + 8;
    let beam = ParallelBeam::new(hemisphere_directions(views)?, side, side, 1.0, centre)?;
    let rays = beam.ray_count() as u64;
    let mut data = None;
    timed("exact projections (per ray)", rays, || {
        data = Some(Projections::of_solid(beam, solid.as_ref()))
    });
    let data = data.ok_or("no projections")?;
    let blob = Blob::new(2, 13.3633, 2.40)?;
    // the grid of `luz art`: the volume and one blob radius around it
    let grid = BccGrid::covering(
        DVec3::splat(-blob.a()),
        DVec3::splat(n as f64 - 1.0 + blob.a()),
        std::f64::consts::FRAC_1_SQRT_2,
    )?;
    let system = ProjectionSystem::new(data, grid, blob)?;
    if args.get(4).map(String::as_str) == Some("art") {
        let schedule = system.schedule(Order::Spread);
        let mut c = vec![0.0; system.unknowns()];
        timed("ART sweep (row action)", 0, || {
            system.art_sweep(&schedule, 0.5, &mut c)
        });
        let sum: f64 = c.iter().sum();
        println!("  coefficient sum after one ART sweep: {sum:.9e}");
        return Ok(());
    }
    let pairs = system.pair_count();
    println!(
        "{shape} D = {d}, {views} views of {side}²: {} rays, {} blobs, {pairs} ray–blob pairs ({:.0} per ray), {} threads",
        system.measurements().len(),
        system.unknowns(),
        pairs as f64 / system.measurements().len() as f64,
        rayon::current_num_threads()
    );
    // The bound, measured here under the same conditions: the footprint lookup and the
    // multiply-add alone, for as many pairs, on one thread (printed per core).
    let fp = system.footprint().in_pixels(1.0);
    let r2 = (fp.radius() * fp.radius()) as f32;
    let m = 4096usize;
    let d2: Vec<f32> = (0..m)
        .map(|i| ((i * 2654435761) % m) as f32 / m as f32 * r2)
        .collect();
    let coef: Vec<f32> = (0..m).map(|i| 0.5 + (i % 7) as f32 * 0.01).collect();
    let mut sink = 0.0f32;
    timed("bound: lookup + FMA, 1 thread", pairs, || {
        for _ in 0..pairs as usize / m {
            let mut s = 0.0f32;
            for (&d, &cj) in std::hint::black_box(&d2).iter().zip(&coef) {
                s += fp.weight(d) * cj;
            }
            sink += s;
        }
    });
    std::hint::black_box(sink);
    let schedule = system.schedule(Order::Spread);
    // How well the ART strip schedule can keep two threads busy: each block costs its
    // rays' row sums (proportional to their pairs), blocks of a phase are handed to the
    // first free of two threads, phases run one after the other.
    let cost = system.project(&vec![1.0; system.unknowns()]);
    let (mut total, mut span) = (0.0, 0.0);
    for phase in &schedule {
        let mut loads: Vec<f64> = phase
            .iter()
            .map(|b| b.iter().map(|&i| cost[i as usize]).sum())
            .collect();
        loads.sort_by(|a, b| b.total_cmp(a));
        let mut threads = [0.0f64; 2];
        for l in loads {
            total += l;
            let t = if threads[0] <= threads[1] { 0 } else { 1 };
            threads[t] += l;
        }
        span += threads[0].max(threads[1]);
    }
    println!(
        "ART strip schedule on 2 threads: {:.0} % busy at best ({} phases)",
        100.0 * total / (2.0 * span),
        schedule.len()
    );
    let mut c = vec![0.0; system.unknowns()];
    timed("ART sweep (row action)", pairs, || {
        system.art_sweep(&schedule, 0.5, &mut c)
    });
    let mut r = 0.0;
    timed("residual (forward splat)", pairs, || {
        r = residual(&system, &c)
    });
    println!("  residual after one ART sweep: {r:.5}");
    let blocks = system.view_blocks(Order::Spread, 1);
    let mut c2 = vec![0.0; system.unknowns()];
    timed("SART sweep (1 view/block)", 2 * pairs, || {
        system.block_sweep(&blocks, 1.0, &mut c2)
    });
    println!(
        "  residual after one SART sweep: {:.5}",
        residual(&system, &c2)
    );
    Ok(())
}
