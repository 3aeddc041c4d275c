//! # luz-art
//!
//! Projections and ART/SIRT reconstruction of Kaiser–Bessel blob coefficients on
//! body-centred cubic grids (theory §5), the coefficients SMAN normals are computed from
//! (theory §4).
//!
//! * Geometry: [`ParallelBeam`] with [`hemisphere_directions`]; exact chords of
//!   [`solid::Ball`] and [`solid::Torus`] (quartic roots); [`VoxelData::line_integral`]
//!   for voxel volumes; [`Projections`] holds measured line integrals.
//! * Unknowns: [`BccGrid`] (dense bcc box) and [`Coefficients`] (with a reloadable NRRD
//!   file format and conversion to a [`luz_blob::BlobExpansion`]).
//! * Systems: [`ProjectionSystem`] (blob X-ray transform through a [`Footprint`] table) and
//!   [`VoxelSystem`] (blob values at voxel centres, optional [`Band`]), both
//!   [`LinearSystem`]s.
//! * Solvers: [`art`] (row-action Kaczmarz, theory §5 eq 3.8, with an [`Order`]), [`sart`]
//!   (block-iterative SART / OS-SART by view blocks, projections only) and [`sirt`],
//!   reporting the residual per iteration. Projection systems run them through f32
//!   ray–blob kernels view by view (docs/art.md "Kernels").
//! * [`Smoothing`]: a lattice convolution of the coefficients, so that SMAN sees a smoothed
//!   reconstruction instead of the ringing of a sharp fit.
//!
//! ```
//! use luz_art::{art, BccGrid, Params, VoxelData, VoxelSystem, LinearSystem};
//! use luz_blob::Blob;
//! use glam::DVec3;
//! // An 8³ block of ones, reconstructed on the thesis's bcc grid.
//! let values = vec![1.0f32; 512];
//! let data = VoxelData::new(&values, [8, 8, 8], DVec3::ZERO, DVec3::ONE)?;
//! let blob = Blob::new(2, 13.3633, 2.40)?;
//! let grid = BccGrid::covering(DVec3::splat(-1.0), DVec3::splat(8.0), 1.0 / 2f64.sqrt())?;
//! let system = VoxelSystem::new(data, grid, blob, None)?;
//! let mut c = system.weighted_average(true);
//! let report = art(&system, &Params::thesis(), &mut c)?;
//! assert!(report.residuals[24] < report.initial_residual);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![forbid(unsafe_code)]
pub mod beam;
pub mod coefficients;
pub mod error;
pub mod footprint;
pub mod grid;
mod kernel;
pub mod projection_system;
pub mod roots;
pub mod smoothing;
pub mod solid;
pub mod solver;
pub mod system;
pub mod voxel_system;
pub mod voxels;

pub use beam::{Line, ParallelBeam, hemisphere_directions, orthonormal_basis};
pub use coefficients::{Coefficients, FitRecord, GridMismatch};
pub use error::ArtError;
pub use footprint::{Footprint, PixelFootprint};
pub use grid::BccGrid;
pub use projection_system::{ProjectionSystem, Projections};
pub use smoothing::Smoothing;
pub use solid::Solid;
pub use solver::{
    Params, Report, art, art_observed, residual, sart, sart_observed, sirt, sirt_observed,
};
pub use system::{
    Entries, LinearSystem, Order, Schedule, row_action_sweep, row_residual_parts, view_order,
};
pub use voxel_system::{Band, VoxelSystem};
pub use voxels::VoxelData;
