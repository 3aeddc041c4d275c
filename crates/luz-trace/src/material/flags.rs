//! What a material does with light, as flags the integrator asks (as Mitsuba's
//! `BSDFFlags`), and the transport of the materials that are not lit by light samples:
//! emitters, pass-through filters, wire grids and glass answer for themselves.

use super::Material;
use crate::light::rotate_about;
use crate::radiance::Radiance;
use crate::ray::perpendicular;
use glam::Vec3;
use std::ops::BitOr;

/// What a [`Material`] does with light ([`Material::flags`]); combined with `|`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct MaterialFlags(u8);

impl MaterialFlags {
    /// No flag.
    pub const EMPTY: MaterialFlags = MaterialFlags(0);
    /// Emits light from its front side (emitters: area lights).
    pub const EMISSION: MaterialFlags = MaterialFlags(1);
    /// Lit by light samples through its BRDF, no secondary rays (matte, plastic,
    /// diffraction).
    pub const DIRECT: MaterialFlags = MaterialFlags(1 << 1);
    /// Light goes straight through, transformed (polarizer, retarder, diattenuator); its
    /// rays count against the filter depth ([`crate::FILTER_DEPTH`]).
    pub const FILTER: MaterialFlags = MaterialFlags(1 << 2);
    /// A perfect specular reflection (mirror, conductor, glass, wire grid).
    pub const DELTA_REFLECTION: MaterialFlags = MaterialFlags(1 << 3);
    /// A perfect specular transmission (glass, wire grid).
    pub const DELTA_TRANSMISSION: MaterialFlags = MaterialFlags(1 << 4);
    /// Changes the polarization of light (needs the polarized path to be right).
    pub const POLARIZING: MaterialFlags = MaterialFlags(1 << 5);

    /// True if every flag of `other` is set.
    #[inline]
    pub fn contains(self, other: MaterialFlags) -> bool {
        self.0 & other.0 == other.0
    }
}

impl BitOr for MaterialFlags {
    type Output = MaterialFlags;
    #[inline]
    fn bitor(self, other: MaterialFlags) -> MaterialFlags {
        MaterialFlags(self.0 | other.0)
    }
}

impl Material {
    /// What the material does with light.
    #[inline]
    pub fn flags(&self) -> MaterialFlags {
        use MaterialFlags as F;
        match self {
            Material::Matte { .. } | Material::Plastic { .. } | Material::Diffraction(_) => {
                F::DIRECT
            }
            Material::Conductor { .. } | Material::Mirror { .. } => F::DELTA_REFLECTION,
            Material::Glass { .. } => F::DELTA_REFLECTION | F::DELTA_TRANSMISSION,
            Material::Polarizer { .. }
            | Material::Retarder { .. }
            | Material::Diattenuator { .. } => F::FILTER | F::POLARIZING,
            Material::WireGrid { .. } => {
                F::DELTA_REFLECTION | F::DELTA_TRANSMISSION | F::POLARIZING
            }
            Material::Emissive { .. } => F::EMISSION,
            Material::PolarizedEmissive { .. } => F::EMISSION | F::POLARIZING,
        }
    }

    /// The light an emitter sends towards `wo` (seen from its `front` side; nothing from
    /// behind), a polarized emitter's field at its angle from the reference axis `axis`
    /// projected across `wo`; zero for a material that does not emit.
    pub fn emitted<R: Radiance>(&self, front: bool, wo: Vec3, axis: Vec3) -> R {
        match *self {
            Material::Emissive { radiance } if front => R::unpolarized(radiance, wo),
            Material::PolarizedEmissive {
                radiance,
                angle_deg,
            } if front => {
                let field = rotate_about(perpendicular(axis, wo), wo, angle_deg.to_radians());
                R::linear(radiance, wo, field)
            }
            _ => R::zero(),
        }
    }

    /// Light `l` that has come through a pass-through filter towards `wo`: the filter's
    /// axis at its angle from the reference axis `axis` projected across `wo`; `l`
    /// unchanged for a material that is not a filter.
    pub fn filtered<R: Radiance>(&self, l: R, axis: Vec3, wo: Vec3) -> R {
        let element_axis =
            |angle_deg: f32| rotate_about(perpendicular(axis, wo), wo, angle_deg.to_radians());
        match *self {
            Material::Polarizer {
                angle_deg,
                mask,
                transmittance,
            } => l.polarizer(element_axis(angle_deg), mask, transmittance),
            Material::Retarder { angle_deg, .. } | Material::Diattenuator { angle_deg, .. } => {
                let axis = element_axis(angle_deg);
                match self.element_matrix() {
                    Some(e) => l.element(axis, &e),
                    None => l,
                }
            }
            _ => l,
        }
    }

    /// A wire grid's wire direction: in the surface of normal `ng`, at its angle from the
    /// reference axis `axis`; `None` for other materials.
    pub fn wire_direction(&self, axis: Vec3, ng: Vec3) -> Option<Vec3> {
        match *self {
            Material::WireGrid { angle_deg } => Some(rotate_about(
                perpendicular(axis, ng),
                ng,
                angle_deg.to_radians(),
            )),
            _ => None,
        }
    }

    /// Glass's index of refraction and colour; `None` for other materials.
    pub fn dielectric(&self) -> Option<(f32, Vec3)> {
        match *self {
            Material::Glass { ior, colour } => Some((ior, colour)),
            _ => None,
        }
    }
}
