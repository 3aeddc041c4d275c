//! SMAN normals (theory §4) from fitted coefficients: the gradient of the blob expansion at
//! the vertices, exactly the operation GMAN performs on the voxels' own expansion.
//!
//! [`sman_for`] turns coefficients into luz-normals' [`Sman`] estimator for one mesh; the
//! two [`NormalEstimator`]s here make SMAN usable wherever a method name is accepted:
//! [`SmanFromVoxels`] fits the coefficients to the source's voxels first, [`SmanFromFile`]
//! reads them from a coefficient file.

use crate::dataset::Dataset;
use crate::error::{PipelineError, Result};
use crate::fit::{FitSettings, fit};
use glam::DVec3;
use luz_art::{Coefficients, Smoothing};
use luz_normals::{NormalEstimator, NormalsError, Sman, Source, VertexNormals};
use luz_surface::QuadMesh;
use std::path::PathBuf;

/// Samples of the blob table the SMAN expansion interpolates (relative error of the
/// tabulated blob and derivative below 1e-7, docs/art.md).
pub const SMAN_TABLE_INTERVALS: usize = 4096;

/// The SMAN estimator of `mesh` from `coefficients`: smoothed near the vertices first when
/// a smoothing is given, then restricted to the blobs within reach of the vertices ("model
/// no more than a scene needs").
pub fn sman_for(
    mesh: &QuadMesh,
    coefficients: &Coefficients,
    smoothing: Option<&Smoothing>,
) -> Result<Sman> {
    let points: Vec<DVec3> = (0..mesh.vertices.len())
        .map(|i| mesh.vertex_voxel(i))
        .collect();
    let smoothed;
    let c = match smoothing {
        Some(k) => {
            smoothed = k.apply_near(coefficients, &points);
            &smoothed
        }
        None => coefficients,
    };
    Ok(Sman::new(
        c.to_expansion_near(&points)?
            .with_table(SMAN_TABLE_INTERVALS)?,
    )?)
}

/// SMAN from coefficients fitted to the source's own voxels (gray levels if it has them):
/// the weighted average, then ART as `settings` say, then their smoothing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SmanFromVoxels {
    /// The fit.
    pub settings: FitSettings,
}

impl Default for SmanFromVoxels {
    /// The thesis's fit: band 6, 25 ART iterations with λ = 0.1, smoothing R = 4.
    fn default() -> Self {
        SmanFromVoxels {
            settings: FitSettings::voxels(FitSettings::DEFAULT_BAND, 25),
        }
    }
}

fn as_normals_error(e: PipelineError) -> NormalsError {
    match e {
        PipelineError::Normals(n) => n,
        other => NormalsError::BadParameter {
            name: "sman",
            value: other.to_string(),
            rule: "the SMAN coefficients could not be made",
        },
    }
}

impl NormalEstimator for SmanFromVoxels {
    fn name(&self) -> String {
        let s = &self.settings;
        format!(
            "sman(voxels, art {} x {}, band {}, smooth {})",
            s.params.iterations, s.params.lambda, s.band, s.smooth
        )
    }

    fn estimate(
        &self,
        source: &Source<'_>,
        mesh: &QuadMesh,
    ) -> std::result::Result<VertexNormals, NormalsError> {
        let data = dataset_of(source).map_err(as_normals_error)?;
        let f = fit(&data, &self.settings, |_, _| {}).map_err(as_normals_error)?;
        sman_for(mesh, &f.coefficients, f.smoothing.as_ref())
            .map_err(as_normals_error)?
            .estimate(source, mesh)
    }
}

/// The values an estimator's source holds, as a [`Dataset`] to fit: its gray levels (or
/// the 0/1 indicator), with the band threshold midway between the largest background and
/// the smallest object value (the segmentation threshold lies between them).
fn dataset_of(source: &Source<'_>) -> Result<Dataset> {
    let binary = source.binary_volume().clone();
    let gray = source.gray_volume().cloned();
    let threshold = match &gray {
        None => 0.5,
        Some(g) => {
            let (mut bg_max, mut obj_min) = (f64::NEG_INFINITY, f64::INFINITY);
            for (&v, &inside) in g.as_slice().iter().zip(binary.as_slice()) {
                let v = f64::from(v);
                if inside {
                    obj_min = obj_min.min(v);
                } else {
                    bg_max = bg_max.max(v);
                }
            }
            if bg_max.is_finite() && obj_min.is_finite() {
                0.5 * (bg_max + obj_min)
            } else {
                obj_min.min(bg_max.max(0.5))
            }
        }
    };
    Ok(Dataset {
        label: "the source volume".into(),
        binary,
        gray,
        threshold,
        phantom: None,
        labels: None,
    })
}

/// SMAN from a coefficient file (`luz art --out`): the coefficients as written (smoothed
/// there when the fit asked for it).
#[derive(Debug, Clone, PartialEq)]
pub struct SmanFromFile {
    /// The coefficient file.
    pub path: PathBuf,
}

impl NormalEstimator for SmanFromFile {
    fn name(&self) -> String {
        format!("sman(file={})", self.path.display())
    }

    fn estimate(
        &self,
        source: &Source<'_>,
        mesh: &QuadMesh,
    ) -> std::result::Result<VertexNormals, NormalsError> {
        let c =
            Coefficients::read(&self.path).map_err(|e| as_normals_error(PipelineError::from(e)))?;
        sman_for(mesh, &c, None)
            .map_err(as_normals_error)?
            .estimate(source, mesh)
    }
}
