//! `luz polar`: Fresnel matrices of an interface and Mueller chains applied to a Stokes
//! vector (conventions: docs/polarization.md).

use anyhow::bail;
use luz_polar::{Mueller, Stokes, fresnel};

/// Subcommands of `luz polar`.
#[derive(clap::Subcommand)]
pub enum Command {
    /// Fresnel reflection and transmission of an interface: Mueller matrices, amplitudes,
    /// reflectances and transmittances.
    #[command(allow_negative_numbers = true)]
    Fresnel(FresnelArgs),
    /// Apply a chain of optical elements (left to right) to a Stokes vector.
    #[command(allow_negative_numbers = true)]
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

fn rows_json(m: &Mueller) -> serde_json::Value {
    serde_json::json!(m.rows().iter().map(|r| r.to_vec()).collect::<Vec<_>>())
}

fn run_fresnel(a: FresnelArgs) -> anyhow::Result<()> {
    let mut st = crate::stages::Stages::start();
    let eta =
        luz_polar::spec::refractive_index(&a.eta).map_err(|e| anyhow::anyhow!("--eta {e}"))?;
    let cos = match (a.cos_theta, a.angle) {
        (Some(c), None) => c,
        (None, Some(deg)) => luz_polar::spec::radians(deg).cos(),
        _ => bail!("give exactly one of --cos-theta C or --angle DEG"),
    };
    let f = fresnel(cos, eta)?;
    let refl = f.reflection();
    let trans = f.transmission();
    st.lap("compute");
    if a.json {
        let mut v = serde_json::json!({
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
        st.add_to(&mut v);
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
    println!("computed {}", st.text());
    Ok(())
}

fn run_apply(a: ApplyArgs) -> anyhow::Result<()> {
    let mut st = crate::stages::Stages::start();
    let v = luz_polar::spec::numbers(&a.stokes).map_err(|e| anyhow::anyhow!("--stokes {e}"))?;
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
        chain = luz_polar::spec::element(e)? * chain;
    }
    let s = chain * s_in;
    st.lap("compute");
    if a.json {
        let mut out = serde_json::json!({
            "stokes": s.to_array(),
            "dop": s.dop(),
            "dolp": s.dolp(),
            "docp": s.docp(),
            "aolp_deg": s.aolp().to_degrees(),
            "ellipticity_deg": s.ellipticity().to_degrees(),
            "physical": s.is_physical(luz_polar::PHYSICAL_TOLERANCE),
            "mueller": rows_json(&chain),
        });
        st.add_to(&mut out);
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
    println!("computed {}", st.text());
    Ok(())
}
