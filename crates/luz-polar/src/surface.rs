//! The surface-interaction step of theory §7: s_out = M_surface · M_rot(θ) · s_in, with
//! the plane-of-incidence frames s = (k × n)/|k × n|, p = k × s for the incident,
//! reflected and transmitted beams.

use glam::DVec3;
use num_complex::Complex64;

use crate::error::Result;
use crate::frame::{Frame, unit};
use crate::fresnel::{Fresnel, fresnel};
use crate::polarized::{Operator, Polarized};

/// Below this |k × n| the incidence counts as normal and the s axis falls back to the
/// x axis of [`Frame::from_direction`]`(normal)`, so the incident and outgoing frames of
/// one surface point always use the same s axis.
pub const NORMAL_INCIDENCE_EPS: f64 = 1e-10;

/// The plane-of-incidence frame of a beam travelling along `direction` at a surface
/// with normal `normal` (either orientation): x = s = (k × n)/|k × n|. At (near) normal
/// incidence x is the canonical basis vector of the normal, made ⟂ k. Use it for the
/// incoming and for any outgoing direction at the same point.
pub fn plane_of_incidence_frame(direction: DVec3, normal: DVec3) -> Result<Frame> {
    let k = unit("direction", direction)?;
    let n = unit("normal", normal)?;
    let c = k.cross(n);
    let len = c.length();
    if len > NORMAL_INCIDENCE_EPS {
        return Ok(Frame::from_unit(k, c / len));
    }
    let fallback = Frame::from_direction(n)?.x();
    let x = (fallback - k * fallback.dot(k)).normalize();
    Ok(Frame::from_unit(k, x))
}

/// Everything about one specular interaction: the three frames and the Fresnel
/// coefficients. Build it once per hit and apply it to every colour channel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceHit {
    incident: Frame,
    reflected: Frame,
    transmitted: Option<Frame>,
    fresnel: Fresnel,
}

impl SurfaceHit {
    /// Light travelling along `direction` hits a surface with outward `normal`; `eta` is
    /// n_inside/n_outside (+iκ for absorption). Light from inside (a positive
    /// direction · normal) sees 1/`eta` (and must not come from an absorbing inside).
    /// Errors on zero or non-finite vectors and on a bad `eta`.
    pub fn new(direction: DVec3, normal: DVec3, eta: Complex64) -> Result<Self> {
        let k = unit("direction", direction)?;
        let n = unit("normal", normal)?;
        let cos_theta_i = -k.dot(n);
        let f = fresnel(cos_theta_i.clamp(-1.0, 1.0), eta)?;
        let incident = plane_of_incidence_frame(k, n)?;
        let s = incident.x();
        let kr = (k - 2.0 * k.dot(n) * n).normalize();
        let reflected = Frame::from_unit(kr, (s - kr * s.dot(kr)).normalize());
        let transmitted = if f.eta.im == 0.0 && !f.total_internal_reflection {
            // n on the incident side, relative index η = n_t/n_i in the travel direction.
            let n_i = if cos_theta_i >= 0.0 { n } else { -n };
            let eta_ti = 1.0 / f.eta.re;
            let kt = (k * eta_ti + n_i * (eta_ti * f.cos_theta_i - f.cos_theta_t.re)).normalize();
            Some(Frame::from_unit(kt, (s - kt * s.dot(kt)).normalize()))
        } else {
            None
        };
        Ok(SurfaceHit {
            incident,
            reflected,
            transmitted,
            fresnel: f,
        })
    }

    /// The incident plane-of-incidence frame (direction of travel towards the surface).
    pub const fn incident_frame(&self) -> &Frame {
        &self.incident
    }

    /// The frame of the mirror-reflected beam.
    pub const fn reflected_frame(&self) -> &Frame {
        &self.reflected
    }

    /// The frame of the refracted beam (`None` under total internal reflection and for
    /// absorbing media).
    pub const fn transmitted_frame(&self) -> Option<&Frame> {
        self.transmitted.as_ref()
    }

    /// The Fresnel coefficients of this hit.
    pub const fn fresnel(&self) -> &Fresnel {
        &self.fresnel
    }

    /// The reflection operator (incident frame → reflected frame).
    pub fn reflection(&self) -> Operator {
        Operator::new(self.fresnel.reflection(), self.incident, self.reflected)
    }

    /// The transmission operator (power), when there is a refracted beam.
    pub fn transmission(&self) -> Option<Operator> {
        self.transmitted
            .map(|t| Operator::new(self.fresnel.transmission(), self.incident, t))
    }

    /// theory §7's step: rotates `incoming` (travelling along the incident direction, any
    /// frame) into the plane of incidence and applies the Fresnel reflection; the result
    /// is in [`SurfaceHit::reflected_frame`]. Errors when `incoming` travels elsewhere.
    pub fn reflect(&self, incoming: &Polarized) -> Result<Polarized> {
        self.reflection().apply_rotated(incoming)
    }

    /// The same for the refracted beam; `Ok(None)` when there is none.
    pub fn transmit(&self, incoming: &Polarized) -> Result<Option<Polarized>> {
        match self.transmission() {
            Some(op) => op.apply_rotated(incoming).map(Some),
            None => Ok(None),
        }
    }
}

/// One call for the whole reflection step: `incoming` hits a surface with outward
/// `normal` and relative index `eta`; returns the reflected light in its
/// plane-of-incidence frame (see [`SurfaceHit::reflect`]).
pub fn reflect(incoming: &Polarized, normal: DVec3, eta: Complex64) -> Result<Polarized> {
    SurfaceHit::new(incoming.frame.dir(), normal, eta)?.reflect(incoming)
}
