//! # luz-py
//!
//! The Python module `luz._luz` (re-exported by the pure-Python package `luz`): luz's
//! library API on NumPy arrays. Every function releases the GIL while it computes, reads
//! input arrays of any integer, float or bool dtype in place (C- or F-ordered), and raises
//! the exceptions of `luz.errors` (rooted at `luz.LuzError`, each also a `ValueError`,
//! `TypeError`, `MemoryError` or `OSError`) with luz's own messages ([`errors`]); every
//! argument is converted through [`args`], so a wrong type names the function, the
//! argument, the value and what is accepted.
//!
//! * [`volumes`]: `read_volume`, `phantom` and the `Geometry` that places voxels in the world.
//! * [`surface`]: `track` and `Surface`, the voxel surface or the smooth one.
//! * [`normals`]: `normals`, every method of luz-pipeline's [`luz_pipeline::Method`].
//! * [`blob`]: `blob` / `Blob`, Kaiser–Bessel blobs over arrays.
//! * [`pattern`]: `pattern`, Fraunhofer patterns.
//! * [`render`]: `render`, TOML scenes to linear RGB and Stokes arrays.
//! * [`chunk`]: the limits, task plan, per-chunk tracking and stitching behind `luz.dask`.
//!
//! The array and coordinate conventions are those of luz-surface: arrays are indexed
//! `(z, y, x)` with x fastest; vertices and normals are `(x, y, z)` in voxel coordinates.

pub mod args;
pub mod arrays;
pub mod blob;
pub mod chunk;
pub mod errors;
pub mod normals;
pub mod pattern;
pub mod render;
pub mod surface;
pub mod volumes;

use pyo3::prelude::*;

/// The extension module `luz._luz`.
#[pymodule]
fn _luz(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("METHODS", luz_pipeline::METHODS)?;
    m.add_class::<surface::Surface>()?;
    m.add_class::<blob::Blob>()?;
    m.add_class::<volumes::Geometry>()?;
    m.add_function(wrap_pyfunction!(volumes::read_volume, m)?)?;
    m.add_function(wrap_pyfunction!(volumes::phantom, m)?)?;
    m.add_function(wrap_pyfunction!(surface::track, m)?)?;
    m.add_function(wrap_pyfunction!(normals::normals, m)?)?;
    m.add_function(wrap_pyfunction!(blob::blob, m)?)?;
    m.add_function(wrap_pyfunction!(pattern::pattern, m)?)?;
    m.add_function(wrap_pyfunction!(render::render, m)?)?;
    m.add_function(wrap_pyfunction!(chunk::_halo, m)?)?;
    m.add_function(wrap_pyfunction!(chunk::_plan, m)?)?;
    m.add_function(wrap_pyfunction!(args::_arg, m)?)?;
    m.add_function(wrap_pyfunction!(chunk::_threshold_for, m)?)?;
    m.add_function(wrap_pyfunction!(chunk::_track_chunk, m)?)?;
    m.add_function(wrap_pyfunction!(chunk::_stitch, m)?)?;
    m.add_function(wrap_pyfunction!(chunk::_check_memory, m)?)?;
    Ok(())
}
