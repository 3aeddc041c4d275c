//! How far each method reads: the halo a chunk needs so that its quads, vertex positions
//! and normals are those of the whole volume.

use super::keys::MAX_SIDE;
use crate::error::{PipelineError, Result};
use crate::method::Method;
use crate::surface::SurfaceKind;
use luz_normals::{FOLD_ROUNDS, JetKernel, Source, SubVoxel};
use luz_surface::{BinaryVolume, Volume};

impl Method {
    /// How far (voxels) the method reads the volume from a vertex; `None` for methods that
    /// are not local (SMAN fits the whole volume).
    pub fn reach(&self) -> Result<Option<f64>> {
        Ok(match self {
            Method::FaceAverage => Some(0.0),
            Method::Sobel(_) => Some(3.0),
            Method::Gman(None) => Some(luz_normals::Gman::thesis()?.blob().a()),
            Method::Gman(Some(alpha)) => Some(luz_normals::Gman::with_alpha(*alpha)?.blob().a()),
            Method::IntegralInvariant(r) => Some(*r),
            Method::CovarianceBlob(a) => Some(*a),
            Method::Sman(_) | Method::SmanFile(_) => None,
        })
    }

    /// The option that sets the method's reach, as messages name it.
    fn reach_option(&self) -> &'static str {
        match self {
            Method::Gman(_) => "alpha",
            Method::IntegralInvariant(_) => "radius",
            Method::CovarianceBlob(_) => "support",
            _ => "method",
        }
    }
}

/// The halo (voxels) the smooth surface's placement needs: the reach R of its jet kernel
/// (voxels `k − R ..= k + R − 1` around corner k) for the vertices up to
/// [`FOLD_ROUNDS`] quad rings (one voxel each) from a chunk's own vertices, which its fold
/// guard links: R + FOLD_ROUNDS, with R the larger of the gray and the binary placement
/// blob's.
pub fn placement_halo() -> Result<usize> {
    let one = BinaryVolume::new(ndarray::Array3::from_elem((1, 1, 1), true))?;
    let gray = Volume::new(ndarray::Array3::from_elem((1, 1, 1), 1f32))?;
    let mut reach = 0;
    for source in [Source::binary(&one), Source::with_gray(&one, &gray)?] {
        let sub = SubVoxel::for_source(&source)?;
        reach = reach.max(JetKernel::new(sub.blob())?.reach());
    }
    Ok(reach as usize + FOLD_ROUNDS)
}

/// The halo (voxels) a chunk needs for `method` on a `surface` surface: the method's reach
/// from a vertex, rounded up, plus one voxel for tracking and one for the vertex's
/// half-voxel offset; on the smooth surface at least [`placement_halo`].
///
/// Errors: a method that is not local (SMAN), and a reach over the largest side
/// ([`MAX_SIDE`] − 2), named by the option that sets it (`radius = 1e300`).
pub fn halo_for(method: &Method, surface: SurfaceKind) -> Result<usize> {
    let halo = match method.reach()? {
        // Checked before the conversion: a reach of 1e300 must not wrap to a small halo.
        Some(r) if !(r.is_finite() && r >= 0.0 && r <= (MAX_SIDE - 2) as f64) => {
            return Err(PipelineError::over_limit(
                method.reach_option(),
                format!("{r:?}"),
                format!(
                    "method {} reads {r:?} voxels around a vertex, more than the limit of {} \
                     (the largest volume side chunked tracking handles, 2^19 - 1, less 2)",
                    method.label(),
                    MAX_SIDE - 2
                ),
            ));
        }
        Some(r) => r.ceil() as usize + 2,
        None => {
            return Err(PipelineError::invalid(
                "method",
                method.label(),
                "is not local (SMAN fits the whole volume): chunked tracking supports \
                 face-average, sobel-*, gman, ii and covariance-blob",
            ));
        }
    };
    Ok(match surface {
        SurfaceKind::Voxel => halo,
        SurfaceKind::Smooth => halo.max(placement_halo()?),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn halos_cover_each_methods_reach() {
        assert_eq!(
            halo_for(&Method::FaceAverage, SurfaceKind::Voxel).unwrap(),
            2
        );
        assert_eq!(
            halo_for(&Method::IntegralInvariant(1000.0), SurfaceKind::Voxel).unwrap(),
            1002
        );
        let smooth = halo_for(&Method::FaceAverage, SurfaceKind::Smooth).unwrap();
        assert_eq!(smooth, placement_halo().unwrap());
        assert!(smooth > FOLD_ROUNDS);
        for r in [1e300, f64::INFINITY, 2f64.powi(64)] {
            let e = halo_for(&Method::IntegralInvariant(r), SurfaceKind::Voxel).unwrap_err();
            assert!(e.to_string().starts_with("radius = "), "{e}");
        }
        let sman = Method::SmanFile("c.nrrd".into());
        let e = halo_for(&sman, SurfaceKind::Voxel).unwrap_err();
        assert!(e.to_string().contains("not local"), "{e}");
    }
}
