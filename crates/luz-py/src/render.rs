//! `luz.render`: a TOML scene (file or text, with `type = "volume"` shapes) rendered by
//! luz-trace, as NumPy arrays of linear RGB and, for polarized scenes, Stokes vectors.

use crate::args::{Arg, Func};
use crate::errors::OrPy;
use numpy::{
    PyArray3, PyArray4,
    ndarray::{Array3, Array4},
};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::{Path, PathBuf};

/// Renders a scene as `luz render SCENE.toml` does.
///
/// Parameters
/// ----------
/// scene : str or os.PathLike
///     A path to a TOML scene file, or the TOML text itself (a string holding a newline or
///     `[`); relative paths in text resolve against the current directory.
/// spp, seed : int, optional
///     Samples per pixel and sampler seed (override the scene's).
///
/// Returns
/// -------
/// dict
///     rgb: float32 (height, width, 3) linear radiance, row 0 at the top; stokes: float32
///     (height, width, 3, 4) Stokes vectors s0..s3 per channel (camera frame) or None;
///     seconds, rays, mrays_per_s, polarized.
#[pyfunction]
#[pyo3(signature = (scene, spp=Arg::absent(), seed=Arg::absent()),
    text_signature = "(scene, spp=None, seed=None)")]
pub fn render<'py>(
    py: Python<'py>,
    scene: &Bound<'py, PyAny>,
    spp: Arg<'py>,
    seed: Arg<'py>,
) -> PyResult<Bound<'py, PyDict>> {
    let f = Func("luz.render");
    let spp_arg = &spp;
    let spp: Option<u32> = f.get("spp", spp_arg, None)?;
    let seed: Option<u64> = f.get("seed", &seed, None)?;
    if let (Some(n), Some(obj)) = (spp, spp_arg.given())
        && !(1..=luz_trace::MAX_SPP).contains(&n)
    {
        return Err(f.range_error(
            "spp",
            obj,
            &format!(
                "must lie in 1..={} (samples per pixel, luz_trace::MAX_SPP)",
                luz_trace::MAX_SPP
            ),
        ));
    }
    let text: Option<String> = scene
        .extract::<String>()
        .ok()
        .filter(|s| s.contains('\n') || s.contains('['));
    let mut scene = match text {
        Some(t) => py
            .detach(|| luz_pipeline::parse_scene(&t, Path::new(".")))
            .or_py()?,
        None => {
            let path: PathBuf = f.req("scene", scene).map_err(|_| {
                f.type_error(
                    "scene",
                    scene,
                    "a path to a TOML scene (str or os.PathLike) or the TOML text itself",
                )
            })?;
            py.detach(|| luz_pipeline::load_scene(&path)).or_py()?
        }
    };
    if let Some(spp) = spp {
        luz_trace::check_camera_samples(scene.camera.width, scene.camera.height, spp, "spp")
            .or_py()?;
        scene.settings.spp = spp;
    }
    if let Some(seed) = seed {
        scene.settings.seed = seed;
    }
    let (w, h) = (scene.camera.width, scene.camera.height);
    luz_io::check_memory(
        &format!("the {w} × {h} film of the render"),
        luz_trace::Image::memory_estimate(w, h, scene.needs_polarization()),
    )
    .or_py()?;
    let (image, stats) = py.detach(|| luz_trace::render(&scene));
    let (w, h) = (image.width as usize, image.height as usize);
    let rgb = Array3::from_shape_fn((h, w, 3), |(y, x, c)| image.rgb[y * w + x][c]);
    let out = PyDict::new(py);
    out.set_item("rgb", PyArray3::from_owned_array(py, rgb))?;
    match &image.stokes {
        Some(s) => {
            let a = Array4::from_shape_fn((h, w, 3, 4), |(y, x, c, k)| s[y * w + x][c][k]);
            out.set_item("stokes", PyArray4::from_owned_array(py, a))?;
        }
        None => out.set_item("stokes", py.None())?,
    }
    out.set_item("seconds", stats.seconds)?;
    out.set_item("rays", stats.rays)?;
    out.set_item("mrays_per_s", stats.mrays_per_s())?;
    out.set_item("polarized", stats.polarized)?;
    Ok(out)
}
