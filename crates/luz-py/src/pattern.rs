//! `luz.pattern`: the Fraunhofer diffraction pattern of an aperture (docs/theory.md §6) as NumPy
//! images, the computation of `luz pattern` without the file.

use crate::args::{Arg, Func};
use crate::errors::{OrPy, invalid};
use luz_fraunhofer::{FarField, Form, Layout, Normalisation, Pattern};
use numpy::{PyArray2, ndarray::Array2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A pattern as a (height, width) float32 image.
fn image<'py>(py: Python<'py>, p: &Pattern) -> Bound<'py, PyArray2<f32>> {
    let (w, h) = (p.width(), p.height());
    let v = p.values();
    PyArray2::from_owned_array(py, Array2::from_shape_fn((h, w), |(y, x)| v[y * w + x]))
}

// The docstring is Python's (numpy style): `name[:ARG]` is option syntax, not a link.
#[allow(rustdoc::broken_intra_doc_links)]
/// The far-field (Fraunhofer) pattern of an aperture (docs/theory.md §6): zero-padded FFT, intensity,
/// display form and normalisation, as `luz pattern --json` computes it.
///
/// Parameters
/// ----------
/// aperture : str
///     circle[:R] | hexagon[:R] | polygon:N[:R] | cd-pit | cd-tracks[:SEED] | slit[:W] |
///     grating:N[:W[:SPACING]] | grating2d:N[:HOLE[:SPACING]] | a PNG/TGA file; lengths in
///     pixels of the size×size aperture image (default R = size/8).
/// size : int
///     Aperture image side N in pixels.
/// pad : int
///     Zero-padding factor: the FFT is pad·N on a side.
/// form : {"modulus", "squared", "log-squared"}
/// log_weight : float
///     The weight w of ln(1 + w I / I_max) for form "log-squared".
/// normalise : {"peak", "excluding-peak", "energy", "none"}
/// layout : {"corner", "centred"} (also spelt "centered")
///     Zero frequency at the corners (texture order) or at the centre.
/// supersample : int
///     s×s samples per edge pixel of the built-in shapes.
/// pitch_um : float, optional
///     Pixel pitch in micrometres.
///
/// Returns
/// -------
/// dict
///     intensity: float32 (pad·N, pad·N) raw intensity |F|² (corner layout); image: the
///     display form, normalised, in `layout`; aperture: float32 (N, N) transmittance;
///     fft_size, first_zero_bins (first dark ring of the azimuthal mean, bins),
///     energy_ratio (pattern / aperture energy, 1 by Parseval), seconds.
#[pyfunction]
#[pyo3(signature = (aperture=Arg::absent(), size=Arg::absent(), pad=Arg::absent(),
    form=Arg::absent(), log_weight=Arg::absent(), normalise=Arg::absent(), layout=Arg::absent(),
    supersample=Arg::absent(), pitch_um=Arg::absent()),
    text_signature = "(aperture='circle', size=512, pad=2, form='log-squared', \
        log_weight=1000.0, normalise='peak', layout='corner', supersample=4, pitch_um=None)")]
#[allow(clippy::too_many_arguments)]
pub fn pattern<'py>(
    py: Python<'py>,
    aperture: Arg<'py>,
    size: Arg<'py>,
    pad: Arg<'py>,
    form: Arg<'py>,
    log_weight: Arg<'py>,
    normalise: Arg<'py>,
    layout: Arg<'py>,
    supersample: Arg<'py>,
    pitch_um: Arg<'py>,
) -> PyResult<Bound<'py, PyDict>> {
    let f = Func("luz.pattern");
    let aperture = f.get_str(
        "aperture",
        &aperture,
        "circle",
        "an aperture: circle[:R], hexagon[:R], polygon:N[:R], cd-pit, cd-tracks[:SEED], \
         slit[:W], grating:N[:W[:SPACING]], grating2d:N[:HOLE[:SPACING]] or a PNG/TGA file",
    )?;
    let aperture = aperture.as_str();
    let size: usize = f.get("size", &size, 512)?;
    let pad: usize = f.get("pad", &pad, 2)?;
    let form = f.get_str(
        "form",
        &form,
        "log-squared",
        "\"modulus\", \"squared\" or \"log-squared\"",
    )?;
    let form = form.as_str();
    let log_weight: f32 = f.get("log_weight", &log_weight, 1000.0)?;
    let normalise = f.get_str(
        "normalise",
        &normalise,
        "peak",
        "\"peak\", \"excluding-peak\", \"energy\" or \"none\"",
    )?;
    let normalise = normalise.as_str();
    let layout = f.get_str("layout", &layout, "corner", "\"corner\" or \"centred\"")?;
    let layout = layout.as_str();
    let supersample: usize = f.get("supersample", &supersample, 4)?;
    let pitch_um: Option<f64> = f.get("pitch_um", &pitch_um, None)?;
    let form = match form {
        "modulus" => Form::Modulus,
        "squared" => Form::Squared,
        "log-squared" if log_weight.is_finite() && log_weight > 0.0 => {
            Form::LogSquared { weight: log_weight }
        }
        "log-squared" => {
            return Err(invalid(format!("log_weight = {log_weight}: must be > 0")));
        }
        _ => {
            return Err(invalid(format!(
                "form = {form:?}: expected modulus, squared or log-squared"
            )));
        }
    };
    let layout = match layout {
        "corner" => Layout::Corner,
        "centered" | "centred" => Layout::Centred,
        _ => {
            return Err(invalid(format!(
                "layout = {layout:?}: expected corner or centred"
            )));
        }
    };
    if !matches!(normalise, "peak" | "excluding-peak" | "energy" | "none") {
        return Err(invalid(format!(
            "normalise = {normalise:?}: expected peak, excluding-peak, energy or none"
        )));
    }
    if let Some(p) = pitch_um
        && !(p.is_finite() && p > 0.0)
    {
        return Err(invalid(format!(
            "pitch_um = {p}: must be a finite pixel pitch > 0"
        )));
    }
    let t = std::time::Instant::now();
    let (ap, intensity, ring, display) = py
        .detach(|| -> Result<_, luz_fraunhofer::FraunhoferError> {
            let ap = luz_fraunhofer::spec::aperture(
                aperture,
                size,
                pitch_um.map(|p| p * 1e-6),
                supersample,
            )?;
            let far = FarField::new(ap.width(), ap.height(), pad)?;
            let intensity = far.intensity(&ap)?;
            let ring = intensity.first_dark_ring();
            let normalisation = match normalise {
                "peak" => Normalisation::Peak,
                "energy" => Normalisation::Energy,
                "none" => Normalisation::None,
                _ => Normalisation::ExcludingPeak {
                    radius: ring.map_or(1.0, |r| r * 1.2),
                },
            };
            let display = intensity.display(form, normalisation)?.to_layout(layout);
            Ok((ap, intensity, ring, display))
        })
        .or_py()?;
    let seconds = t.elapsed().as_secs_f64();
    let energy = ap.energy();
    let out = PyDict::new(py);
    out.set_item("intensity", image(py, &intensity))?;
    out.set_item("image", image(py, &display))?;
    let (w, h) = (ap.width(), ap.height());
    let av = ap.values();
    let apv = Array2::from_shape_fn((h, w), |(y, x)| av[y * w + x]);
    out.set_item("aperture", PyArray2::from_owned_array(py, apv))?;
    out.set_item("fft_size", intensity.width())?;
    out.set_item("first_zero_bins", ring)?;
    out.set_item(
        "energy_ratio",
        (energy > 0.0).then(|| intensity.total() / energy),
    )?;
    out.set_item("seconds", seconds)?;
    Ok(out)
}
