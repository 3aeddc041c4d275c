//! ART (Kaczmarz) and SIRT solvers for `y = A c` (theory §5).

use crate::error::ArtError;
use crate::projection_system::ProjectionSystem;
use crate::system::{Entries, LinearSystem, Order};
use rayon::prelude::*;
use std::time::Instant;

/// Largest number of iterations.
pub const MAX_ITERATIONS: usize = 100_000;

/// Solver settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    /// Relaxation λ, 0 < λ < 2.
    pub lambda: f64,
    /// Maximum number of iterations (sweeps over every equation), 1..=100000.
    pub iterations: usize,
    /// Stop early once the relative residual ‖y − Ac‖/‖y‖ is at most this.
    pub tolerance: Option<f64>,
    /// Equation order (ART only).
    pub order: Order,
}

impl Params {
    /// The thesis's voxel-data settings (theory §5): λ = 0.1, 25 iterations, spread order.
    pub fn thesis() -> Self {
        Params {
            lambda: 0.1,
            iterations: 25,
            tolerance: None,
            order: Order::Spread,
        }
    }

    /// Checks the settings: λ ∈ (0, 2), iterations in 1..=100000, tolerance ≥ 0 and finite.
    pub fn check(&self) -> Result<(), ArtError> {
        if !(self.lambda > 0.0 && self.lambda < 2.0) {
            return Err(ArtError::Relaxation(self.lambda));
        }
        if self.iterations == 0 || self.iterations > MAX_ITERATIONS {
            return Err(ArtError::BadParameter {
                name: "iterations",
                value: self.iterations.to_string(),
                rule: "must be between 1 and 100000",
            });
        }
        if let Some(t) = self.tolerance
            && !(t.is_finite() && t >= 0.0)
        {
            return Err(ArtError::BadParameter {
                name: "tolerance",
                value: t.to_string(),
                rule: "must be finite and >= 0",
            });
        }
        Ok(())
    }
}

/// What a solve did.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// Iterations run.
    pub iterations: usize,
    /// Relative residual ‖y − Ac‖/‖y‖ of the starting coefficients (‖y − Ac‖ when y = 0).
    pub initial_residual: f64,
    /// Relative residual after each iteration.
    pub residuals: Vec<f64>,
    /// Wall-clock seconds of each iteration (residual evaluation excluded).
    pub iteration_seconds: Vec<f64>,
    /// Wall-clock seconds of the whole solve.
    pub seconds: f64,
}

fn check_start<S: LinearSystem + ?Sized>(system: &S, c: &[f64]) -> Result<(), ArtError> {
    if system.measurements().is_empty() {
        return Err(ArtError::Empty("the system has no equation"));
    }
    if c.len() != system.unknowns() {
        return Err(ArtError::Length {
            what: "starting coefficients",
            dims: [system.unknowns(), 1, 1],
            expected: system.unknowns(),
            found: c.len(),
        });
    }
    if let Some(i) = c.iter().position(|v| !v.is_finite()) {
        return Err(ArtError::NonFinite {
            what: "starting coefficient",
            index: i,
            value: c[i],
        });
    }
    Ok(())
}

/// Relative residual ‖y − Ac‖/‖y‖ (the absolute ‖y − Ac‖ when y = 0), through the
/// system's [`LinearSystem::residual_parts`].
pub fn residual<S: LinearSystem + ?Sized>(system: &S, c: &[f64]) -> f64 {
    let (num, den) = system.residual_parts(c);
    if den > 0.0 {
        (num / den).sqrt()
    } else {
        num.sqrt()
    }
}

/// The iteration loop every solver shares: the initial residual, then per iteration
/// `step(c)` (timed), the residual, `observe` and the tolerance test.
pub(crate) fn iterate<S: LinearSystem + ?Sized>(
    system: &S,
    params: &Params,
    c: &mut [f64],
    mut step: impl FnMut(&mut [f64]),
    mut observe: impl FnMut(usize, &[f64]),
) -> Report {
    let start = Instant::now();
    let initial_residual = residual(system, c);
    let mut residuals = Vec::new();
    let mut iteration_seconds = Vec::new();
    for it in 1..=params.iterations {
        let t = Instant::now();
        step(c);
        iteration_seconds.push(t.elapsed().as_secs_f64());
        let r = residual(system, c);
        residuals.push(r);
        observe(it, c);
        if params.tolerance.is_some_and(|tol| r <= tol) {
            break;
        }
    }
    Report {
        iterations: residuals.len(),
        initial_residual,
        residuals,
        iteration_seconds,
        seconds: start.elapsed().as_secs_f64(),
    }
}

/// ART (Kaczmarz) exactly as theory §5 eq 3.8: for each equation i in the schedule's order,
/// `c_j ← c_j + λ (y_i − Σ_k a_ik c_k) / (Σ_k a_ik²) · a_ij` for every unknown j of the
/// row. Inactive unknowns (band restriction) enter the sum Σ_k a_ik c_k but are neither
/// updated nor counted in Σ a_ik². Equations with no active unknown are skipped.
///
/// `c` holds the starting values and receives the result. Blocks of one schedule phase
/// run in parallel; they share no unknown, so the result is deterministic and equals a
/// sequential sweep. Each iteration is the system's [`LinearSystem::art_sweep`]: row by
/// row for voxel systems, the f32 detector-cell kernel for projection systems (docs/art.md).
pub fn art<S: LinearSystem + ?Sized>(
    system: &S,
    params: &Params,
    c: &mut [f64],
) -> Result<Report, ArtError> {
    art_observed(system, params, c, |_, _| {})
}

/// [`art`], calling `observe(iteration, coefficients)` after every iteration (1-based).
pub fn art_observed<S: LinearSystem + ?Sized>(
    system: &S,
    params: &Params,
    c: &mut [f64],
    observe: impl FnMut(usize, &[f64]),
) -> Result<Report, ArtError> {
    params.check()?;
    check_start(system, c)?;
    let schedule = system.schedule(params.order);
    let lambda = params.lambda;
    Ok(iterate(
        system,
        params,
        c,
        |c| system.art_sweep(&schedule, lambda, c),
        observe,
    ))
}

/// Block-iterative reconstruction of projection data: SART (`views_per_block` = 1),
/// OS-SART (more views per block) or SIRT (every view in one block), with the views in
/// `params.order` ([`ProjectionSystem::view_blocks`]). Each block updates
/// `c_j ← c_j + λ · Σ_{i∈B} a_ij (y_i − (Ac)_i)/R_i / Σ_{i∈B} a_ij` (Andersen & Kak 1984;
/// [`ProjectionSystem::block_sweep`]): voxel-driven, parallel over blobs, so both cores
/// stay busy however small the detector. Converges for 0 < λ < 2; λ near 1 is the usual
/// choice (docs/art.md compares it with row-action ART). `views_per_block` must be at
/// least 1.
pub fn sart(
    system: &ProjectionSystem,
    params: &Params,
    views_per_block: usize,
    c: &mut [f64],
) -> Result<Report, ArtError> {
    sart_observed(system, params, views_per_block, c, |_, _| {})
}

/// [`sart`], calling `observe(iteration, coefficients)` after every iteration (1-based).
pub fn sart_observed(
    system: &ProjectionSystem,
    params: &Params,
    views_per_block: usize,
    c: &mut [f64],
    observe: impl FnMut(usize, &[f64]),
) -> Result<Report, ArtError> {
    params.check()?;
    check_start(system, c)?;
    if views_per_block == 0 {
        return Err(ArtError::BadParameter {
            name: "views per block",
            value: "0".into(),
            rule: "a block holds at least one view",
        });
    }
    let blocks = system.view_blocks(params.order, views_per_block);
    let lambda = params.lambda;
    Ok(iterate(
        system,
        params,
        c,
        |c| system.block_sweep(&blocks, lambda, c),
        observe,
    ))
}

/// SIRT (simultaneous iterative reconstruction): every iteration updates all active
/// unknowns at once, `c_j ← c_j + λ / C_j · Σ_i a_ij (y_i − (Ac)_i) / R_i`, with row sums
/// `R_i = Σ_j a_ij` and column sums `C_j = Σ_i a_ij`. Converges for 0 < λ < 2 to a
/// weighted least-squares solution, more slowly than ART per iteration but fully parallel.
/// `params.order` is not used.
pub fn sirt<S: LinearSystem + ?Sized>(
    system: &S,
    params: &Params,
    c: &mut [f64],
) -> Result<Report, ArtError> {
    sirt_observed(system, params, c, |_, _| {})
}

/// [`sirt`], calling `observe(iteration, coefficients)` after every iteration (1-based).
pub fn sirt_observed<S: LinearSystem + ?Sized>(
    system: &S,
    params: &Params,
    c: &mut [f64],
    observe: impl FnMut(usize, &[f64]),
) -> Result<Report, ArtError> {
    params.check()?;
    check_start(system, c)?;
    let lambda = params.lambda;
    // Row and column sums for the generic path, made on first use.
    let mut sums: Option<(Vec<f64>, Vec<f64>)> = None;
    Ok(iterate(
        system,
        params,
        c,
        |c| {
            if !system.simultaneous_sweep(lambda, c) {
                let (row_sums, col_sums) = sums.get_or_insert_with(|| sirt_sums(system));
                sirt_sweep_by_rows(system, row_sums, col_sums, lambda, c);
            }
        },
        observe,
    ))
}

/// Row sums `R_i = Σ_j a_ij` and column sums `C_j = Σ_i a_ij` (0 for inactive unknowns).
fn sirt_sums<S: LinearSystem + ?Sized>(system: &S) -> (Vec<f64>, Vec<f64>) {
    let y = system.measurements();
    let row_sums: Vec<f64> = (0..y.len())
        .into_par_iter()
        .map_init(Entries::new, |buf, i| {
            system.row(i, buf);
            buf.iter().map(|e| e.1).sum()
        })
        .collect();
    let col_sums: Vec<f64> = (0..system.unknowns())
        .into_par_iter()
        .map_init(Entries::new, |buf, j| {
            if !system.is_active(j) {
                return 0.0;
            }
            system.column(j, buf);
            buf.iter().map(|e| e.1).sum()
        })
        .collect();
    (row_sums, col_sums)
}

/// One SIRT update through rows and columns.
fn sirt_sweep_by_rows<S: LinearSystem + ?Sized>(
    system: &S,
    row_sums: &[f64],
    col_sums: &[f64],
    lambda: f64,
    c: &mut [f64],
) {
    let y = system.measurements();
    let scaled: Vec<f64> = (0..y.len())
        .into_par_iter()
        .map_init(Entries::new, |buf, i| {
            if row_sums[i] <= 0.0 {
                return 0.0;
            }
            system.row(i, buf);
            let ac: f64 = buf.iter().map(|&(j, a)| a * c[j as usize]).sum();
            (y[i] - ac) / row_sums[i]
        })
        .collect();
    c.par_iter_mut()
        .enumerate()
        .for_each_init(Entries::new, |buf, (j, cj)| {
            if col_sums[j] <= 0.0 {
                return;
            }
            system.column(j, buf);
            let back: f64 = buf.iter().map(|&(i, a)| a * scaled[i as usize]).sum();
            *cj += lambda * back / col_sums[j];
        });
}
