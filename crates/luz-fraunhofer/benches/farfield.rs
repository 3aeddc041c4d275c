//! Benchmarks of the pattern job's stages at N = 1024 and 2048 with pad 2, and of the
//! near-field propagators.

use criterion::{Criterion, criterion_group, criterion_main};
use luz_fraunhofer::{
    Aperture, FarField, Form, NearField, Normalisation, PropagationMethod, thesis_composite,
};
use std::hint::black_box;

fn stages(c: &mut Criterion) {
    let mut g = c.benchmark_group("pattern");
    g.sample_size(10);
    for n in [1024usize, 2048] {
        let a = Aperture::circle(n, n as f64 / 8.0, 1e-6, 4).expect("valid circle");
        let far = FarField::new(n, n, 2).expect("valid plan");
        g.bench_function(format!("aperture_circle_{n}"), |b| {
            b.iter(|| Aperture::circle(black_box(n), n as f64 / 8.0, 1e-6, 4))
        });
        g.bench_function(format!("fft_intensity_{n}_pad2"), |b| {
            b.iter(|| far.intensity(black_box(&a)))
        });
        let p = far.intensity(&a).expect("planned size");
        g.bench_function(format!("thesis_composite_{n}_pad2"), |b| {
            b.iter(|| thesis_composite(black_box(&p)))
        });
        let rgb = thesis_composite(&p);
        g.bench_function(format!("log_display_{n}_pad2"), |b| {
            b.iter(|| {
                let mut x = rgb.clone();
                x.display(Form::LogSquared { weight: 1000.0 }, Normalisation::Peak)
            })
        });
        g.bench_function(format!("first_dark_ring_{n}_pad2"), |b| {
            b.iter(|| black_box(&p).first_dark_ring())
        });
    }
    g.finish();
}

/// Near field of a 512² circle padded by 2 (1024² complex FFTs): one propagation by each
/// method, against the far field of the same aperture.
fn near(c: &mut Criterion) {
    let mut g = c.benchmark_group("nearfield");
    g.sample_size(10);
    let n = 512;
    let a = Aperture::circle(n, n as f64 / 4.0, 1e-6, 4).expect("valid circle");
    let plan = NearField::new(n, n, 2).expect("valid plan");
    let far = FarField::new(n, n, 2).expect("valid plan");
    let zc = plan.critical_distance(1e-6, 0.5e-6).expect("valid");
    g.bench_function("farfield_512_pad2", |b| {
        b.iter(|| far.intensity(black_box(&a)))
    });
    g.bench_function("angular_spectrum_512_pad2", |b| {
        b.iter(|| {
            plan.propagate_with(
                black_box(&a),
                0.5e-6,
                0.5 * zc,
                PropagationMethod::AngularSpectrum,
            )
        })
    });
    g.bench_function("fresnel_impulse_512_pad2", |b| {
        b.iter(|| {
            plan.propagate_with(
                black_box(&a),
                0.5e-6,
                2.0 * zc,
                PropagationMethod::FresnelImpulse,
            )
        })
    });
    g.finish();
}

criterion_group!(benches, stages, near);
criterion_main!(benches);
