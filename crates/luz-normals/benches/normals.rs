//! Normal estimators on tori: face average, Sobel (trilinear, Catmull–Rom tricubic) and
//! GMAN (thesis blob). `D = 401` is the thesis's timing case (theory §4).

use criterion::{Criterion, criterion_group, criterion_main};
use luz_normals::{FaceAverage, Field, Gman, NormalEstimator, Sobel, Source};
use luz_surface::{Connectivity, PhantomGrid, Torus, track, voxelize};
use std::hint::black_box;

fn estimators(c: &mut Criterion) {
    for d in [101usize, 401] {
        let torus = Torus::of_size(d).expect("torus");
        let grid = PhantomGrid::for_size(d, 1).expect("grid");
        let volume = voxelize(&torus, &grid).expect("voxelize");
        let mesh = track(&volume, Connectivity::Six).expect("track");
        let source = Source::binary(&volume);
        let methods: Vec<Box<dyn NormalEstimator>> = vec![
            Box::new(FaceAverage),
            Box::new(Sobel::trilinear()),
            Box::new(Sobel::tricubic()),
            Box::new(Gman::thesis().expect("gman")),
        ];
        let mut group = c.benchmark_group(format!("torus_{d}"));
        group.sample_size(10);
        for m in &methods {
            group.bench_function(m.name(), |b| {
                b.iter(|| black_box(m.estimate(&source, &mesh).expect("estimate")))
            });
        }
        group.finish();
    }
}

/// The vertex kernel's two paths on the same 0/1 data: segment tables (binary field) and
/// odd pairs (the same values as a gray field).
fn kernel_paths(c: &mut Criterion) {
    for d in [101, 201] {
        kernel_paths_at(c, d);
    }
}

fn kernel_paths_at(c: &mut Criterion, d: usize) {
    let torus = Torus::of_size(d).expect("torus");
    let grid = PhantomGrid::for_size(d, 1).expect("grid");
    let volume = voxelize(&torus, &grid).expect("voxelize");
    let mesh = track(&volume, Connectivity::Six).expect("track");
    let ones: Vec<f32> = volume
        .as_slice()
        .iter()
        .map(|&b| f32::from(u8::from(b)))
        .collect();
    let binary = Field::Binary(volume.as_slice());
    let gray = Field::Gray {
        data: &ones,
        lo: 0.0,
        scale: 1.0,
    };
    println!("torus D = {d}: {} vertices", mesh.vertices.len());
    let mut group = c.benchmark_group(format!("kernel_paths_torus_{d}"));
    group.sample_size(10);
    for (name, kernel) in [
        ("gman", Gman::thesis().expect("gman").kernel().clone()),
        ("sobel-tricubic", Sobel::tricubic().kernel().clone()),
    ] {
        for (path, field) in [("tables", binary), ("pairs", gray)] {
            group.bench_function(format!("{name}/{path}"), |b| {
                b.iter(|| {
                    black_box(
                        kernel
                            .gradients(field, volume.dims(), &mesh)
                            .expect("gradients"),
                    )
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, estimators, kernel_paths);
criterion_main!(benches);
