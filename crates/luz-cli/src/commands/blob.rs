//! `luz blob`: Kaiser–Bessel blob parameters from the lattice relations, and blob values,
//! radial derivatives, Fourier and X-ray transforms at given points (docs/theory.md §2).

use luz_blob::{Blob, Grid, Lattice, params};
use serde_json::json;

/// Subcommands of `luz blob`.
#[derive(clap::Subcommand)]
pub enum Command {
    /// α from a (or a from α) so the first zero of b̂ sits on the nearest reciprocal
    /// lattice point (docs/theory.md §2, eqs 3.4 and 3.7).
    #[command(allow_negative_numbers = true)]
    Params(ParamsArgs),
    /// Blob value and radial derivative at radii, Fourier transform at frequencies, X-ray
    /// transform at line distances.
    #[command(allow_negative_numbers = true)]
    Eval(EvalArgs),
}

/// Arguments of `luz blob params`.
#[derive(clap::Args)]
#[command(group(clap::ArgGroup::new("given").required(true).args(["a", "alpha"])))]
pub struct ParamsArgs {
    /// Lattice of blob centres: cubic, bcc or fcc.
    #[arg(long, default_value = "cubic")]
    pub grid: Grid,
    /// Lattice spacing (Δγ for cubic, Δβ for bcc).
    #[arg(long, default_value_t = 1.0, value_parser = crate::input::positive)]
    pub spacing: f64,
    /// Blob radius a (α is computed).
    #[arg(long, value_parser = crate::input::positive)]
    pub a: Option<f64>,
    /// Blob taper α (a is computed).
    #[arg(long, value_parser = crate::input::positive)]
    pub alpha: Option<f64>,
    /// Blob order m (0..=8).
    #[arg(long, default_value_t = 2)]
    pub m: u32,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `luz blob eval`.
#[derive(clap::Args)]
pub struct EvalArgs {
    /// Blob order m (0..=8).
    #[arg(long, default_value_t = 2)]
    pub m: u32,
    /// Blob taper α.
    #[arg(long, value_parser = crate::input::positive)]
    pub alpha: f64,
    /// Blob radius a.
    #[arg(long, value_parser = crate::input::positive)]
    pub a: f64,
    /// Radii at which to evaluate b and ∂b/∂r (comma-separated).
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true, value_parser = crate::input::non_negative)]
    pub r: Vec<f64>,
    /// Spatial frequencies at which to evaluate b̂ (comma-separated).
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true, value_parser = crate::input::non_negative)]
    pub freq: Vec<f64>,
    /// Line distances at which to evaluate the X-ray transform (comma-separated).
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true, value_parser = crate::input::non_negative)]
    pub s: Vec<f64>,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Runs `luz blob`.
pub fn run(command: Command) -> anyhow::Result<()> {
    let mut st = crate::stages::Stages::start();
    match command {
        Command::Params(a) => {
            let mut out = params_json(&a)?;
            st.lap("compute");
            if a.json {
                st.add_to(&mut out);
                println!("{}", serde_json::to_string_pretty(&out)?);
            } else {
                println!(
                    "grid {} spacing {} m {}: a = {}, alpha = {} (first zero of J_(m+3/2) = {})",
                    out["grid"].as_str().unwrap_or_default(),
                    out["spacing"],
                    out["m"],
                    out["a"],
                    out["alpha"],
                    out["first_zero"]
                );
                println!("computed {}", st.text());
            }
        }
        Command::Eval(a) => {
            let mut out = eval_json(&a)?;
            st.lap("compute");
            if a.json {
                st.add_to(&mut out);
                println!("{}", serde_json::to_string_pretty(&out)?);
            } else {
                print_eval_text(&a, &out);
                println!("computed {}", st.text());
            }
        }
    }
    Ok(())
}

/// The `params` result as JSON: grid, m, a, alpha, spacing, first_zero.
fn params_json(args: &ParamsArgs) -> anyhow::Result<serde_json::Value> {
    let lattice = Lattice::new(args.grid, args.spacing)?;
    let (a, alpha) = match (args.a, args.alpha) {
        (Some(a), None) => (a, lattice.alpha_for(a, args.m)?),
        (None, Some(alpha)) => (lattice.a_for(alpha, args.m)?, alpha),
        _ => anyhow::bail!("give exactly one of --a and --alpha"),
    };
    Ok(json!({
        "grid": args.grid.name(),
        "m": args.m,
        "a": a,
        "alpha": alpha,
        "spacing": args.spacing,
        "first_zero": params::first_zero(args.m),
    }))
}

/// The `eval` result as JSON: value, derivative (at --r), fourier (at --freq), xray (at --s).
fn eval_json(args: &EvalArgs) -> anyhow::Result<serde_json::Value> {
    let blob = Blob::new(args.m, args.alpha, args.a)?;
    let map =
        |xs: &[f64], f: &dyn Fn(f64) -> f64| -> Vec<f64> { xs.iter().map(|&x| f(x)).collect() };
    Ok(json!({
        "value": map(&args.r, &|r| blob.value(r)),
        "derivative": map(&args.r, &|r| blob.derivative(r.abs())),
        "fourier": map(&args.freq, &|f| blob.fourier(f)),
        "xray": map(&args.s, &|s| blob.xray(s)),
    }))
}

fn print_eval_text(args: &EvalArgs, out: &serde_json::Value) {
    println!(
        "blob m = {}, alpha = {}, a = {}",
        args.m, args.alpha, args.a
    );
    let col = |name: &str, i: usize| out[name][i].as_f64().unwrap_or(f64::NAN);
    for (i, r) in args.r.iter().enumerate() {
        println!(
            "r = {r:<12} b = {:<24e} db/dr = {:e}",
            col("value", i),
            col("derivative", i)
        );
    }
    for (i, f) in args.freq.iter().enumerate() {
        println!("R = {f:<12} b^ = {:e}", col("fourier", i));
    }
    for (i, s) in args.s.iter().enumerate() {
        println!("s = {s:<12} p = {:e}", col("xray", i));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params_args(grid: Grid, spacing: f64, a: Option<f64>, alpha: Option<f64>) -> ParamsArgs {
        ParamsArgs {
            grid,
            spacing,
            a,
            alpha,
            m: 2,
            json: true,
        }
    }

    #[test]
    fn params_reproduce_thesis_values() {
        let v = params_json(&params_args(Grid::Cubic, 1.0, Some(4.9416), None)).unwrap();
        assert!((v["alpha"].as_f64().unwrap() - 30.25).abs() < 0.01);
        assert_eq!(v["grid"], "cubic");
        let v = params_json(&params_args(Grid::Bcc, 1.0 / 2f64.sqrt(), Some(2.40), None)).unwrap();
        assert!((v["alpha"].as_f64().unwrap() - 13.363).abs() < 0.01);
        let v = params_json(&params_args(
            Grid::Bcc,
            1.0 / 2f64.sqrt(),
            None,
            Some(13.3633),
        ))
        .unwrap();
        assert!((v["a"].as_f64().unwrap() - 2.40).abs() < 1e-3);
        assert!((v["first_zero"].as_f64().unwrap() - 6.987932).abs() < 1e-6);
        assert!(params_json(&params_args(Grid::Cubic, 1.0, Some(0.5), None)).is_err());
    }

    #[test]
    fn eval_returns_one_entry_per_point() {
        let args = EvalArgs {
            m: 2,
            alpha: 13.3633,
            a: 2.40,
            r: vec![0.0, 1.0, 3.0],
            freq: vec![0.0, 0.5],
            s: vec![0.0],
            json: true,
        };
        let v = eval_json(&args).unwrap();
        assert_eq!(v["value"].as_array().unwrap().len(), 3);
        assert_eq!(v["value"][0], 1.0);
        assert_eq!(v["value"][2], 0.0);
        assert!(v["derivative"][1].as_f64().unwrap() < 0.0);
        assert_eq!(v["fourier"].as_array().unwrap().len(), 2);
        assert!(v["xray"][0].as_f64().unwrap() > 0.0);
        let bad = EvalArgs { m: 12, ..args };
        assert!(eval_json(&bad).is_err());
    }
}
