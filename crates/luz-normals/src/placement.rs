//! Sub-voxel vertex placement (theory §4.6): each vertex of a tracked surface moves from
//! its voxel corner onto the level set of a blob expansion of the voxels, inside its own
//! cell, and gets the normal of that same field there.
//!
//! **The field.** `v(x) = Σ_j c_j b(|x − p_j|)` ([`BlobField`]): GMAN's expansion with one
//! blob per voxel centre. For gray levels the blob is GMAN's own (thesis α = 30.2523,
//! a = 4.9416); for a binary indicator it is a wider blob ([`BINARY_ALPHA`],
//! [`BINARY_A`]), because the 0/1 staircase needs more smoothing than partial-volume gray
//! levels before its level sets lose their terraces.
//!
//! **The level.** A threshold `t` on the normalised values is the level `t · ∫b` of the
//! expansion (a constant field of 1 expands to ∫b). Smoothing moves level sets towards
//! their centre of curvature: where the surface has principal curvatures κ₁, κ₂ (positive
//! where convex), the level `t ∫b` of the smoothed indicator lies `σ²(κ₁ + κ₂)/2` inside
//! the true boundary, σ² being the per-axis second moment of the smoothing. The placement
//! corrects for it. With `n̂ = ∇v/|∇v|` and H the Hessian of v, the tangential Laplacian
//! `Δ_T v = tr H − n̂ᵀHn̂ = −|∇v| (κ₁ + κ₂)` is the curvature term, and the vertex moves to
//! the level `t ∫b + σ² Δ_T v / 2` instead. σ² is the blob's own spread plus 1/12 for gray
//! partial-volume levels (the box average over one voxel that made them).
//!
//! **The search.** From the corner, Newton steps along the gradient, `x ← x + (L − v) ∇v /
//! |∇v|²`, clamped to the vertex's cell: the cube `[k − 1, k]³` spanned by the eight voxel
//! centres around corner k. A gradient component that would push the point further out of
//! a face it already touches is dropped (an active set), so the search slides along the
//! face. The curvature-corrected level is found in a second search from the first one's
//! point, with the Hessian taken there.
//!
//! **What is held back.**
//! * *off level*: the level set does not meet the cell along the search (a structure
//!   thinner than the blob, a corner the tracked surface and the gray level disagree on);
//!   the vertex stays at the closest point the search reached, inside its cell.
//! * *folds*: a vertex whose move would turn one of its quads over (its normal no longer
//!   facing the quad's outward axis) is pulled back towards its corner, by halves, and to
//!   the corner itself after three halvings.
//!
//! Cells of different vertices overlap only on their faces, so the two sides of a sheet
//! one voxel thick can meet on the plane of its voxel centres but never cross. Topology is
//! untouched: the quads and their vertex indices stay as tracked.

use crate::error::NormalsError;
use crate::estimator::{VertexNormals, check_mesh};
use crate::field::{BlobField, Sample};
use crate::gman::{GMAN_ORDER, THESIS_A, THESIS_ALPHA};
use crate::gradient::normals_from_gradients;
use crate::source::Source;
use glam::DVec3;
use luz_blob::Blob;
use luz_surface::QuadMesh;
use rayon::prelude::*;

/// Taper α of the blob that places the vertices of a binary volume.
pub const BINARY_ALPHA: f64 = 6.0;
/// Radius a (voxels) of the blob that places the vertices of a binary volume.
pub const BINARY_A: f64 = 6.0;

/// Most Newton steps of one search.
const MAX_STEPS: usize = 12;
/// A search stops once its step is shorter than this (voxels).
const STEP_TOLERANCE: f64 = 1e-5;
/// A placed vertex is *off level* when its field value is further than this (voxels,
/// through the gradient) from the level.
const LEVEL_TOLERANCE: f64 = 1e-3;
/// Halvings of a folding vertex's move before it goes back to its corner.
const FOLD_HALVINGS: usize = 3;

/// The sub-voxel placement step (module docs): its blob and whether the values it reads
/// are partial-volume gray levels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SubVoxel {
    blob: Blob,
    partial_volume: bool,
}

/// What [`SubVoxel::place`] held back (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct HeldBack {
    /// Vertices whose cell the level set does not meet along the search.
    pub off_level: usize,
    /// Vertices pulled back towards their corner so that no quad turns over.
    pub folds: usize,
}

impl HeldBack {
    /// Vertices held back for any reason (a vertex counts once per reason).
    pub fn total(&self) -> usize {
        self.off_level + self.folds
    }
}

/// The placed vertices: positions, the field's normals there, and what was held back.
#[derive(Debug, Clone, PartialEq)]
pub struct Placement {
    /// Position of every vertex in the voxel coordinates of the tracked volume.
    pub positions: Vec<DVec3>,
    /// `−∇v/|∇v|` at each placed vertex (world coordinates), face average where the
    /// gradient vanishes.
    pub normals: VertexNormals,
    /// What was held back.
    pub held: HeldBack,
    /// The largest distance (voxels) of a vertex from its corner, per axis: at most ½.
    pub max_offset: f64,
}

impl Placement {
    /// Moves `mesh`'s vertices to the placed positions (world coordinates through the
    /// mesh's origin and spacing). The quads, corners and surfels stay as they are.
    pub fn apply(&self, mesh: &mut QuadMesh) -> Result<(), NormalsError> {
        if self.positions.len() != mesh.vertices.len() {
            return Err(NormalsError::NormalCount {
                expected: mesh.vertices.len(),
                found: self.positions.len(),
            });
        }
        for (v, p) in mesh.vertices.iter_mut().zip(&self.positions) {
            *v = mesh.origin + mesh.spacing * *p;
        }
        Ok(())
    }
}

impl SubVoxel {
    /// Placement with `blob`; `partial_volume` adds the 1/12 of a one-voxel box average to
    /// the curvature correction (gray levels that are partial-volume fractions).
    pub fn new(blob: Blob, partial_volume: bool) -> Self {
        SubVoxel {
            blob,
            partial_volume,
        }
    }

    /// The placement luz uses for `source`: GMAN's thesis blob on gray levels, the wider
    /// binary blob on an indicator (module docs).
    pub fn for_source(source: &Source<'_>) -> Result<Self, NormalsError> {
        Ok(if source.is_gray() {
            SubVoxel::new(Blob::new(GMAN_ORDER, THESIS_ALPHA, THESIS_A)?, true)
        } else {
            SubVoxel::new(Blob::new(GMAN_ORDER, BINARY_ALPHA, BINARY_A)?, false)
        })
    }

    /// The same placement with another blob (e.g. GMAN's with a user's α).
    pub fn with_blob(self, blob: Blob) -> Self {
        SubVoxel { blob, ..self }
    }

    /// The blob.
    pub fn blob(&self) -> &Blob {
        &self.blob
    }

    /// A short name with the parameters, e.g. `subvoxel(alpha=30.2523, a=4.9416)`.
    pub fn name(&self) -> String {
        format!(
            "subvoxel(alpha={:.4}, a={:.4})",
            self.blob.alpha(),
            self.blob.a()
        )
    }

    /// Places every vertex of `mesh` (tracked on `source`'s binary volume) on the level
    /// `level` of the normalised values (0.5 for an indicator or a phantom; the threshold
    /// mapped by the source's normalisation for a volume file). Fails if the mesh does
    /// not belong to the source's grid or `level` is not in (0, 1).
    pub fn place(
        &self,
        source: &Source<'_>,
        mesh: &QuadMesh,
        level: f64,
    ) -> Result<Placement, NormalsError> {
        check_mesh(mesh, source.dims())?;
        if !(level > 0.0 && level < 1.0) {
            return Err(NormalsError::BadParameter {
                name: "level",
                value: level.to_string(),
                rule: "the normalised iso-level must lie strictly between 0 and 1",
            });
        }
        let field = BlobField::new(source, self.blob)?;
        let unit = field.unit_level();
        let spread = field.spread() + if self.partial_volume { 1.0 / 12.0 } else { 0.0 };
        let placed: Vec<(DVec3, DVec3, bool)> = (0..mesh.vertices.len())
            .into_par_iter()
            .with_min_len(64)
            .map(|i| {
                let corner = corner_position(mesh, i);
                place_one(&field, corner, level * unit, spread)
            })
            .collect();
        let mut positions: Vec<DVec3> = placed.iter().map(|p| p.0).collect();
        let mut gradients: Vec<DVec3> = placed.iter().map(|p| p.1).collect();
        let off_level = placed.iter().filter(|p| p.2).count();
        let folds = unfold(mesh, &mut positions, &mut gradients, &field);
        let normals = normals_from_gradients(mesh, &gradients, 1e-9 * unit)?;
        let max_offset = positions
            .iter()
            .enumerate()
            .map(|(i, p)| (*p - corner_position(mesh, i)).abs().max_element())
            .fold(0.0, f64::max);
        Ok(Placement {
            positions,
            normals,
            held: HeldBack { off_level, folds },
            max_offset,
        })
    }
}

/// Vertex `i`'s corner in voxel coordinates (`k − ½`).
fn corner_position(mesh: &QuadMesh, i: usize) -> DVec3 {
    let [x, y, z] = mesh.corners[i];
    DVec3::new(f64::from(x), f64::from(y), f64::from(z)) - DVec3::splat(0.5)
}

/// One vertex: the search for the plain level, then for the curvature-corrected one
/// (module docs). Returns the position, the gradient there and whether it is off level.
fn place_one(
    field: &BlobField<'_>,
    corner: DVec3,
    level: f64,
    spread: f64,
) -> (DVec3, DVec3, bool) {
    let (lo, hi) = (corner - DVec3::splat(0.5), corner + DVec3::splat(0.5));
    let (p, s) = search(field, corner, lo, hi, level);
    let h = field.value_gradient_hessian(p);
    let g = h.gradient.length();
    let corrected = if g > 0.0 && g.is_finite() {
        let n = h.gradient / g;
        let tangential =
            h.hessian.col(0).x + h.hessian.col(1).y + h.hessian.col(2).z - n.dot(h.hessian * n);
        // The shift is a small correction: never more than a quarter of the level range.
        level + (0.5 * spread * tangential).clamp(-0.25 * level, 0.25 * level)
    } else {
        level
    };
    let (p, s) = if corrected != level {
        search(field, p, lo, hi, corrected)
    } else {
        (p, s)
    };
    let g = s.gradient.length();
    let off = !(g > 0.0 && ((s.value - corrected) / g).abs() <= LEVEL_TOLERANCE);
    let p = if p.is_finite() { p } else { corner };
    (p, s.gradient, off)
}

/// Newton steps towards `v = level` from `start`, clamped to the box `[lo, hi]` with the
/// active-set rule of the module docs.
fn search(
    field: &BlobField<'_>,
    start: DVec3,
    lo: DVec3,
    hi: DVec3,
    level: f64,
) -> (DVec3, Sample) {
    let mut p = start;
    let mut s = field.value_gradient(p);
    for _ in 0..MAX_STEPS {
        let r = level - s.value;
        let mut g = s.gradient;
        for a in 0..3 {
            let push = r * g[a];
            if (p[a] <= lo[a] && push < 0.0) || (p[a] >= hi[a] && push > 0.0) {
                g[a] = 0.0;
            }
        }
        let g2 = g.length_squared();
        if !(g2 > 0.0 && g2.is_finite()) {
            break;
        }
        let next = (p + g * (r / g2)).clamp(lo, hi);
        let moved = (next - p).length();
        p = next;
        s = field.value_gradient(p);
        if moved < STEP_TOLERANCE {
            break;
        }
    }
    (p, s)
}

/// Pulls back the vertices of quads that the placement turned over (module docs) and
/// re-evaluates their gradients; returns how many vertices were pulled back.
fn unfold(
    mesh: &QuadMesh,
    positions: &mut [DVec3],
    gradients: &mut [DVec3],
    field: &BlobField<'_>,
) -> usize {
    let mut pulled = vec![false; positions.len()];
    for round in 0..=FOLD_HALVINGS {
        let mut folding = vec![false; positions.len()];
        let mut any = false;
        for (q, s) in mesh.quads.iter().zip(&mesh.surfels) {
            let p = q.map(|v| positions[v as usize]);
            let n = (p[2] - p[0]).cross(p[3] - p[1]);
            if n.dot(s.direction.vector()) <= 0.0 {
                for &v in q {
                    folding[v as usize] = true;
                }
                any = true;
            }
        }
        if !any {
            break;
        }
        for (i, f) in folding.iter().enumerate() {
            if *f {
                let corner = corner_position(mesh, i);
                positions[i] = if round == FOLD_HALVINGS {
                    corner
                } else {
                    corner + 0.5 * (positions[i] - corner)
                };
                gradients[i] = field.value_gradient(positions[i]).gradient;
                pulled[i] = true;
            }
        }
    }
    pulled.iter().filter(|p| **p).count()
}

/// The normals `−∇v/|∇v|` of `field` at `positions` (voxel coordinates, one per vertex of
/// `mesh`), with the face average where the gradient vanishes: GMAN of any blob at
/// vertices that were moved off their corners.
pub fn field_normals(
    field: &BlobField<'_>,
    mesh: &QuadMesh,
    positions: &[DVec3],
) -> Result<VertexNormals, NormalsError> {
    let gradients: Vec<DVec3> = positions
        .par_iter()
        .with_min_len(64)
        .map(|&p| field.value_gradient(p).gradient)
        .collect();
    normals_from_gradients(mesh, &gradients, 1e-9 * field.unit_level())
}
