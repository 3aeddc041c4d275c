//! Times each stage of the pattern job as `luz pattern --aperture circle --size N --pad 2
//! --colour rgb3 --form log-squared:1000 --layout corner --out FILE.png` runs it: aperture →
//! FFT → first dark ring and energy → display form → thesis composite → layout → file.
//!
//! Run: `cargo run --release -p luz-fraunhofer --example job_stages -- 1024 out.png [ROUNDS]`
//!
//! Prints one line per round; the first round is what a fresh process pays (page faults
//! of every new buffer included), later rounds reuse freed memory.

use luz_fraunhofer::{Aperture, FarField, Form, Layout, Normalisation, thesis_composite};
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let n: usize = args.next().map_or(Ok(1024), |s| s.parse())?;
    let out = args.next().unwrap_or_else(|| "pattern.png".into());
    let rounds: usize = args.next().map_or(Ok(1), |s| s.parse())?;
    for round in 0..rounds {
        let mut stages = Vec::new();
        let mut lap = {
            let mut t = Instant::now();
            move |name: &'static str, stages: &mut Vec<(&'static str, f64)>| {
                stages.push((name, t.elapsed().as_secs_f64()));
                t = Instant::now();
            }
        };
        let far = FarField::new(n, n, 2)?;
        let a = Aperture::circle(n, n as f64 / 8.0, 1e-6, 4)?;
        lap("aperture", &mut stages);
        let p = far.intensity(&a)?;
        lap("fft", &mut stages);
        let ring = p.first_dark_ring();
        let ratio = p.total() / a.energy();
        lap("ring_energy", &mut stages);
        let d = p.display(Form::LogSquared { weight: 1000.0 }, Normalisation::Peak)?;
        lap("display", &mut stages);
        let rgb = thesis_composite(&d);
        lap("composite", &mut stages);
        let rgb = rgb.to_layout(Layout::Corner);
        lap("layout", &mut stages);
        rgb.write(std::path::Path::new(&out))?;
        lap("file", &mut stages);
        let total: f64 = stages.iter().map(|s| s.1).sum();
        let line: Vec<String> = stages.iter().map(|(k, v)| format!("{k}={v:.4}")).collect();
        println!(
            "n={n} round={round} {} total={total:.4} ring_bins={ring:?} energy_ratio={ratio:.6}",
            line.join(" ")
        );
    }
    Ok(())
}
