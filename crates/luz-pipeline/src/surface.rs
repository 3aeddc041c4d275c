//! Which surface a pipeline hands on (theory §4.6): the tracked voxel surface, or the
//! smooth one whose vertices [`SubVoxel`] moved onto the level set of the voxels' blob
//! expansion, and the normals a method gives on either.

use crate::dataset::{Dataset, Estimate, Tracked, cpu_seconds};
use crate::error::{PipelineError, Result};
use crate::method::Method;
use luz_normals::{
    BlobField, Competitor, ErrorStats, Gman, NormalEstimator, NormalsError, Placement, Source,
    SubVoxel, VertexNormals, check_mesh, field_normals,
};
use luz_surface::{AnalyticShape, AnyVolume, BinaryVolume, QuadMesh};
use std::collections::BTreeMap;
use std::time::Instant;

/// The names [`SurfaceKind`] parses, for help and error messages.
pub const SURFACES: &str = "voxel (the tracked quads at voxel corners, the thesis's mesh) or \
     smooth (each vertex moved inside its cell onto the smooth surface its normal describes)";

/// The tracked voxel surface or the smooth surface (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum SurfaceKind {
    /// Vertices at voxel corners, as tracked.
    #[default]
    Voxel,
    /// Vertices placed on the level set of the blob expansion, inside their cells.
    Smooth,
}

impl SurfaceKind {
    /// `voxel` or `smooth`.
    pub fn name(self) -> &'static str {
        match self {
            SurfaceKind::Voxel => "voxel",
            SurfaceKind::Smooth => "smooth",
        }
    }

    /// Parses `voxel` or `smooth`; `option` names the option or field in errors.
    pub fn parse(s: &str, option: &str) -> Result<Self> {
        match s.trim() {
            "voxel" => Ok(SurfaceKind::Voxel),
            "smooth" => Ok(SurfaceKind::Smooth),
            _ => Err(PipelineError::invalid(
                option,
                s,
                format!("expected {SURFACES}"),
            )),
        }
    }
}

impl std::str::FromStr for SurfaceKind {
    type Err = PipelineError;
    fn from_str(s: &str) -> Result<Self> {
        SurfaceKind::parse(s, "surface")
    }
}

impl Dataset {
    /// The normalised level of the threshold: where the source's values in [0, 1] cross
    /// it (½ for phantoms and binary sources).
    pub fn normalised_level(&self) -> f64 {
        match (&self.gray, self.phantom) {
            (Some(g), None) => normalised_level(self.threshold, g.min_max()),
            _ => 0.5,
        }
    }

    /// Tracks the surface and, for [`SurfaceKind::Smooth`], places its vertices with the
    /// placement luz uses for this source ([`SubVoxel::for_source`]). The placement's time
    /// is [`Tracked::surface_seconds`].
    pub fn surface(&self, kind: SurfaceKind) -> Result<Tracked> {
        let mut tracked = self.track()?;
        if kind == SurfaceKind::Smooth {
            let (seconds, placement) = self.place(&mut tracked.mesh)?;
            tracked.surface_seconds = seconds;
            tracked.placement = Some(placement);
        }
        Ok(tracked)
    }

    /// Moves the vertices of `mesh` (tracked on this dataset's binary volume, with any
    /// connectivity) onto the smooth surface: the placement luz uses for this source, a
    /// label of a label map against its neighbours (theory §4.6). Returns the seconds it
    /// took and the placement.
    pub fn place(&self, mesh: &mut QuadMesh) -> Result<(f64, Placement)> {
        let source = self.source()?;
        let t = Instant::now();
        let subvoxel = SubVoxel::for_source(&source)?;
        let placement = match &self.labels {
            Some(labels) => place_label(&subvoxel, &source, labels, mesh)?,
            None => subvoxel.place(&source, mesh, self.normalised_level())?,
        };
        placement.apply(mesh)?;
        Ok((t.elapsed().as_secs_f64(), placement))
    }

    /// The normals `method` gives on `surface`, with their error for a phantom. On a
    /// smooth surface, `gman` (the thesis blob) is the placement's own field at the placed
    /// vertices, `gman:ALPHA` its expansion there; the other methods read the mesh as
    /// [`Dataset::estimate`] does (kernels fixed at the voxel corners: Sobel, II,
    /// covariance, face average; SMAN evaluates its expansion at the placed vertices).
    pub fn normals(&self, method: &Method, surface: &Tracked) -> Result<Estimate> {
        let Some(placement) = &surface.placement else {
            return self.estimate(method.estimator()?.as_ref(), &surface.mesh, 1);
        };
        let (name, normals, seconds, cpu) = match method {
            Method::Gman(None) => {
                let name = format!("gman at placed vertices, {}", placement.name());
                (name, placement.normals.clone(), 0.0, Some(0.0))
            }
            Method::Gman(Some(alpha)) => {
                let gman = Gman::with_alpha(*alpha)?;
                let source = self.source()?;
                let c0 = cpu_seconds();
                let t = Instant::now();
                let field = BlobField::new(&source, *gman.blob())?;
                let n = field_normals(&field, &surface.mesh, &placement.positions)?;
                let cpu = c0.zip(cpu_seconds()).map(|(a, b)| b - a);
                (
                    format!("{} at placed vertices", gman.name()),
                    n,
                    t.elapsed().as_secs_f64(),
                    cpu,
                )
            }
            _ => return self.estimate(method.estimator()?.as_ref(), &surface.mesh, 1),
        };
        let stats = match self.shape()? {
            Some(s) => Some(ErrorStats::against_shape(
                &normals.normals,
                &surface.mesh,
                &s as &dyn AnalyticShape,
            )?),
            None => None,
        };
        Ok(Estimate {
            method: name,
            normals,
            stats,
            seconds,
            cpu_seconds: cpu,
        })
    }
}

/// The normalised level of `threshold` on values over `(lo, hi)`: where values scaled to
/// [0, 1] cross it, the level the placement puts the vertices at (½ for a constant range).
pub fn normalised_level(threshold: f64, (lo, hi): (f64, f64)) -> f64 {
    if hi > lo {
        ((threshold - lo) / (hi - lo)).clamp(1e-6, 1.0 - 1e-6)
    } else {
        0.5
    }
}

/// Moves `mesh`'s vertices onto the smooth surface of `source` at the normalised `level`
/// with the placement luz uses for it ([`SubVoxel::for_source`], theory §4.6): the
/// placement and the seconds it took.
pub fn place_on(
    source: &Source<'_>,
    mesh: &mut QuadMesh,
    level: f64,
) -> std::result::Result<(Placement, f64), NormalsError> {
    let t = Instant::now();
    let placement = SubVoxel::for_source(source)?.place(source, mesh, level)?;
    placement.apply(mesh)?;
    Ok((placement, t.elapsed().as_secs_f64()))
}

/// The normals of `method` (`estimator` built from it) on `mesh`, a `kind` surface, reading
/// `source`: its name and normals. On the smooth surface `gman` is the placement's own field
/// at the placed vertices (`placed`: the placement's normals when they were computed on this
/// very source; otherwise that field's normals at the vertices, [`SubVoxel::normals_at`] on
/// the normalised `level`), `gman:ALPHA` that blob's expansion there; every other method
/// reads the mesh as on the voxel surface (as [`Dataset::normals`] does).
pub fn normals_on(
    method: &Method,
    estimator: &dyn NormalEstimator,
    kind: SurfaceKind,
    source: &Source<'_>,
    mesh: &QuadMesh,
    (placed, level): (Option<&VertexNormals>, f64),
) -> std::result::Result<(String, VertexNormals), NormalsError> {
    match (kind, method) {
        (SurfaceKind::Smooth, Method::Gman(None)) => {
            let sub = SubVoxel::for_source(source)?;
            let n = match placed {
                Some(n) => n.clone(),
                None => sub.normals_at(source, mesh, level)?,
            };
            Ok((format!("gman at placed vertices, {}", sub.name()), n))
        }
        (SurfaceKind::Smooth, Method::Gman(Some(alpha))) => {
            let gman = Gman::with_alpha(*alpha)?;
            check_mesh(mesh, source.dims())?;
            let field = BlobField::new(source, *gman.blob())?;
            let at: Vec<_> = mesh
                .vertices
                .iter()
                .map(|v| (*v - mesh.origin) / mesh.spacing)
                .collect();
            let n = field_normals(&field, mesh, &at)?;
            Ok((format!("{} at placed vertices", gman.name()), n))
        }
        _ => Ok((estimator.name(), estimator.estimate(source, mesh)?)),
    }
}

/// A label's smooth surface placed against what lies outside each vertex (theory §4.6,
/// "Label maps"): the label most of the vertex's faces look out to, or the background
/// (the union of all labels, as `C − v`). A boundary two labels share then solves the same
/// equation `v_A = v_B` from both sides.
fn place_label(
    subvoxel: &SubVoxel,
    inside: &Source<'_>,
    labels: &AnyVolume,
    mesh: &QuadMesh,
) -> Result<Placement> {
    let value = |p: [i32; 3]| -> i64 {
        labels
            .value_at(p[0] as i64, p[1] as i64, p[2] as i64)
            .map_or(0, |v| v as i64)
    };
    // The label outside each face, voted per vertex (ties to the smaller label, so the
    // background wins where it is one of the most common).
    let mut votes: Vec<(u32, i64)> = Vec::with_capacity(4 * mesh.quads.len());
    for (q, s) in mesh.quads.iter().zip(&mesh.surfels) {
        let outside = value(s.outside());
        votes.extend(q.iter().map(|&v| (v, outside)));
    }
    votes.sort_unstable();
    let mut by_label: BTreeMap<i64, Vec<u32>> = BTreeMap::new();
    for group in votes.chunk_by(|a, b| a.0 == b.0) {
        let best = group
            .chunk_by(|a, b| a.1 == b.1)
            .max_by_key(|run| (run.len(), std::cmp::Reverse(run[0].1)))
            .map_or(0, |run| run[0].1);
        by_label.entry(best).or_default().push(group[0].0);
    }
    let masks: Vec<(i64, bool, BinaryVolume)> = by_label
        .keys()
        .map(|&l| {
            if l == 0 {
                luz_surface::label_union(labels).map(|u| (l, true, u))
            } else {
                luz_surface::label_mask(labels, l).map(|m| (l, false, m))
            }
        })
        .collect::<std::result::Result<_, _>>()?;
    let competitors: Vec<Competitor<'_>> = masks
        .iter()
        .map(|(l, background, mask)| Competitor {
            source: Source::binary(mask),
            background: *background,
            vertices: by_label[l].clone(),
        })
        .collect();
    Ok(subvoxel.place_between(inside, &competitors, mesh)?)
}
