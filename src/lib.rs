//! # luz
//!
//! Better computer-generated images by changing the *illumination model* rather than the
//! geometry. This facade re-exports the luz libraries under short names:
//!
//! * [`surface`] — volumes, readers and writers, analytic phantoms, Artzy surface tracking;
//! * [`blob`] — Bessel functions, Kaiser–Bessel blobs, lattices and blob expansions;
//! * [`normals`] — vertex normals for voxel surfaces: face average, Sobel, GMAN, SMAN, …;
//! * [`art`] — projections and ART/SIRT reconstruction of blob coefficients;
//! * [`fraunhofer`] — apertures, far-field diffraction patterns, colour composition;
//! * [`polar`] — Stokes vectors, Mueller matrices and reference frames;
//! * [`trace`] — a Whitted ray tracer with diffraction and polarized light transport;
//! * [`pipeline`] — the composed pipelines: volume or projections → ART → SMAN, any normal
//!   method by name, tracked voxel surfaces as scene objects.
//!
//! Each library is usable on its own; depend on the one you need, or on `luz` for all.

pub use luz_art as art;
pub use luz_blob as blob;
pub use luz_fraunhofer as fraunhofer;
pub use luz_normals as normals;
pub use luz_pipeline as pipeline;
pub use luz_polar as polar;
pub use luz_surface as surface;
pub use luz_trace as trace;

/// The Rust snippets of README.md, compiled and run as doctests of this crate
/// (`cargo test --release -p luz --doc`), so the README shows code that builds.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
