//! Sub-voxel vertex placement (theory §4.6): each vertex of a tracked surface moves from
//! its voxel corner onto the level set of a blob expansion of the voxels, inside its own
//! cell, and gets the normal of that same field there.
//!
//! **The field.** `v(x) = Σ_j c_j b(|x − p_j|)` ([`BlobField`]): GMAN's expansion with one
//! blob per voxel centre. For gray levels the blob is wider than the thesis's α = 30.25:
//! α = [`GRAY_ALPHA`] = 60 (radius 9.61 from the cubic relation). It smooths away the
//! ripple that partial-volume levels leave on surfaces near an axis plane, so on the
//! D = 101 torus its normals at the placed vertices have a mean error of 0.14° and a p95
//! of 0.44° (0.34° and 1.20° with α = 35), and its vertices lie 0.009 voxel from the
//! surface on average (0.017), for 2.7 times the kernel's pairs (docs/surface.md). Where a
//! part is too thin for it — its level does not reach the vertex's cell, or its curvature
//! correction stops being small, σ²√(κ₁² + κ₂²) > [`THIN_CURVATURE`] — the vertex is placed
//! again with α = [`GRAY_THIN_ALPHA`] = 35 ([`SubVoxel::with_thin_parts`],
//! [`Placement::thin_parts`]). For a binary indicator the blob is wider still,
//! α = [`BINARY_ALPHA`], a = [`BINARY_WIDE_A`], with a = [`BINARY_A`] at thin parts,
//! because the 0/1 staircase needs more smoothing than partial-volume gray levels before
//! its level sets lose their terraces. Label maps ([`SubVoxel::place_between`]) use the
//! thin-part blob everywhere, so that both sides of a shared boundary agree.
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
//! **The model.** Value, gradient and Hessian of v at the corner ([`JetKernel`], a fixed
//! kernel like GMAN's) give its quadratic Taylor model
//! `v(k + δ) ≈ v + ∇v·δ + ½ δᵀHδ` with gradient `∇v + Hδ`; over the half voxel a vertex
//! moves, its gradient points within 0.06° of the exact expansion's on average (0.33° at
//! the 95th percentile on a D = 41 torus; crates/luz-normals/tests/placement.rs compares it with the exact
//! sum of [`BlobField`]), at the cost of one kernel pass instead of a sum per Newton step.
//!
//! **The search.** From the corner, Newton steps on the model along its gradient,
//! `x ← x + (L − v) ∇v / |∇v|²`, clamped to the vertex's cell: the cube `[k − 1, k]³`
//! spanned by the eight voxel centres around corner k. A gradient component that would push the point further out of
//! a face it already touches is dropped (an active set), so the search slides along the
//! face. The curvature of the level set is taken once, from the Hessian at the corner
//! (it changes little over half a voxel); the level it corrects is re-evaluated with the
//! gradient at every step.
//!
//! **What is held back.**
//! * *off level*: the level set does not meet the cell along the search (a structure
//!   thinner than the blob, whose smoothed values no longer reach the threshold; a corner
//!   the tracked surface and the gray level disagree on). On gray levels the vertex goes
//!   to the mean of the points where the voxel values themselves cross the threshold along
//!   its cell's twelve edges (linear between the voxel centres: the surface-nets vertex
//!   without smoothing), which lies in the cell, with the model's normal there. On a 0/1
//!   indicator those crossings are edge midpoints, the staircase itself, so the vertex
//!   stays where the search stopped, the point of its cell nearest the level set.
//! * *folds*: a vertex whose move would turn one of its quads over (neither diagonal cut
//!   giving two triangles that face the quad's outward axis) is pulled back towards its
//!   corner, by halves, and to the corner itself after three halvings. Where only one cut
//!   works, [`QuadMesh::fan_quads`] gives writers and renderers that one.
//!
//! Cells of different vertices overlap only on their faces, so the two sides of a sheet
//! one voxel thick can meet on the plane of its voxel centres but never cross. Topology is
//! untouched: the quads and their vertex indices stay as tracked.
//!
//! **Label maps** ([`SubVoxel::place_between`]). One label's field is `f = v_A − v_B`, B
//! being what lies outside the vertex (another label, or the background as `C − v_U`, U the
//! union of all labels, C = ∫b), on the level 0 with the same correction. Two labels that
//! share a boundary then solve the same equation from both sides (`f_B = −f_A`), so their
//! shared vertices are placed alike. A single object is the case `f = 2v − C`.

use crate::error::NormalsError;
use crate::estimator::{VertexNormals, check_mesh};
use crate::field::BlobField;
use crate::gman::GMAN_ORDER;
use crate::gradient::normals_from_gradients;
use crate::jet::{Jet, JetKernel};
use crate::source::Source;
use glam::DVec3;
use luz_blob::{Blob, Grid, params};
use luz_surface::{QuadMesh, fan_faces_out};
use rayon::prelude::*;

/// Taper α of the blob that places the vertices of a gray-level volume; its radius comes
/// from the cubic relation (theory §2): a = 9.6139.
pub const GRAY_ALPHA: f64 = 60.0;
/// Taper α of the narrower blob tried on gray levels where the level set of the
/// [`GRAY_ALPHA`] blob does not reach a vertex's cell (thin parts): a = 5.6804.
pub const GRAY_THIN_ALPHA: f64 = 35.0;
/// Taper α of the blob that places the vertices of a binary volume.
pub const BINARY_ALPHA: f64 = 6.0;
/// Radius a (voxels) of the blob that places the vertices of a binary volume where it is
/// thick enough: α = [`BINARY_ALPHA`], a = 8.
pub const BINARY_WIDE_A: f64 = 8.0;
/// Radius a (voxels) of the blob that places the vertices of a binary volume.
pub const BINARY_A: f64 = 6.0;

/// Largest σ²·√(κ₁² + κ₂²) (blob spread times curvature) at which [`SubVoxel::with_thin_parts`]
/// trusts the main blob's curvature-corrected level; beyond it the narrower blob places
/// the vertex. The correction's neglected terms grow with the square of this number.
pub const THIN_CURVATURE: f64 = 0.35;

/// Most Newton steps of one search.
const MAX_STEPS: usize = 12;
/// A search stops once its step is shorter than this (voxels).
const STEP_TOLERANCE: f64 = 1e-4;
/// A placed vertex is *off level* when its field value is further than this (voxels,
/// through the gradient) from the level.
const LEVEL_TOLERANCE: f64 = 1e-3;
/// Halvings of a folding vertex's move before it goes back to its corner.
const FOLD_HALVINGS: usize = 3;
/// Rounds of the fold guard: the halvings, then rounds that send what still folds to its
/// corner (bounded, so that a vertex's position depends on a bounded neighbourhood).
pub const FOLD_ROUNDS: usize = FOLD_HALVINGS + 3;

/// The sub-voxel placement step (module docs): its blob and whether the values it reads
/// are partial-volume gray levels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SubVoxel {
    blob: Blob,
    partial_volume: bool,
    /// A narrower blob tried where `blob`'s level set does not reach a vertex's cell.
    thin: Option<Blob>,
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
    /// Vertices placed with the narrower blob for thin parts ([`SubVoxel::with_thin_parts`])
    /// because the level set of the main blob did not reach their cells.
    pub thin_parts: usize,
    /// The largest distance (voxels) of a vertex from its corner, per axis: at most ½.
    pub max_offset: f64,
    /// The blob of the field the vertices were placed on.
    pub blob: Blob,
    /// The narrower blob that placed the thin parts, if one was tried.
    pub thin_blob: Option<Blob>,
}

impl Placement {
    /// The placement's name with its blobs, e.g.
    /// `subvoxel(alpha=60.0000, a=9.6139; thin parts alpha=35.0000, a=5.6804)`.
    pub fn name(&self) -> String {
        subvoxel_name(&self.blob, self.thin_blob.as_ref())
    }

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
            thin: None,
        }
    }

    /// The same placement that, at the vertices whose cell the level set of its own blob
    /// does not reach (parts thinner than that blob can see), tries again with the
    /// narrower `thin` blob before holding them back ([`SubVoxel::place`] only; a label
    /// keeps one blob so that both sides of a shared boundary agree).
    pub fn with_thin_parts(self, thin: Blob) -> Self {
        SubVoxel {
            thin: Some(thin),
            ..self
        }
    }

    /// The narrower blob for thin parts, if any.
    pub fn thin_blob(&self) -> Option<&Blob> {
        self.thin.as_ref()
    }

    /// The placement luz uses for `source`: GMAN's thesis blob on gray levels, the wider
    /// binary blob on an indicator (module docs).
    pub fn for_source(source: &Source<'_>) -> Result<Self, NormalsError> {
        Ok(if source.is_gray() {
            let blob = |alpha: f64| -> Result<Blob, NormalsError> {
                let a = params::a_for(Grid::Cubic, 1.0, alpha, GMAN_ORDER)?;
                Ok(Blob::new(GMAN_ORDER, alpha, a)?)
            };
            SubVoxel::new(blob(GRAY_ALPHA)?, true).with_thin_parts(blob(GRAY_THIN_ALPHA)?)
        } else {
            SubVoxel::new(Blob::new(GMAN_ORDER, BINARY_ALPHA, BINARY_WIDE_A)?, false)
                .with_thin_parts(Blob::new(GMAN_ORDER, BINARY_ALPHA, BINARY_A)?)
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

    /// A short name with the parameters, e.g. `subvoxel(alpha=6.0000, a=6.0000)`.
    pub fn name(&self) -> String {
        subvoxel_name(&self.blob, self.thin.as_ref())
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
        check_level(level)?;
        let (jets, searched) = self.search_plain(source, mesh, level)?;
        self.place_on(mesh, jets, searched, (source, level))
    }

    /// The normals of this placement's field at the vertices of `mesh` where they are now
    /// (a surface placed on `source` at the normalised `level`, or any mesh tracked on its
    /// grid): the gradient of the quadratic model of the blob that places each vertex —
    /// the narrower one at thin parts, decided as [`SubVoxel::place`] decides — at the
    /// vertex. On the surface `place` made from the same source and level these are its
    /// normals (to the rounding of the vertices' world coordinates).
    pub fn normals_at(
        &self,
        source: &Source<'_>,
        mesh: &QuadMesh,
        level: f64,
    ) -> Result<VertexNormals, NormalsError> {
        check_mesh(mesh, source.dims())?;
        check_level(level)?;
        let (jets, _) = self.search_plain(source, mesh, level)?;
        let gradients: Vec<DVec3> = jets
            .iter()
            .enumerate()
            .map(|(i, jet)| {
                let corner = corner_position(mesh, i);
                let p = (mesh.vertices[i] - mesh.origin) / mesh.spacing;
                model(jet, p - corner).1
            })
            .collect();
        normals_from_gradients(mesh, &gradients, 1e-9 * self.blob.integral())
    }

    /// The jets at `mesh`'s corners and the search's result for the plain (one-object)
    /// field of `source` at the normalised `level`, with the thin-part retry: the jets of
    /// the blob that places each vertex, and how many the narrower blob placed.
    fn search_plain(
        &self,
        source: &Source<'_>,
        mesh: &QuadMesh,
        level: f64,
    ) -> Result<(Vec<Jet>, Searched), NormalsError> {
        let mut jets = JetKernel::new(&self.blob)?.jets(source.field(), source.dims(), mesh);
        let mut searched = self.search(mesh, &jets, level * self.blob.integral(), &self.blob);
        if let Some(thin) = &self.thin {
            // The vertices out of the wide level's reach, or so curved for its width that
            // its first-order correction stops being small, again with the narrow blob.
            let s = self.spread(&self.blob);
            let off: Vec<usize> = (0..jets.len())
                .filter(|&i| searched.placed[i].2 || s * curvedness(&jets[i]) > THIN_CURVATURE)
                .collect();
            let corners: Vec<[i32; 3]> = off.iter().map(|&i| mesh.corners[i]).collect();
            let narrow = JetKernel::new(thin)?.jets_at(source.field(), source.dims(), &corners);
            let (unit, s) = (thin.integral(), self.spread(thin));
            for (&i, jet) in off.iter().zip(narrow) {
                let again = place_one(&jet, corner_position(mesh, i), level * unit, unit, s);
                if !again.2 {
                    searched.placed[i] = again;
                    jets[i] = jet;
                    searched.thin_parts += 1;
                }
            }
            searched.thin_tried = true;
        }
        Ok((jets, searched))
    }

    /// σ² of the curvature correction for `blob`: its spread, plus 1/12 for partial-volume
    /// gray levels.
    fn spread(&self, blob: &Blob) -> f64 {
        crate::field::spread(blob) + if self.partial_volume { 1.0 / 12.0 } else { 0.0 }
    }

    /// The Newton search of every vertex on the jets of `blob`'s field at the corners,
    /// towards the level `level` (module docs).
    fn search(&self, mesh: &QuadMesh, jets: &[Jet], level: f64, blob: &Blob) -> Searched {
        let (unit, s) = (blob.integral(), self.spread(blob));
        let placed = jets
            .par_iter()
            .enumerate()
            .with_min_len(256)
            .map(|(i, jet)| place_one(jet, corner_position(mesh, i), level, unit, s))
            .collect();
        Searched {
            placed,
            thin_parts: 0,
            thin_tried: false,
        }
    }

    /// Places the vertices of one label's surface between that label and the labels it
    /// meets, so that a boundary two labels share is placed alike from both sides
    /// (module docs, "Label maps"). `inside` is the label's indicator; each competitor is
    /// the indicator of what lies outside at a list of vertices (another label, or the
    /// union of all labels standing for the background as `C − v`); vertices on no list
    /// face the background of a plain object (the complement of `inside`). One blob
    /// places every vertex, the narrower one when the placement has two
    /// ([`SubVoxel::with_thin_parts`]): label maps are full of thin parts, and a boundary
    /// placed with two blobs would differ between its two sides.
    pub fn place_between(
        &self,
        inside: &Source<'_>,
        competitors: &[Competitor<'_>],
        mesh: &QuadMesh,
    ) -> Result<Placement, NormalsError> {
        SubVoxel::new(self.thin.unwrap_or(self.blob), self.partial_volume).place_between_one_blob(
            inside,
            competitors,
            mesh,
        )
    }

    /// [`SubVoxel::place_between`] with this placement's own blob.
    fn place_between_one_blob(
        &self,
        inside: &Source<'_>,
        competitors: &[Competitor<'_>],
        mesh: &QuadMesh,
    ) -> Result<Placement, NormalsError> {
        check_mesh(mesh, inside.dims())?;
        let kernel = JetKernel::new(&self.blob)?;
        let unit = self.blob.integral();
        // f = v_in − v_out, with v_out = C − v_in where nothing else is said.
        let mut jets: Vec<Jet> = kernel
            .jets(inside.field(), inside.dims(), mesh)
            .into_iter()
            .map(|j| Jet {
                value: 2.0 * j.value - unit,
                gradient: 2.0 * j.gradient,
                hessian: 2.0 * j.hessian,
            })
            .collect();
        for c in competitors {
            check_mesh(mesh, c.source.dims())?;
            let corners: Vec<[i32; 3]> = c
                .vertices
                .iter()
                .map(|&i| mesh.corners.get(i as usize).copied())
                .collect::<Option<_>>()
                .ok_or(NormalsError::BadParameter {
                    name: "competitor vertex",
                    value: format!("{} vertices listed", c.vertices.len()),
                    rule: "every listed vertex must be a vertex of the mesh",
                })?;
            let theirs = kernel.jets_at(c.source.field(), c.source.dims(), &corners);
            for (&i, t) in c.vertices.iter().zip(theirs) {
                let j = &mut jets[i as usize];
                // Undo the complement: v_in = (f + C) / 2, then f = v_in − v_out (or, for
                // the background, v_in − (C − v_union)).
                let (v, g, h) = (0.5 * (j.value + unit), 0.5 * j.gradient, 0.5 * j.hessian);
                let sign = if c.background { -1.0 } else { 1.0 };
                let constant = if c.background { unit } else { 0.0 };
                *j = Jet {
                    value: v - (constant + sign * t.value),
                    gradient: g - sign * t.gradient,
                    hessian: h - sign * t.hessian,
                };
            }
        }
        let searched = self.search(mesh, &jets, 0.0, &self.blob);
        self.place_on(mesh, jets, searched, (inside, 0.5))
    }

    /// The placement from the jets of a field f at the corners and the search's result
    /// on them (the fold guard, the normals). `raw` is the source and normalised level
    /// whose edge crossings place the vertices the level set does not reach (module docs,
    /// "What is held back").
    fn place_on(
        &self,
        mesh: &QuadMesh,
        jets: Vec<Jet>,
        searched: Searched,
        raw: (&Source<'_>, f64),
    ) -> Result<Placement, NormalsError> {
        let unit = self.blob.integral();
        let Searched {
            placed,
            thin_parts,
            thin_tried,
        } = searched;
        let mut positions: Vec<DVec3> = placed.iter().map(|p| p.0).collect();
        let mut gradients: Vec<DVec3> = placed.iter().map(|p| p.1).collect();
        let off_level = placed.iter().filter(|p| p.2).count();
        let (source, raw_level) = raw;
        // Gray levels only: the crossings of a 0/1 indicator are edge midpoints, the
        // staircase itself, farther from the surface than where the search stopped.
        let crossings = source.is_gray();
        for (i, p) in placed.iter().enumerate().filter(|(_, p)| p.2 && crossings) {
            if let Some(x) = edge_crossings(source, mesh.corners[i], raw_level) {
                positions[i] = x;
                gradients[i] = model(&jets[i], x - corner_position(mesh, i)).1;
            } else {
                positions[i] = p.0;
            }
        }
        let folds = unfold(mesh, &mut positions, &mut gradients, &jets);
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
            thin_parts,
            max_offset,
            blob: self.blob,
            thin_blob: if thin_tried { self.thin } else { None },
        })
    }
}

/// Fails unless the normalised iso-level lies strictly between 0 and 1.
fn check_level(level: f64) -> Result<(), NormalsError> {
    if level > 0.0 && level < 1.0 {
        Ok(())
    } else {
        Err(NormalsError::BadParameter {
            name: "level",
            value: level.to_string(),
            rule: "the normalised iso-level must lie strictly between 0 and 1",
        })
    }
}

/// What the Newton search gave: per vertex the position, the gradient there and whether
/// it is off level; how many vertices the thin-part blob placed, and whether it was tried.
struct Searched {
    placed: Vec<(DVec3, DVec3, bool)>,
    thin_parts: usize,
    thin_tried: bool,
}

/// What lies outside a label's surface at some of its vertices (see
/// [`SubVoxel::place_between`]).
#[derive(Debug, Clone)]
pub struct Competitor<'a> {
    /// The indicator of the other label, or of the union of all labels for the
    /// background.
    pub source: Source<'a>,
    /// Whether `source` is the union of all labels, standing for the background.
    pub background: bool,
    /// The vertices (indices into the mesh) where it is the other side.
    pub vertices: Vec<u32>,
}

/// `subvoxel(alpha=…, a=…)`, with `; thin parts alpha=…, a=…` when a thin blob is tried.
fn subvoxel_name(blob: &Blob, thin: Option<&Blob>) -> String {
    let thin = thin
        .map(|t| format!("; thin parts alpha={:.4}, a={:.4}", t.alpha(), t.a()))
        .unwrap_or_default();
    format!(
        "subvoxel(alpha={:.4}, a={:.4}{thin})",
        blob.alpha(),
        blob.a()
    )
}

/// Vertex `i`'s corner in voxel coordinates (`k − ½`).
fn corner_position(mesh: &QuadMesh, i: usize) -> DVec3 {
    let [x, y, z] = mesh.corners[i];
    DVec3::new(f64::from(x), f64::from(y), f64::from(z)) - DVec3::splat(0.5)
}

/// The quadratic model of the field around a corner, from its jet: value and gradient at
/// the offset `d` from the corner.
fn model(jet: &Jet, d: DVec3) -> (f64, DVec3) {
    let hd = jet.hessian * d;
    (
        jet.value + jet.gradient.dot(d) + 0.5 * d.dot(hd),
        jet.gradient + hd,
    )
}

/// κ₁ + κ₂ of the level set through the corner, from its jet: with n̂ = ∇v/|∇v|,
/// `Δ_T v = tr H − n̂ᵀHn̂ = −|∇v| (κ₁ + κ₂)`; 0 where the gradient vanishes.
fn mean_curvature(jet: &Jet) -> f64 {
    let g = jet.gradient.length();
    if g > 0.0 && g.is_finite() {
        let n = jet.gradient / g;
        let h = jet.hessian;
        -(h.col(0).x + h.col(1).y + h.col(2).z - n.dot(h * n)) / g
    } else {
        0.0
    }
}

/// √(κ₁² + κ₂²) of the level set through the corner, from its jet: the Frobenius norm of
/// the tangential Hessian P H P / |∇v| (P = I − n̂n̂ᵀ), ‖PHP‖² = ‖H‖² − 2‖Hn̂‖² + (n̂ᵀHn̂)².
/// Unlike κ₁ + κ₂ it does not vanish on a saddle (the inner side of a thin torus); 0 where
/// the gradient vanishes.
fn curvedness(jet: &Jet) -> f64 {
    let g = jet.gradient.length();
    if !(g > 0.0 && g.is_finite()) {
        return 0.0;
    }
    let n = jet.gradient / g;
    let h = jet.hessian;
    let hn = h * n;
    let frobenius2 =
        h.col(0).length_squared() + h.col(1).length_squared() + h.col(2).length_squared();
    (frobenius2 - 2.0 * hn.length_squared() + n.dot(hn).powi(2))
        .max(0.0)
        .sqrt()
        / g
}

/// One vertex (module docs): the curvature κ₁ + κ₂ of the level set through the corner,
/// from the Hessian there, then Newton steps on the corner's quadratic model to the
/// corrected level `L − σ² (κ₁ + κ₂) |∇v| / 2`, with |∇v| taken afresh at every step.
/// Returns the position, the gradient there and whether it is off level.
fn place_one(jet: &Jet, corner: DVec3, level: f64, unit: f64, spread: f64) -> (DVec3, DVec3, bool) {
    let (lo, hi) = (corner - DVec3::splat(0.5), corner + DVec3::splat(0.5));
    let curvature = mean_curvature(jet);
    // The shift is a small correction: never more than an eighth of the unit level.
    let bound = 0.125 * unit;
    let target = |gradient: DVec3| {
        level - (0.5 * spread * curvature * gradient.length()).clamp(-bound, bound)
    };
    let mut p = corner;
    let (mut v, mut grad) = (jet.value, jet.gradient);
    for _ in 0..MAX_STEPS {
        let r = target(grad) - v;
        let mut step = grad;
        for a in 0..3 {
            let push = r * step[a];
            if (p[a] <= lo[a] && push < 0.0) || (p[a] >= hi[a] && push > 0.0) {
                step[a] = 0.0;
            }
        }
        let g2 = step.length_squared();
        if !(g2 > 0.0 && g2.is_finite()) {
            break;
        }
        let next = (p + step * (r / g2)).clamp(lo, hi);
        let moved = (next - p).length();
        p = next;
        (v, grad) = model(jet, p - corner);
        if moved < STEP_TOLERANCE {
            break;
        }
    }
    let g = grad.length();
    let off = !(g > 0.0 && ((v - target(grad)) / g).abs() <= LEVEL_TOLERANCE);
    if p.is_finite() && grad.is_finite() {
        (p, grad, off)
    } else {
        (corner, jet.gradient, true)
    }
}

/// The mean of the points where the normalised voxel values cross `level` along the
/// twelve edges of the cell of corner `k` (linear between the voxel centres; outside the
/// volume is background): the vertex of surface nets without smoothing, inside the cell
/// by construction. `None` if no edge crosses.
fn edge_crossings(source: &Source<'_>, k: [i32; 3], level: f64) -> Option<DVec3> {
    let base = [k[0] - 1, k[1] - 1, k[2] - 1].map(i64::from);
    let value = |b: usize| {
        let o = [b & 1, (b >> 1) & 1, b >> 2].map(|t| t as i64);
        source.value(base[0] + o[0], base[1] + o[1], base[2] + o[2])
    };
    let values: [f64; 8] = std::array::from_fn(value);
    let mut sum = DVec3::ZERO;
    let mut count = 0;
    for a in 0..8usize {
        for axis in 0..3 {
            let b = a | (1 << axis);
            if b == a {
                continue;
            }
            let (va, vb) = (values[a], values[b]);
            if (va >= level) != (vb >= level) {
                let t = ((level - va) / (vb - va)).clamp(0.0, 1.0);
                let pa = DVec3::new((a & 1) as f64, ((a >> 1) & 1) as f64, (a >> 2) as f64);
                let mut p = pa;
                p[axis] += t;
                sum += p;
                count += 1;
            }
        }
    }
    (count > 0).then(|| {
        DVec3::new(base[0] as f64, base[1] as f64, base[2] as f64) + sum / f64::from(count)
    })
}

/// Pulls back the vertices of quads that the placement turned over (module docs) and
/// re-evaluates their gradients; returns how many vertices were pulled back.
fn unfold(
    mesh: &QuadMesh,
    positions: &mut [DVec3],
    gradients: &mut [DVec3],
    jets: &[Jet],
) -> usize {
    let mut pulled = vec![false; positions.len()];
    let folding = |positions: &[DVec3]| -> Vec<bool> {
        let mut f = vec![false; positions.len()];
        for (q, s) in mesh.quads.iter().zip(&mesh.surfels) {
            if turned_over(q.map(|v| positions[v as usize]), s.direction.vector()) {
                for &v in q {
                    f[v as usize] = true;
                }
            }
        }
        f
    };
    // Halve the moves of the vertices of turned-over quads, then send what still turns a
    // quad over to its corner (a quad with all four vertices on their corners is a unit
    // square facing out).
    for round in 0..FOLD_ROUNDS {
        let f = folding(positions);
        if !f.iter().any(|&x| x) {
            break;
        }
        for (i, _) in f.iter().enumerate().filter(|(_, x)| **x) {
            let corner = corner_position(mesh, i);
            positions[i] = if round < FOLD_HALVINGS {
                corner + 0.5 * (positions[i] - corner)
            } else {
                corner
            };
            gradients[i] = model(&jets[i], positions[i] - corner).1;
            pulled[i] = true;
        }
    }
    pulled.iter().filter(|p| **p).count()
}

/// Whether the quad `p` (counter-clockwise seen from outside) is turned over: neither of
/// its two diagonal cuts gives two triangles facing its outward axis `out`.
/// [`QuadMesh::fan_quads`] hands writers and renderers the cut that does.
fn turned_over(p: [DVec3; 4], out: DVec3) -> bool {
    !(fan_faces_out(p, out, 0) || fan_faces_out(p, out, 1))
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
