//! Fresnel amplitude coefficients for dielectrics and conductors, and the Mueller
//! matrices of specular reflection and transmission (theory §7).
//!
//! Conventions (tested; see `docs/polarization.md`):
//! * `eta` = n₂/n₁ is the index of the side the normal points away from (inside) over
//!   the side it points into (outside); an absorbing medium has `eta` = n + iκ with κ ≥ 0
//!   (time dependence e^{i(kz−ωt)}).
//! * `cos_theta_i` < 0 means the light arrives from inside; the relative index in the
//!   direction of travel is then 1/`eta` (like Mitsuba 3).
//! * Amplitudes are for the basis **s** = (k × n)/|k × n| and **p** = k × **s**, built the
//!   same way for the incident, reflected and transmitted directions:
//!   rₛ = (cos θᵢ − η cos θₜ)/(cos θᵢ + η cos θₜ),
//!   rₚ = (η cos θᵢ − cos θₜ)/(η cos θᵢ + cos θₜ),
//!   tₛ = 2cos θᵢ/(cos θᵢ + η cos θₜ), tₚ = 2cos θᵢ/(η cos θᵢ + cos θₜ),
//!   with η cos θₜ = √(η² − sin²θᵢ) on the branch with Im ≥ 0 (a decaying transmitted
//!   wave). At normal incidence rₚ = −rₛ: a mirror maps (s₀,s₁,s₂,s₃) to
//!   R(s₀,s₁,−s₂,−s₃) in these frames.

use num_complex::Complex64;

use crate::error::{PolarError, Result};
use crate::mueller::Mueller;

/// Fresnel coefficients of one interface at one angle of incidence.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fresnel {
    /// |cos θᵢ| (the side is in [`Fresnel::from_inside`]).
    pub cos_theta_i: f64,
    /// Relative index in the direction of travel (n_transmitted / n_incident).
    pub eta: Complex64,
    /// True when the light arrived from inside (`cos_theta_i` < 0 was given).
    pub from_inside: bool,
    /// cos θₜ (complex under total internal reflection and in absorbing media).
    pub cos_theta_t: Complex64,
    /// Reflected amplitude, s (perpendicular) component.
    pub r_s: Complex64,
    /// Reflected amplitude, p (parallel) component.
    pub r_p: Complex64,
    /// Transmitted amplitude, s component.
    pub t_s: Complex64,
    /// Transmitted amplitude, p component.
    pub t_p: Complex64,
    /// Reflectance |rₛ|².
    pub reflectance_s: f64,
    /// Reflectance |rₚ|².
    pub reflectance_p: f64,
    /// Transmittance of power across the interface, s component:
    /// Re(η cos θₜ)/cos θᵢ · |tₛ|² for a transparent medium, 1 − Rₛ for an absorbing one.
    pub transmittance_s: f64,
    /// Transmittance of power across the interface, p component (as for s).
    pub transmittance_p: f64,
    /// True under total internal reflection (real η, sin θᵢ > η).
    pub total_internal_reflection: bool,
}

/// Checks a relative index: finite, nonzero, Re ≥ 0, Im ≥ 0 (absorption).
pub fn check_eta(eta: Complex64) -> Result<Complex64> {
    let bad = |rule| PolarError::InvalidEta {
        re: eta.re,
        im: eta.im,
        rule,
    };
    if !(eta.re.is_finite() && eta.im.is_finite()) {
        return Err(bad("must be finite"));
    }
    if eta.re < 0.0 {
        return Err(bad("real part must be >= 0"));
    }
    if eta.im < 0.0 {
        return Err(bad(
            "imaginary part must be >= 0 (absorption is +i*kappa with time dependence exp(i(kz - wt)))",
        ));
    }
    if eta.norm_sqr() == 0.0 {
        return Err(bad("must be nonzero"));
    }
    Ok(eta)
}

/// The Fresnel coefficients for incidence cosine `cos_theta_i` ∈ [−1, 1] (negative:
/// from inside) and relative index `eta` (see the module doc for every convention).
/// Errors on a cosine outside [−1, 1], a bad `eta`, or light arriving from inside an
/// absorbing medium.
pub fn fresnel(cos_theta_i: f64, eta: Complex64) -> Result<Fresnel> {
    let eta = check_eta(eta)?;
    if !(cos_theta_i.is_finite() && cos_theta_i.abs() <= 1.0 + 1e-12) {
        return Err(PolarError::BadParameter {
            name: "cos_theta_i",
            value: cos_theta_i,
            rule: "must lie in [-1, 1]",
        });
    }
    let from_inside = cos_theta_i < 0.0;
    let eta = if from_inside {
        if eta.im != 0.0 {
            return Err(PolarError::InvalidEta {
                re: eta.re,
                im: eta.im,
                rule: "light cannot arrive from inside an absorbing medium (cos_theta_i < 0)",
            });
        }
        Complex64::new(1.0 / eta.re, 0.0)
    } else {
        eta
    };
    let c = cos_theta_i.abs().min(1.0);
    let sin2 = (1.0 - c * c).max(0.0);
    let one = Complex64::new(1.0, 0.0);
    if eta == one {
        return Ok(Fresnel {
            cos_theta_i: c,
            eta,
            from_inside,
            cos_theta_t: Complex64::new(c, 0.0),
            r_s: Complex64::new(0.0, 0.0),
            r_p: Complex64::new(0.0, 0.0),
            t_s: one,
            t_p: one,
            reflectance_s: 0.0,
            reflectance_p: 0.0,
            transmittance_s: 1.0,
            transmittance_p: 1.0,
            total_internal_reflection: false,
        });
    }
    let eta2 = eta * eta;
    // w = η cos θₜ, on the branch of a wave decaying into the second medium.
    let mut w = (eta2 - sin2).sqrt();
    if w.im < 0.0 {
        w = -w;
    }
    let r_s = (c - w) / (c + w);
    let r_p = (eta2 * c - w) / (eta2 * c + w);
    let t_s = 2.0 * c / (c + w);
    let t_p = 2.0 * c * eta / (eta2 * c + w);
    let reflectance_s = r_s.norm_sqr();
    let reflectance_p = r_p.norm_sqr();
    let absorbing = eta.im != 0.0;
    let tir = !absorbing && eta.re * eta.re < sin2;
    let (transmittance_s, transmittance_p) = if tir || c == 0.0 {
        (0.0, 0.0)
    } else if absorbing {
        (1.0 - reflectance_s, 1.0 - reflectance_p)
    } else {
        let k = w.re / c;
        (k * t_s.norm_sqr(), k * t_p.norm_sqr())
    };
    Ok(Fresnel {
        cos_theta_i: c,
        eta,
        from_inside,
        cos_theta_t: w / eta,
        r_s,
        r_p,
        t_s,
        t_p,
        reflectance_s,
        reflectance_p,
        transmittance_s,
        transmittance_p,
        total_internal_reflection: tir,
    })
}

impl Fresnel {
    /// Unpolarized reflectance (Rₛ + Rₚ)/2.
    pub fn reflectance(&self) -> f64 {
        0.5 * (self.reflectance_s + self.reflectance_p)
    }

    /// Unpolarized transmittance (Tₛ + Tₚ)/2.
    pub fn transmittance(&self) -> f64 {
        0.5 * (self.transmittance_s + self.transmittance_p)
    }

    /// Phase difference of the reflected amplitudes, arg rₛ − arg rₚ, in (−π, π]
    /// (0 if either amplitude vanishes).
    pub fn reflection_phase_difference(&self) -> f64 {
        let x = self.r_s * self.r_p.conj();
        if x.norm_sqr() == 0.0 { 0.0 } else { x.arg() }
    }

    /// The Mueller matrix of specular reflection (theory §7) from the incident s/p frame to
    /// the reflected s/p frame: [`Mueller::from_sp_cross`] with fₛ = Rₛ, fₚ = Rₚ and the
    /// coherent term rₛ rₚ*.
    pub fn reflection(&self) -> Mueller {
        Mueller::from_sp_cross(
            self.reflectance_s,
            self.reflectance_p,
            self.r_s * self.r_p.conj(),
        )
    }

    /// The Mueller matrix of specular transmission (power, not radiance: multiply by
    /// 1/η² for radiance) from the incident s/p frame to the transmitted one: fₛ = Tₛ,
    /// fₚ = Tₚ, coherent term √(TₛTₚ) e^{i(arg tₛ − arg tₚ)}.
    pub fn transmission(&self) -> Mueller {
        let x = self.t_s * self.t_p.conj();
        let g = (self.transmittance_s * self.transmittance_p)
            .max(0.0)
            .sqrt();
        let cross = if x.norm_sqr() > 0.0 {
            x * (g / x.norm())
        } else {
            Complex64::new(0.0, 0.0)
        };
        Mueller::from_sp_cross(self.transmittance_s, self.transmittance_p, cross)
    }
}

impl Mueller {
    /// Specular reflection at an interface of relative index `eta` (dielectric or
    /// conductor) for incidence cosine `cos_theta_i` (theory §7; conventions in
    /// [`mod@crate::fresnel`]). In the frames s = k×n/|k×n|, p = k×s of the incident and
    /// reflected beams.
    pub fn specular_reflection(cos_theta_i: f64, eta: Complex64) -> Result<Mueller> {
        Ok(fresnel(cos_theta_i, eta)?.reflection())
    }

    /// Specular transmission (power) at the same interface; see
    /// [`Fresnel::transmission`].
    pub fn specular_transmission(cos_theta_i: f64, eta: Complex64) -> Result<Mueller> {
        Ok(fresnel(cos_theta_i, eta)?.transmission())
    }
}
