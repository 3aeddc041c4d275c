//! Fitting blob coefficients on the bcc lattice (theory §5): from the voxels of a
//! [`Dataset`], from parallel-beam projections (exact chords of a phantom, the volume
//! traversed, or projections the caller measured), by ART or SIRT, with the lattice
//! smoothing that SMAN needs afterwards (docs/art.md).

use crate::dataset::Dataset;
use crate::error::{PipelineError, Result};
use glam::DVec3;
use luz_art::{
    Band, BccGrid, Coefficients, LinearSystem, Order, ParallelBeam, Params, ProjectionSystem,
    Projections, Report, Smoothing, VoxelData, VoxelSystem, hemisphere_directions,
};
use luz_normals::Sman;
use luz_surface::PhantomShape;
use std::time::Instant;

/// Where the coefficients are fitted from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FitSource {
    /// The voxel values (binary, or gray levels).
    Voxels,
    /// Parallel-beam projections: exact chords of a phantom, or the volume traversed.
    Projections,
}

/// The iterative solver.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Solver {
    /// Kaczmarz ART, one equation at a time (theory §5 eq 3.8).
    Art,
    /// Simultaneous iterative reconstruction.
    Sirt,
    /// Block-iterative SART over blocks of `views_per_block` views (1: SART, more:
    /// OS-SART); projections only (docs/art.md).
    Sart {
        /// Views per block (≥ 1).
        views_per_block: usize,
    },
}

/// Everything a fit can be told: the data, the solver and its parameters, the band of
/// unknowns and the smoothing before SMAN.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitSettings {
    /// Data source.
    pub source: FitSource,
    /// Projection directions (hemisphere, quasi-uniform), for [`FitSource::Projections`].
    pub projections: usize,
    /// Detector width = height in unit pixels; `None`: the volume's largest side + 8.
    pub detector: Option<usize>,
    /// Solver parameters: λ, iterations, tolerance, equation order.
    pub params: Params,
    /// Solver.
    pub solver: Solver,
    /// Voxel source: half-width (voxels) of the band around the surface that is solved
    /// for; 0 = every voxel ("model no more than a scene needs").
    pub band: usize,
    /// Radius R of the lattice smoothing applied before SMAN; 0 = none.
    pub smooth: f64,
}

impl FitSettings {
    /// Band half-width of the voxel fits of the thesis's experiments.
    pub const DEFAULT_BAND: usize = 6;
    /// The thesis's voxel fit (theory §5): λ = 0.1, spread order, `iterations` sweeps over a
    /// band of `band` voxels, then the default smoothing.
    pub fn voxels(band: usize, iterations: usize) -> Self {
        FitSettings {
            source: FitSource::Voxels,
            projections: 0,
            detector: None,
            params: Params {
                lambda: 0.1,
                iterations,
                tolerance: None,
                order: Order::Spread,
            },
            solver: Solver::Art,
            band,
            smooth: default_smoothing(iterations),
        }
    }

    /// A fit to `views` parallel-beam projections: λ = 0.5, spread order, `iterations`
    /// sweeps, the whole lattice, the default smoothing.
    pub fn projections(views: usize, iterations: usize) -> Self {
        FitSettings {
            source: FitSource::Projections,
            projections: views,
            detector: None,
            params: Params {
                lambda: 0.5,
                iterations,
                tolerance: None,
                order: Order::Spread,
            },
            solver: Solver::Art,
            band: 0,
            smooth: Smoothing::DEFAULT_RADIUS,
        }
    }

    /// The smoothing kernel these settings ask for (`None` for radius 0); a bad radius is
    /// an error here, before any work.
    pub fn smoothing(&self) -> Result<Option<Smoothing>> {
        if self.smooth == 0.0 {
            return Ok(None);
        }
        Ok(Some(Smoothing::new(
            self.smooth,
            luz_normals::sman::SMAN_SPACING,
        )?))
    }
}

/// The default smoothing radius (docs/art.md "Smoothing"): none for the weighted average
/// alone, which is already a blob-weighted smoothing of the voxels; R = 4 after ART
/// iterations, which sharpen the fit.
pub fn default_smoothing(iterations: usize) -> f64 {
    if iterations == 0 {
        0.0
    } else {
        Smoothing::DEFAULT_RADIUS
    }
}

/// A finished fit: coefficients, the solver's report and what the system held.
pub struct Fit {
    /// Coefficients on the bcc lattice, as solved (not smoothed).
    pub coefficients: Coefficients,
    /// Residual history and timings.
    pub report: Report,
    /// Unknowns solved for.
    pub active: usize,
    /// Equations.
    pub equations: usize,
    /// Seconds for data and system set-up (projections, band, initialisation).
    pub setup_seconds: f64,
    /// The smoothing applied before SMAN, if any.
    pub smoothing: Option<Smoothing>,
}

impl Fit {
    /// The coefficients SMAN uses: smoothed over the whole lattice when a smoothing is set
    /// (what `luz art --out` writes).
    pub fn smoothed(&self) -> Coefficients {
        match &self.smoothing {
            Some(k) => k.apply(&self.coefficients),
            None => self.coefficients.clone(),
        }
    }
}

/// The bcc lattice (Δβ = 1/√2) covering a volume of `dims` voxels and one SMAN blob radius
/// around it, in voxel coordinates.
pub fn lattice_for(dims: [usize; 3]) -> Result<BccGrid> {
    let [nx, ny, nz] = dims;
    let a = Sman::thesis_blob().a();
    Ok(BccGrid::covering(
        DVec3::splat(-a),
        DVec3::new(nx as f64, ny as f64, nz as f64) - 1.0 + a,
        luz_normals::sman::SMAN_SPACING,
    )?)
}

/// The phantom's solid for exact projections, in the voxel coordinates of its volume
/// (`None` for a volume file).
pub fn exact_solid(data: &Dataset) -> Result<Option<Box<dyn luz_art::Solid>>> {
    let (Some(shape), Some(centre)) = (data.shape()?, data.phantom_centre()) else {
        return Ok(None);
    };
    Ok(Some(match shape {
        PhantomShape::Ball(b) => Box::new(luz_art::solid::Ball::new(centre, b.radius)?),
        PhantomShape::Torus(t) => Box::new(luz_art::solid::Torus::new(centre, t.major, t.minor)?),
    }))
}

/// The parallel beam of `settings` around a volume of `dims` voxels: quasi-uniform
/// hemisphere directions, a square detector of unit pixels centred on the volume.
pub fn beam_for(dims: [usize; 3], settings: &FitSettings) -> Result<ParallelBeam> {
    let [nx, ny, nz] = dims;
    let side = settings.detector.unwrap_or(nx.max(ny).max(nz) + 8);
    let centre = DVec3::new(nx as f64 - 1.0, ny as f64 - 1.0, nz as f64 - 1.0) / 2.0;
    Ok(ParallelBeam::new(
        hemisphere_directions(settings.projections)?,
        side,
        side,
        1.0,
        centre,
    )?)
}

/// Fits coefficients to `data` as `settings` say, calling `observe(iteration, c)` after
/// each iteration. Projections of a phantom are its exact chords; of a volume file, the
/// volume traversed.
pub fn fit(
    data: &Dataset,
    settings: &FitSettings,
    observe: impl FnMut(usize, &[f64]),
) -> Result<Fit> {
    let smoothing = settings.smoothing()?;
    let grid = lattice_for(data.dims())?;
    let values = data.fit_values();
    let voxels = VoxelData::new(&values, data.dims(), DVec3::ZERO, DVec3::ONE)?;
    match settings.source {
        FitSource::Voxels => {
            let t = Instant::now();
            let band = (settings.band > 0).then_some(Band {
                threshold: data.threshold,
                width: settings.band,
            });
            if let Solver::Sart { .. } = settings.solver {
                return Err(PipelineError::invalid(
                    "solver",
                    "sart",
                    "SART works on projections; fit voxels with art or sirt",
                ));
            }
            let system = VoxelSystem::new(voxels, grid, Sman::thesis_blob(), band)?;
            let mut c = system.weighted_average(true);
            let (active, equations) = (system.active_count(), system.equation_voxels().len());
            let report = solve(&system, settings, &mut c, observe)?;
            finish(grid, c, report, active, equations, t, smoothing)
        }
        FitSource::Projections => {
            let beam = beam_for(data.dims(), settings)?;
            let projections = match exact_solid(data)? {
                Some(solid) => Projections::of_solid(beam, solid.as_ref()),
                None => Projections::of_voxels(beam, &voxels),
            };
            fit_projections(projections, grid, settings, observe)
        }
    }
}

/// Fits coefficients on `grid` to `projections` (measured by the caller, or computed), as
/// `settings` say (their `source`, `projections` and `detector` are not used).
pub fn fit_projections(
    projections: Projections,
    grid: BccGrid,
    settings: &FitSettings,
    observe: impl FnMut(usize, &[f64]),
) -> Result<Fit> {
    if settings.params.iterations == 0 {
        return Err(PipelineError::invalid(
            "iterations",
            0,
            "a reconstruction from projections needs at least one iteration",
        ));
    }
    let smoothing = settings.smoothing()?;
    let t = Instant::now();
    let equations = projections.values().len();
    let system = ProjectionSystem::new(projections, grid, Sman::thesis_blob())?;
    let mut c = vec![0.0; grid.len()];
    let report = match settings.solver {
        Solver::Sart { views_per_block } => {
            luz_art::sart_observed(&system, &settings.params, views_per_block, &mut c, observe)?
        }
        _ => solve(&system, settings, &mut c, observe)?,
    };
    finish(grid, c, report, grid.len(), equations, t, smoothing)
}

fn solve(
    system: &dyn LinearSystem,
    settings: &FitSettings,
    c: &mut [f64],
    mut observe: impl FnMut(usize, &[f64]),
) -> Result<Report> {
    if settings.params.iterations == 0 {
        // The starting coefficients alone (the weighted average of the voxels).
        return Ok(Report {
            iterations: 0,
            initial_residual: luz_art::residual(system, c),
            residuals: Vec::new(),
            iteration_seconds: Vec::new(),
            seconds: 0.0,
        });
    }
    Ok(match settings.solver {
        Solver::Art => luz_art::art_observed(system, &settings.params, c, &mut observe)?,
        Solver::Sirt => luz_art::sirt_observed(system, &settings.params, c, &mut observe)?,
        Solver::Sart { .. } => {
            return Err(PipelineError::invalid(
                "solver",
                "sart",
                "SART needs a projection system",
            ));
        }
    })
}

fn finish(
    grid: BccGrid,
    c: Vec<f64>,
    report: Report,
    active: usize,
    equations: usize,
    started: Instant,
    smoothing: Option<Smoothing>,
) -> Result<Fit> {
    let setup_seconds = (started.elapsed().as_secs_f64() - report.seconds).max(0.0);
    Ok(Fit {
        coefficients: Coefficients::from_values(grid, Sman::thesis_blob(), c)?,
        report,
        active,
        equations,
        setup_seconds,
        smoothing,
    })
}
