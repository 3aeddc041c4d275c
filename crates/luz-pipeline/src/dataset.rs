//! What a pipeline works on: the binary volume a surface is tracked on, the values a fit
//! or a gray-level estimator reads, and, for phantoms, the analytic solid.
//!
//! Everything is in the voxel coordinates of the volume (voxel (i, j, k) centred at
//! (i, j, k)), the coordinates SMAN evaluates its expansion in; the volume's spacing and
//! origin only place the finished surface in the world.

use crate::error::{PipelineError, Result};
use glam::DVec3;
use luz_normals::{ErrorStats, NormalEstimator, Source, VertexNormals};
use luz_surface::{
    AnalyticShape, AnyVolume, BinaryVolume, Connectivity, Phantom, PhantomShape, QuadMesh, Volume,
    track,
};
use std::path::Path;
use std::time::Instant;

/// A segmented volume with its source values: a phantom (binary, or binary with its
/// partial-volume gray levels) or a volume file segmented by the luz threshold rule.
pub struct Dataset {
    /// Where it came from, for messages: a file name or a phantom label.
    pub label: String,
    /// The binary volume the surface is tracked on.
    pub binary: BinaryVolume,
    /// Gray levels the binary volume was segmented from (volume files, gray phantoms);
    /// `None` for binary phantoms, whose estimators read the 0/1 indicator.
    pub gray: Option<Volume<f32>>,
    /// The threshold on `gray` (0.5 for phantoms: object iff fraction ≥ ½, theory §1).
    pub threshold: f64,
    /// The phantom, if this is one; its analytic normals measure the errors.
    pub phantom: Option<Phantom>,
    /// The label map this dataset is one label of ([`Dataset::label`]): the smooth surface
    /// places the label's boundary against the labels it meets.
    pub labels: Option<std::sync::Arc<AnyVolume>>,
}

impl Dataset {
    /// The phantom `phantom`: binary by the voxel-centre rule, with its partial-volume gray
    /// levels as the source when `gray` is set (the surface is still tracked on the binary
    /// phantom, as the thesis fitted SMAN to scanner-like gray voxels).
    pub fn phantom(phantom: &Phantom, gray: bool) -> Result<Self> {
        Ok(Dataset {
            label: phantom.label(),
            binary: phantom.binary()?,
            gray: if gray { Some(phantom.gray()?) } else { None },
            threshold: 0.5,
            phantom: Some(*phantom),
            labels: None,
        })
    }

    /// A volume segmented by the luz threshold rule ([`luz_surface::segment`]): object iff
    /// value ≥ `threshold`, default midway between the smallest and largest finite value.
    /// NaN and infinite voxels do not move that range; the estimators read them held at
    /// its ends ([`luz_surface::finite_gray`]), so one `+inf` voxel is no error.
    pub fn volume(label: &str, volume: &AnyVolume, threshold: Option<f64>) -> Result<Self> {
        let (binary, t) = volume.segment(threshold)?;
        Ok(Dataset {
            label: label.to_string(),
            binary,
            gray: Some(volume.finite_gray()?),
            threshold: t,
            phantom: None,
            labels: None,
        })
    }

    /// Label `value` of a label map (theory §1): its indicator is the binary volume, and the
    /// estimators read that indicator (a label map has no gray levels to read).
    /// [`Dataset::threshold`] records the label.
    pub fn label(label: &str, volume: &std::sync::Arc<AnyVolume>, value: i64) -> Result<Self> {
        let binary = luz_surface::label_mask(volume, value)?;
        Ok(Dataset {
            label: format!("{label} (label {value})"),
            binary,
            gray: None,
            threshold: value as f64,
            phantom: None,
            labels: Some(volume.clone()),
        })
    }

    /// Reads a volume file in any format luz reads and segments it (see [`Dataset::volume`]).
    pub fn read(path: &Path, threshold: Option<f64>) -> Result<Self> {
        let v = luz_surface::read_volume(path)?;
        Dataset::volume(&path.display().to_string(), &v, threshold)
    }

    /// Dimensions `[nx, ny, nz]`.
    pub fn dims(&self) -> [usize; 3] {
        self.binary.dims()
    }

    /// The analytic solid of a phantom (world coordinates of luz-surface).
    pub fn shape(&self) -> Result<Option<PhantomShape>> {
        self.phantom
            .as_ref()
            .map(Phantom::shape)
            .transpose()
            .map_err(Into::into)
    }

    /// The source the normal estimators read: the binary volume, with the gray levels when
    /// there are any.
    pub fn source(&self) -> Result<Source<'_>> {
        Ok(match &self.gray {
            None => Source::binary(&self.binary),
            Some(g) => Source::with_gray(&self.binary, g)?,
        })
    }

    /// The values a voxel fit reads: the gray levels, or the 0/1 indicator.
    pub fn fit_values(&self) -> Vec<f32> {
        match &self.gray {
            Some(g) => g.as_slice().to_vec(),
            None => self
                .binary
                .as_slice()
                .iter()
                .map(|&b| f32::from(u8::from(b)))
                .collect(),
        }
    }

    /// The world origin in voxel coordinates, where a phantom's solid is centred.
    pub fn phantom_centre(&self) -> Option<DVec3> {
        let p = self.phantom.as_ref()?;
        p.grid().ok().map(|g| -g.origin)
    }

    /// Tracks the surface (6-connected object, theory §1); an empty surface is an error.
    pub fn track(&self) -> Result<Tracked> {
        let t = Instant::now();
        let mesh = track(&self.binary, Connectivity::Six)?;
        let seconds = t.elapsed().as_secs_f64();
        if mesh.vertices.is_empty() {
            return Err(PipelineError::NoSurface {
                what: self.label.clone(),
                why: "no object voxel".into(),
            });
        }
        Ok(Tracked {
            mesh,
            seconds,
            surface_seconds: 0.0,
            placement: None,
        })
    }

    /// Runs `estimator` on `mesh` `repeat` times (the best time is kept) and, for a
    /// phantom, measures the error against its analytic normals (theory eq 3.5).
    pub fn estimate(
        &self,
        estimator: &dyn NormalEstimator,
        mesh: &QuadMesh,
        repeat: usize,
    ) -> Result<Estimate> {
        let source = self.source()?;
        let mut best: Option<(f64, Option<f64>, VertexNormals)> = None;
        for _ in 0..repeat.max(1) {
            let c0 = cpu_seconds();
            let t = Instant::now();
            let n = estimator.estimate(&source, mesh)?;
            let wall = t.elapsed().as_secs_f64();
            let cpu = c0.zip(cpu_seconds()).map(|(a, b)| b - a);
            if best.as_ref().is_none_or(|b| wall < b.0) {
                best = Some((wall, cpu, n));
            }
        }
        let (seconds, cpu_seconds, normals) = best.expect("at least one repetition");
        let stats = match self.shape()? {
            Some(s) => Some(ErrorStats::against_shape(
                &normals.normals,
                mesh,
                &s as &dyn AnalyticShape,
            )?),
            None => None,
        };
        Ok(Estimate {
            method: estimator.name(),
            normals,
            stats,
            seconds,
            cpu_seconds,
        })
    }
}

/// A tracked surface, the seconds tracking took and, for a smooth surface, its placement.
pub struct Tracked {
    /// The quad mesh (vertices in world coordinates, corners in voxel coordinates).
    pub mesh: QuadMesh,
    /// Seconds spent tracking.
    pub seconds: f64,
    /// Seconds spent placing the vertices (0 for the voxel surface).
    pub surface_seconds: f64,
    /// The sub-voxel placement of a smooth surface: positions, normals, what was held back.
    pub placement: Option<luz_normals::Placement>,
}

/// One measured run of an estimator.
pub struct Estimate {
    /// The estimator's name.
    pub method: String,
    /// The normals.
    pub normals: VertexNormals,
    /// Error against the analytic normals (phantoms only).
    pub stats: Option<ErrorStats>,
    /// Best wall time of the normal computation over the repetitions.
    pub seconds: f64,
    /// CPU time (all threads) of the same repetition, where the OS reports it.
    pub cpu_seconds: Option<f64>,
}

/// CPU time of every thread of this process so far ([`luz_io::cpu_seconds`]).
pub use luz_io::cpu_seconds;
