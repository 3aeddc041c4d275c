//! Compare vertex-normal estimators on a voxelised torus against its analytic normals
//! (theory §4, eq 3.5): face averaging, Sobel (trilinear and tricubic) and GMAN, from the
//! binary volume and from the partial-volume gray levels a scanner would give.
//!
//! ```sh
//! cargo run --release --example compare_estimators -- [D]
//! ```

use luz::normals::{ErrorStats, FaceAverage, Gman, NormalEstimator, Sobel, Source};
use luz::surface::{Connectivity, PhantomGrid, Torus, track, voxelize, voxelize_fraction};
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let d: usize = std::env::args().nth(1).map_or(Ok(101), |s| s.parse())?;
    run(d)?;
    Ok(())
}

/// One row of the table: method name, whether the source was the gray volume, rms.
type Row = (String, bool, f64);

/// Prints the comparison table for the torus of size `d` and returns its rows.
fn run(d: usize) -> Result<Vec<Row>, Box<dyn std::error::Error>> {
    // A torus of size D fits a D³ grid: R = D/3, r = D/6 (luz-surface's convention).
    let torus = Torus::of_size(d)?;
    let grid = PhantomGrid::for_size(d, 2)?;
    let binary = voxelize(&torus, &grid)?;
    let gray = voxelize_fraction(&torus, &grid, 8)?;
    let mesh = track(&binary, Connectivity::Six)?;
    println!(
        "torus D = {d}: {} vertices, Euler characteristic {}",
        mesh.vertices.len(),
        mesh.euler()
    );

    let estimators: Vec<Box<dyn NormalEstimator>> = vec![
        Box::new(FaceAverage),
        Box::new(Sobel::trilinear()),
        Box::new(Sobel::tricubic()),
        Box::new(Gman::thesis()?),
    ];
    println!(
        "{:<34} {:>6} {:>12} {:>9} {:>9} {:>9}",
        "method", "source", "rms", "mean°", "p95°", "ms"
    );
    let mut rows = Vec::new();
    for source in [Source::binary(&binary), Source::with_gray(&binary, &gray)?] {
        for e in &estimators {
            let t = Instant::now();
            let n = e.estimate(&source, &mesh)?;
            let secs = t.elapsed().as_secs_f64();
            let s = ErrorStats::against_shape(&n.normals, &mesh, &torus)?;
            println!(
                "{:<34} {:>6} {:>12.4e} {:>9.3} {:>9.3} {:>9.1}",
                e.name(),
                if source.is_gray() { "gray" } else { "binary" },
                s.rms,
                s.mean_deg,
                s.p95_deg,
                secs * 1e3
            );
            rows.push((e.name(), source.is_gray(), s.rms));
        }
    }
    Ok(rows)
}

/// CI runs this example at a small size (`cargo test --example compare_estimators`): GMAN
/// beats face averaging, and every method does better from the gray levels.
#[test]
fn gman_beats_face_average_and_gray_beats_binary() {
    let rows = run(41).unwrap();
    let rms = |i: usize| rows[i].2;
    let n = rows.len() / 2;
    assert!(rms(3) < rms(0), "{rows:?}");
    for i in 1..n {
        assert!(rms(n + i) < rms(i), "{rows:?}");
    }
}
