//! `luz polar`: Fresnel matrices of an interface and Mueller chains applied to a Stokes
//! vector (conventions: docs/polarization.md).

use std::f64::consts::FRAC_PI_4;

use anyhow::{Context, bail};
use luz_polar::{Complex64, Mueller, Stokes, fresnel};

/// Subcommands of `luz polar`.
#[derive(clap::Subcommand)]
pub enum Command {
    /// Fresnel reflection and transmission of an interface: Mueller matrices, amplitudes,
    /// reflectances and transmittances.
    Fresnel(FresnelArgs),
    /// Apply a chain of optical elements (left to right) to a Stokes vector.
    Apply(ApplyArgs),
}

/// Arguments of `luz polar fresnel`.
#[derive(clap::Args)]
pub struct FresnelArgs {
    /// Relative index n_inside/n_outside as N or N+Ki (e.g. 1.5, 0.18+3.42i). K >= 0 is
    /// absorption; it is the +i*kappa of luz's exp(i(kz - wt)) convention (Mitsuba 3 and
    /// refractiveindex.info tables use the same sign).
    #[arg(long, allow_hyphen_values = true)]
    pub eta: String,
    /// Cosine of the angle of incidence (negative: light arrives from inside).
    #[arg(long, allow_hyphen_values = true, conflicts_with = "angle", value_parser = crate::input::finite)]
    pub cos_theta: Option<f64>,
    /// Angle of incidence in degrees (0 = normal incidence; above 90 = from inside).
    #[arg(long, allow_hyphen_values = true, value_parser = crate::input::finite)]
    pub angle: Option<f64>,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `luz polar apply`.
#[derive(clap::Args)]
pub struct ApplyArgs {
    /// Input Stokes vector s0,s1,s2,s3.
    #[arg(long, allow_hyphen_values = true, default_value = "1,0,0,0")]
    pub stokes: String,
    /// Elements, applied left to right; angles in degrees from the frame's x axis:
    /// linear-polarizer:A, quarter-wave:A, half-wave:A, retarder:A:PHASE_DEG,
    /// rotator:A (frame rotation), diattenuator:TX:TY, attenuator:S, depolarizer:S.
    pub elements: Vec<String>,
    /// Accept a non-physical input Stokes vector (s0 < 0 or a degree of polarization > 1).
    #[arg(long)]
    pub allow_unphysical: bool,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Runs `luz polar`.
pub fn run(command: Command) -> anyhow::Result<()> {
    match command {
        Command::Fresnel(a) => run_fresnel(a),
        Command::Apply(a) => run_apply(a),
    }
}

/// Degrees to radians, exact for multiples of 45° (so 90° polarizers cross exactly).
fn radians(deg: f64) -> f64 {
    deg / 45.0 * FRAC_PI_4
}

/// Parses "N", "N+Ki", "N-Ki" (also with j); refuses negative K.
fn parse_eta(text: &str) -> anyhow::Result<Complex64> {
    let t: String = text.chars().filter(|c| !c.is_whitespace()).collect();
    let body = t.strip_suffix(['i', 'j']);
    let eta = match body {
        None => Complex64::new(
            t.parse()
                .with_context(|| format!("--eta {text:?}: not a number"))?,
            0.0,
        ),
        Some(b) => {
            let bytes = b.as_bytes();
            let split = (1..bytes.len())
                .rev()
                .find(|&i| {
                    (bytes[i] == b'+' || bytes[i] == b'-') && !matches!(bytes[i - 1], b'e' | b'E')
                })
                .with_context(|| format!("--eta {text:?}: expected N+Ki"))?;
            let re: f64 = b[..split]
                .parse()
                .with_context(|| format!("--eta {text:?}: bad real part"))?;
            let im_text = &b[split..];
            let im: f64 = if im_text == "+" || im_text == "-" {
                format!("{im_text}1").parse()?
            } else {
                im_text
                    .parse()
                    .with_context(|| format!("--eta {text:?}: bad imaginary part"))?
            };
            Complex64::new(re, im)
        }
    };
    if !(eta.re.is_finite() && eta.im.is_finite() && eta.re > 0.0 && eta.norm() <= 1e3) {
        bail!(
            "--eta {text:?}: the index must have a finite real part > 0 and |n| <= 1000 \
             (real materials stay below 100; larger values overflow the Fresnel formulas)"
        );
    }
    if eta.im < 0.0 {
        bail!(
            "--eta {text:?}: K = {} < 0; K is absorption and must be >= 0",
            eta.im
        );
    }
    Ok(eta)
}

fn rows_json(m: &Mueller) -> serde_json::Value {
    serde_json::json!(m.rows().iter().map(|r| r.to_vec()).collect::<Vec<_>>())
}

fn run_fresnel(a: FresnelArgs) -> anyhow::Result<()> {
    let eta = parse_eta(&a.eta)?;
    let cos = match (a.cos_theta, a.angle) {
        (Some(c), None) => c,
        (None, Some(deg)) => radians(deg).cos(),
        _ => bail!("give exactly one of --cos-theta C or --angle DEG"),
    };
    let f = fresnel(cos, eta)?;
    let refl = f.reflection();
    let trans = f.transmission();
    if a.json {
        let v = serde_json::json!({
            "eta": [eta.re, eta.im],
            "cos_theta": cos,
            "reflection": rows_json(&refl),
            "transmission": rows_json(&trans),
            "r_s": [f.r_s.re, f.r_s.im],
            "r_p": [f.r_p.re, f.r_p.im],
            "t_s": [f.t_s.re, f.t_s.im],
            "t_p": [f.t_p.re, f.t_p.im],
            "R_s": f.reflectance_s,
            "R_p": f.reflectance_p,
            "T_s": f.transmittance_s,
            "T_p": f.transmittance_p,
            "phase_difference_deg": f.reflection_phase_difference().to_degrees(),
            "total_internal_reflection": f.total_internal_reflection,
            "from_inside": f.from_inside,
        });
        println!("{}", serde_json::to_string_pretty(&v)?);
        return Ok(());
    }
    println!("eta = {}{:+}i, cos theta_i = {cos}", eta.re, eta.im);
    println!(
        "r_s = {:.6}{:+.6}i   r_p = {:.6}{:+.6}i",
        f.r_s.re, f.r_s.im, f.r_p.re, f.r_p.im
    );
    println!(
        "R_s = {:.6}  R_p = {:.6}  T_s = {:.6}  T_p = {:.6}  (phase s-p {:.3} deg{})",
        f.reflectance_s,
        f.reflectance_p,
        f.transmittance_s,
        f.transmittance_p,
        f.reflection_phase_difference().to_degrees(),
        if f.total_internal_reflection {
            ", total internal reflection"
        } else {
            ""
        }
    );
    for (name, m) in [("reflection", refl), ("transmission", trans)] {
        println!("{name} (s/p frames):");
        for r in m.rows() {
            println!(
                "  {:>10.6} {:>10.6} {:>10.6} {:>10.6}",
                r[0], r[1], r[2], r[3]
            );
        }
    }
    Ok(())
}

fn parse_numbers(text: &str, what: &str) -> anyhow::Result<Vec<f64>> {
    text.split([',', ':'])
        .map(|p| match p.trim().parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            Ok(v) => bail!("{what} {text:?}: {v} is not a finite number"),
            Err(_) => bail!("{what} {text:?}: {p:?} is not a number"),
        })
        .collect()
}

/// A gain of a physical element: in [0, 1] (an element cannot add light).
fn gain(text: &str, name: &str, v: f64) -> anyhow::Result<f64> {
    if !(0.0..=1.0).contains(&v) {
        bail!(
            "element {text:?}: the {name} {v} must lie in [0, 1] (a passive element cannot add light or make it negative)"
        );
    }
    Ok(v)
}

/// One element of `luz polar apply`.
fn parse_element(text: &str) -> anyhow::Result<Mueller> {
    let (name, rest) = text.split_once(':').unwrap_or((text, ""));
    let args = if rest.is_empty() {
        Vec::new()
    } else {
        parse_numbers(rest, "element").with_context(|| format!("element {text:?}"))?
    };
    let need = |n: usize| -> anyhow::Result<()> {
        if args.len() != n {
            bail!(
                "element {text:?}: {name} takes {n} value(s), got {}",
                args.len()
            );
        }
        Ok(())
    };
    Ok(match name {
        "linear-polarizer" | "polarizer" => {
            need(1)?;
            Mueller::linear_polarizer(radians(args[0]))
        }
        "quarter-wave" => {
            need(1)?;
            Mueller::quarter_wave(radians(args[0]))
        }
        "half-wave" => {
            need(1)?;
            Mueller::half_wave(radians(args[0]))
        }
        "retarder" => {
            need(2)?;
            Mueller::linear_retarder(radians(args[0]), radians(args[1]))
        }
        "rotator" => {
            need(1)?;
            Mueller::rotator(radians(args[0]))
        }
        "diattenuator" => {
            need(2)?;
            Mueller::diattenuator(
                gain(text, "x transmittance", args[0])?,
                gain(text, "y transmittance", args[1])?,
            )?
        }
        "attenuator" => {
            need(1)?;
            Mueller::attenuator(gain(text, "transmittance", args[0])?)
        }
        "depolarizer" => {
            need(1)?;
            Mueller::depolarizer(gain(text, "transmittance", args[0])?)
        }
        _ => bail!(
            "unknown element {name:?}; expected linear-polarizer, quarter-wave, half-wave, \
             retarder, rotator, diattenuator, attenuator or depolarizer"
        ),
    })
}

fn run_apply(a: ApplyArgs) -> anyhow::Result<()> {
    let v = parse_numbers(&a.stokes, "--stokes")?;
    if v.len() != 4 {
        bail!("--stokes {:?}: expected four numbers s0,s1,s2,s3", a.stokes);
    }
    let s_in = Stokes::new(v[0], v[1], v[2], v[3]);
    if !a.allow_unphysical && !s_in.is_physical(luz_polar::PHYSICAL_TOLERANCE) {
        bail!(
            "--stokes {:?}: not a physical Stokes vector (needs s0 >= 0 and s0 >= √(s1² + s2² + s3²)); \
             pass --allow-unphysical to apply the chain anyway",
            a.stokes
        );
    }
    let mut chain = Mueller::IDENTITY;
    for e in &a.elements {
        chain = parse_element(e)? * chain;
    }
    let s = chain * s_in;
    if a.json {
        let out = serde_json::json!({
            "stokes": s.to_array(),
            "dop": s.dop(),
            "dolp": s.dolp(),
            "docp": s.docp(),
            "aolp_deg": s.aolp().to_degrees(),
            "ellipticity_deg": s.ellipticity().to_degrees(),
            "physical": s.is_physical(luz_polar::PHYSICAL_TOLERANCE),
            "mueller": rows_json(&chain),
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    println!("stokes = [{}, {}, {}, {}]", s.s0, s.s1, s.s2, s.s3);
    println!(
        "dop = {:.6}  dolp = {:.6}  docp = {:.6}  aolp = {:.3} deg  ellipticity = {:.3} deg",
        s.dop(),
        s.dolp(),
        s.docp(),
        s.aolp().to_degrees(),
        s.ellipticity().to_degrees()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eta_parsing() {
        assert_eq!(parse_eta("1.5").ok(), Some(Complex64::new(1.5, 0.0)));
        assert_eq!(
            parse_eta("0.18+3.42i").ok(),
            Some(Complex64::new(0.18, 3.42))
        );
        assert_eq!(parse_eta("1e-1+2E+0j").ok(), Some(Complex64::new(0.1, 2.0)));
        assert!(parse_eta("0.18-3.42i").is_err());
        assert!(parse_eta("abc").is_err());
    }

    #[test]
    fn elements_parse_and_apply() {
        let chain = ["linear-polarizer:0", "linear-polarizer:90"]
            .iter()
            .map(|e| parse_element(e))
            .collect::<anyhow::Result<Vec<_>>>()
            .expect("valid elements");
        let s = chain[1] * (chain[0] * Stokes::unpolarized(1.0));
        assert_eq!(s, Stokes::ZERO);
        assert!(parse_element("quarter-wave").is_err());
        assert!(parse_element("mirror:3").is_err());
    }
}
