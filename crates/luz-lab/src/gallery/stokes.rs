//! Synthetic Stokes images of the gallery: a sphere seen orthographically, mirror-reflecting
//! a sky of unpolarized or linearly polarized light (conventions: docs/polarization.md).

use luz_polar::{Complex64, DVec3, Frame, Polarized, Stokes, SurfaceHit};

/// How the light arriving at the sphere is polarized.
#[derive(Clone, Copy)]
pub enum Sky {
    /// Unpolarized, intensity 1 from every direction.
    Unpolarized,
    /// Fully linearly polarized along world up (+y, made perpendicular to each ray).
    LinearUp,
}

/// The Stokes image, in the camera frame (x right, y up, light travelling to the
/// camera along +z), of a unit sphere of relative index `eta` seen orthographically
/// from +z and lit from every direction by `sky`. Pixels off the sphere are zero.
pub fn sphere_image(n: usize, eta: Complex64, sky: Sky) -> crate::Result<Vec<Stokes>> {
    let camera = Frame::new(DVec3::Z, DVec3::X)?;
    let mut img = vec![Stokes::ZERO; n * n];
    for j in 0..n {
        for i in 0..n {
            let u = (i as f64 + 0.5) / n as f64 * 2.0 - 1.0;
            let v = 1.0 - (j as f64 + 0.5) / n as f64 * 2.0;
            let r2 = u * u + v * v;
            if r2 >= 1.0 {
                continue;
            }
            let normal = DVec3::new(u, v, (1.0 - r2).sqrt());
            let k_out = DVec3::Z;
            let k_in = k_out - 2.0 * k_out.dot(normal) * normal;
            let frame = match sky {
                Sky::Unpolarized => Frame::from_direction(k_in)?,
                Sky::LinearUp => {
                    Frame::new(k_in, DVec3::Y).or_else(|_| Frame::from_direction(k_in))?
                }
            };
            let light = match sky {
                Sky::Unpolarized => Stokes::unpolarized(1.0),
                Sky::LinearUp => Stokes::linear(1.0, 0.0),
            };
            let hit = SurfaceHit::new(k_in, normal, eta)?;
            let out = hit.reflect(&Polarized::new(light, frame))?;
            img[j * n + i] = out.rotate_to(&camera)?.stokes;
        }
    }
    Ok(img)
}
