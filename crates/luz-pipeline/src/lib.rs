//! # luz-pipeline
//!
//! The thesis's pipelines as a library, composed from the method crates.
//!
//! * [`Dataset`]: a phantom ([`luz_surface::Phantom`]) or a volume file, segmented by the one
//!   luz threshold rule, with its gray levels and, for phantoms, the analytic solid.
//! * [`fit()`]: ART or SIRT coefficients on the bcc lattice (theory §5) from voxels, exact
//!   chords of a phantom, the volume traversed ([`FitSettings`]), or projections you
//!   measured ([`fit_projections`]), with the residual history and the lattice smoothing.
//! * SMAN (theory §4) from those coefficients ([`sman_for`]), or as a
//!   [`NormalEstimator`](luz_normals::NormalEstimator) wherever a method is named:
//!   [`SmanFromVoxels`] fits first, [`SmanFromFile`] reads `luz art --out` files.
//! * [`SurfaceKind`]: the voxel surface or the smooth one ([`Dataset::surface`]), and
//!   the normals a method gives on it ([`Dataset::normals`]).
//! * [`Method`]: every normal method by name (`gman`, `ii:5`, `sman:c.nrrd`, …).
//! * [`VolumeShape`]: a tracked, normal-assigned voxel surface as a ray-tracer object, and
//!   the `type = "volume"` shapes of scene files ([`load_scene`]).
//! * [`chunks`]: a volume tracked block by block with each method's halo and stitched by
//!   global vertex keys, the surface of the in-memory run.
//! * [`track_timed`]: surface tracking with its wall time.
//! * [`comparison`]: a camera that frames a surface and the thesis's comparison lighting.
//!
//! SMAN normals of a gray-level torus phantom, with their error:
//!
//! ```
//! use luz_pipeline::{Dataset, FitSettings, fit, sman_for};
//! use luz_normals::NormalEstimator;
//! use luz_surface::{Phantom, PhantomKind};
//!
//! let data = Dataset::phantom(&Phantom::new(PhantomKind::Torus, 21)?, true)?;
//! let surface = data.track()?;
//! let fitted = fit(&data, &FitSettings::voxels(6, 2), |_, _| {})?;
//! let sman = sman_for(&surface.mesh, &fitted.coefficients, fitted.smoothing.as_ref())?;
//! let run = data.estimate(&sman, &surface.mesh, 1)?;
//! let error = run.stats.expect("a phantom has analytic normals");
//! assert!(error.mean_deg < 5.0);
//! # Ok::<(), luz_pipeline::PipelineError>(())
//! ```

#![forbid(unsafe_code)]
pub mod chunks;
pub mod comparison;
mod dataset;
mod error;
pub mod fit;
mod method;
mod scene;
pub mod sman;
mod surface;
mod timed;

pub use dataset::{Dataset, Estimate, Tracked, cpu_seconds};
pub use error::PipelineError;
pub use fit::{Fit, FitSettings, FitSource, Solver, fit, fit_projections};
pub use method::{METHODS, Method, MethodOptions};
pub use scene::{VolumeShape, VolumeShapes, load_scene, parse_scene};
pub use sman::{SmanFromFile, SmanFromVoxels, sman_for};
pub use surface::{SURFACES, SurfaceKind, normalised_level, normals_on, place_on};
pub use timed::track_timed;
