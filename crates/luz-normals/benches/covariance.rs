//! Covariance normals: integral invariant (r = 3, 5, 7) and the blob-weighted window on the
//! D = 421 ball and the D = 401 torus (surface tracking excluded), plus the kernels alone.
//!
//! `cargo bench -p luz-normals --bench covariance` (set `LUZ_BENCH_QUICK=1` for D = 101).

use criterion::{Criterion, criterion_group, criterion_main};
use glam::DVec3;
use luz_normals::covariance::{CovarianceBlob, IntegralInvariant, RowRuns, Sym3, VERTEX_PHASE};
use luz_normals::{NormalEstimator, Source};
use luz_surface::{
    AnalyticShape, Ball, BinaryVolume, Connectivity, PhantomGrid, QuadMesh, Torus, track, voxelize,
};
use std::hint::black_box;
use std::time::Duration;

fn phantom(shape: &dyn AnalyticShape, d: usize) -> (BinaryVolume, QuadMesh) {
    let volume = voxelize(shape, &PhantomGrid::for_size(d, 2).expect("grid")).expect("phantom");
    let mesh = track(&volume, Connectivity::Six).expect("tracked surface");
    (volume, mesh)
}

fn estimators(c: &mut Criterion) {
    let quick = std::env::var_os("LUZ_BENCH_QUICK").is_some();
    let (db, dt) = if quick { (101, 101) } else { (421, 401) };
    let cases: Vec<(String, Box<dyn AnalyticShape>, usize)> = vec![
        (
            format!("ball{db}"),
            Box::new(Ball::of_size(db).expect("ball")),
            db,
        ),
        (
            format!("torus{dt}"),
            Box::new(Torus::of_size(dt).expect("torus")),
            dt,
        ),
    ];
    for (label, shape, d) in cases {
        let (volume, mesh) = phantom(shape.as_ref(), d);
        let source = Source::binary(&volume);
        let mut group = c.benchmark_group(format!("covariance/{label}"));
        group
            .sample_size(10)
            .warm_up_time(Duration::from_secs(1))
            .measurement_time(Duration::from_secs(8));
        let list: Vec<(String, Box<dyn NormalEstimator>)> = vec![
            ("ii_r3".into(), Box::new(IntegralInvariant { radius: 3.0 })),
            ("ii_r5".into(), Box::new(IntegralInvariant { radius: 5.0 })),
            ("ii_r7".into(), Box::new(IntegralInvariant { radius: 7.0 })),
            ("blob_a5".into(), Box::new(CovarianceBlob::default())),
        ];
        for (name, est) in list {
            group.bench_function(name, |b| {
                b.iter(|| black_box(est.estimate(&source, &mesh).expect("normals")))
            });
        }
        group.bench_function("row_runs", |b| b.iter(|| black_box(RowRuns::new(&volume))));
        let runs = RowRuns::new(&volume);
        let kernel = IntegralInvariant::default()
            .kernel(VERTEX_PHASE)
            .expect("kernel");
        group.bench_function("moments_r5_serial", |b| {
            b.iter(|| {
                mesh.corners
                    .iter()
                    .map(|k| {
                        runs.moments(&kernel, [k[0] as i64, k[1] as i64, k[2] as i64])
                            .m0
                    })
                    .sum::<f64>()
            })
        });
        group.finish();
    }
}

fn eigen(c: &mut Criterion) {
    // A typical integral-invariant scatter matrix (thin across the normal).
    let m: Vec<Sym3> = (0..1024)
        .map(|i| {
            let t = i as f64 * 0.01;
            let n = DVec3::new(t.cos(), t.sin(), 0.3).normalize();
            let (xx, yy, zz) = (
                2.0 - 1.4 * n.x * n.x,
                2.0 - 1.4 * n.y * n.y,
                2.0 - 1.4 * n.z * n.z,
            );
            Sym3::new(
                xx,
                -1.4 * n.x * n.y,
                -1.4 * n.x * n.z,
                yy,
                -1.4 * n.y * n.z,
                zz,
            )
        })
        .collect();
    c.bench_function("covariance/smallest_eigen_x1024", |b| {
        b.iter(|| {
            m.iter()
                .map(|a| black_box(a).smallest_eigen(DVec3::Z).vector.x)
                .sum::<f64>()
        })
    });
}

criterion_group!(benches, estimators, eigen);
criterion_main!(benches);
