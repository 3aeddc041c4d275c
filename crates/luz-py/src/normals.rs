//! `luz.normals`: vertex normals of a tracked surface by any method `luz normals` knows
//! (luz-pipeline's [`Method`]), on the voxel or the smooth surface, with the error against
//! a phantom's analytic normals (docs/theory.md §4, eq 3.5).

use crate::args::{Arg, Func};
use crate::arrays::{VolumeArray, check_voxels, gray_view, segment_view};
use crate::errors::{OrPy, invalid, limit};
use crate::surface::{Surface, surface_kind, track_with};
use crate::volumes::make_phantom;
use crate::with_view;
use glam::DVec3;
use luz_normals::{ErrorStats, NormalsError, Source, VertexNormals};
use luz_pipeline::{FitSettings, Method, MethodOptions, SmanFromVoxels, SurfaceKind, cpu_seconds};
use luz_surface::{AnalyticShape, BinaryVolume, Phantom, QuadMesh, Volume};
use ndarray::Zip;
use numpy::{PyArray2, ndarray::Array2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString, PyTuple};
use std::path::PathBuf;
use std::time::Instant;

/// What `method` accepts, for messages.
pub const METHOD_NAMES: &str = "a method name: face-average, sobel-trilinear, sobel-tricubic, \
    sobel-bspline, gman[:ALPHA], ii[:R], covariance-blob[:A], sman[:FILE] (luz.METHODS)";

/// The most runs `repeat` asks for (each run is a whole estimate).
pub const MAX_REPEAT: usize = 1000;

/// The keyword options of a method, as `luz.normals` and `luz.dask` take them.
#[derive(Debug, Clone, Default)]
pub struct Options {
    /// GMAN taper α.
    pub alpha: Option<f64>,
    /// Integral-invariant ball radius R.
    pub radius: Option<f64>,
    /// Covariance-blob support A.
    pub support: Option<f64>,
    /// SMAN coefficient file.
    pub coefficients: Option<PathBuf>,
    /// SMAN voxel fit: ART iterations.
    pub iterations: Option<usize>,
    /// SMAN voxel fit: band half-width in voxels.
    pub band: Option<usize>,
    /// SMAN voxel fit: lattice smoothing radius.
    pub smooth: Option<f64>,
}

/// The method named `method` (any spelling `luz normals --method` takes) with `options`.
pub fn method_with(method: &str, o: &Options) -> PyResult<Method> {
    let with_param = |value: Option<f64>, for_name: &str, key: &str| -> PyResult<String> {
        match value {
            None => Ok(method.to_string()),
            Some(v) if method == for_name => Ok(format!("{method}:{v}")),
            Some(v) if method.starts_with(&format!("{for_name}:")) => Err(invalid(format!(
                "{key} = {v}: method {method:?} gives it already: use one"
            ))),
            Some(v) => Err(invalid(format!(
                "{key} = {v}: applies to method {for_name} only, not {method:?}"
            ))),
        }
    };
    let mut spec = with_param(o.radius, "ii", "radius")?;
    if o.support.is_some() {
        spec = with_param(o.support, "covariance-blob", "support")?;
    }
    let options = MethodOptions {
        alpha: o.alpha,
        coefficients: o.coefficients.clone(),
        names: ["alpha", "coefficients"],
    };
    let mut m = Method::parse(&spec, "method")
        .or_py()?
        .with_options(&options)
        .or_py()?;
    let fit = o.iterations.is_some() || o.band.is_some() || o.smooth.is_some();
    match &mut m {
        Method::Sman(s) if fit => {
            let d = SmanFromVoxels::default().settings;
            let iterations = o.iterations.unwrap_or(d.params.iterations);
            let mut settings = FitSettings::voxels(o.band.unwrap_or(d.band), iterations);
            if let Some(r) = o.smooth {
                settings.smooth = r;
            }
            s.settings = settings;
        }
        _ if fit => {
            return Err(invalid(format!(
                "iterations, band and smooth apply to method sman (fitted to the voxels) only, \
                 not {method:?}"
            )));
        }
        _ => {}
    }
    Ok(m)
}

/// The phantom of `error_against`: `("torus", 61)`, `("ball", 41, margin)` or a dict with
/// `kind`, `size` and optionally `margin`, `tube`; each item is converted as the argument
/// of `luz.phantom` it stands for, and named (`error_against['size']`) in messages.
fn phantom_of(f: Func<'_>, spec: &Bound<'_, PyAny>) -> PyResult<Phantom> {
    const ACCEPTS: &str = "a tuple (kind, size[, margin]) or a dict with kind, size and \
        optionally margin, tube (kind \"ball\" or \"torus\")";
    const KINDS: &str = "\"ball\" or \"torus\"";
    let bad = || f.type_error("error_against", spec, ACCEPTS);
    if let Ok(d) = spec.cast::<PyDict>() {
        for key in d.keys() {
            let known = key
                .extract::<String>()
                .is_ok_and(|k| ["kind", "size", "margin", "tube"].contains(&k.as_str()));
            if !known {
                return Err(f.range_error(
                    "error_against",
                    spec,
                    &format!(
                        "unknown key {}: expected kind, size, margin, tube",
                        key.repr().map(|r| r.to_string()).unwrap_or_default()
                    ),
                ));
            }
        }
        let item = |k: &str| d.get_item(k).ok().flatten();
        let name = |k: &str| format!("error_against[{k:?}]");
        let kind = f.req_str(&name("kind"), &item("kind").ok_or_else(bad)?, KINDS)?;
        let size: usize = f.req(&name("size"), &item("size").ok_or_else(bad)?)?;
        let margin: Option<usize> = match item("margin") {
            Some(m) => f.req(&name("margin"), &m)?,
            None => None,
        };
        let tube: Option<f64> = match item("tube") {
            Some(t) => f.req(&name("tube"), &t)?,
            None => None,
        };
        return make_phantom(&kind, size, margin, tube);
    }
    if let Ok(t) = spec.cast::<PyTuple>() {
        if !(2..=3).contains(&t.len()) {
            return Err(bad());
        }
        let kind = f.req_str("error_against[0]", &t.get_item(0)?, KINDS)?;
        let size: usize = f.req("error_against[1]", &t.get_item(1)?)?;
        let margin: Option<usize> = match t.len() {
            3 => Some(f.req("error_against[2]", &t.get_item(2)?)?),
            _ => None,
        };
        return make_phantom(&kind, size, margin, None);
    }
    Err(bad())
}

/// The error of `normals` against `phantom`'s analytic normals at the vertices (theory eq
/// 3.5), the vertices placed in the phantom's world coordinates.
pub fn error_stats(normals: &[DVec3], mesh: &QuadMesh, phantom: &Phantom) -> PyResult<ErrorStats> {
    let grid = phantom.grid().or_py()?;
    let shape = phantom.shape().or_py()?;
    let reference: Vec<DVec3> = (0..mesh.vertices.len())
        .map(|i| shape.normal(grid.origin + grid.spacing * mesh.vertex_voxel(i)))
        .collect();
    ErrorStats::compare(normals, &reference).or_py()
}

/// Voxel coordinates of every vertex of `mesh` (where it is now, moved or not).
pub fn positions(mesh: &QuadMesh) -> Vec<DVec3> {
    mesh.vertices
        .iter()
        .map(|v| (*v - mesh.origin) / mesh.spacing)
        .collect()
}

pub use luz_pipeline::normals_on;

/// Runs `estimate` `repeat` times (best wall time kept), as
/// `luz_pipeline::Dataset::estimate` does: the result, wall and CPU seconds.
fn run<T>(
    repeat: usize,
    mut estimate: impl FnMut() -> Result<T, NormalsError>,
) -> Result<(T, f64, Option<f64>), NormalsError> {
    let mut best: Option<(T, f64, Option<f64>)> = None;
    for _ in 0..repeat.max(1) {
        let c0 = cpu_seconds();
        let t = Instant::now();
        let n = estimate()?;
        let wall = t.elapsed().as_secs_f64();
        let cpu = c0.zip(cpu_seconds()).map(|(a, b)| b - a);
        if best.as_ref().is_none_or(|b| wall < b.1) {
            best = Some((n, wall, cpu));
        }
    }
    Ok(best.expect("at least one repetition"))
}

/// The vertices where the method's assumptions broke, by reason, as a dict
/// `{name: count}` (`zero_gradient`, `degenerate_covariance`, `thin_part`).
pub fn reasons_dict<'py>(py: Python<'py>, n: &VertexNormals) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (reason, count) in &n.reasons {
        d.set_item(reason.name(), count)?;
    }
    Ok(d)
}

/// The normals as a V×3 array.
pub fn normals_array<'py>(py: Python<'py>, n: &[DVec3]) -> Bound<'py, PyArray2<f64>> {
    PyArray2::from_owned_array(py, Array2::from_shape_fn((n.len(), 3), |(i, k)| n[i][k]))
}

// The docstring is Python's (numpy style): `name[:ARG]` is option syntax, not a link.
#[allow(rustdoc::broken_intra_doc_links)]
/// Vertex normals of `surface` by any method of `luz normals` (docs/theory.md §4).
///
/// Parameters
/// ----------
/// volume : ndarray, shape (z, y, x)
///     What the estimators read. bool: the indicator of the object (a binary phantom, or
///     the segmentation itself). Any integer or float dtype: gray levels, normalised to
///     [0, 1] by their range (every value must be finite); the surface's own binary
///     volume stays the object. Same dimensions as the volume `surface` was tracked on.
/// surface : Surface or {"voxel", "smooth"}
///     A Surface from `luz.track` (voxel or smooth: the normals are those of its kind), or
///     "voxel" (default) / "smooth" to track `volume` here by luz's threshold rule,
///     6-connected, as `luz normals --surface voxel|smooth` does.
/// method : str
///     face-average, sobel-trilinear, sobel-tricubic, sobel-bspline, gman[:ALPHA],
///     ii[:R], covariance-blob[:A], sman[:FILE]. On a smooth surface `gman` is the
///     placement's own field (its blob for `volume`'s kind of values) at the placed
///     vertices and `gman:ALPHA` GMAN's expansion there; the other methods read the mesh as
///     on the voxel surface (kernels at the voxel corners).
/// alpha : float, optional
///     GMAN taper α (the blob radius follows from theory eq 3.4); default the thesis's blob.
/// radius : float, optional
///     Integral-invariant ball radius R in voxels (default 5).
/// support : float, optional
///     Covariance-blob support A in voxels (default 5).
/// coefficients : path, optional
///     SMAN from a coefficient file of `luz art --out`.
/// iterations, band, smooth : optional
///     SMAN fitted to the voxels: ART sweeps (25), band half-width in voxels (6),
///     lattice smoothing radius (the thesis's default for the iterations).
/// error_against : tuple or dict, optional
///     The phantom the volume is: ("torus", D[, margin]) or {"kind", "size", "margin",
///     "tube"}; then `stats` holds the error fields (at the vertices where they are).
/// repeat : int
///     Runs, 1 to 1000 (luz.LimitExceeded above); the best wall time is reported.
///
/// Returns
/// -------
/// (normals, stats)
///     normals: V×3 float64 unit vectors (x, y, z); stats: dict with method, vertices,
///     fallbacks, reasons ({name: count} of the vertices where the method's assumptions
///     broke: zero_gradient, degenerate_covariance, thin_part), seconds, cpu_seconds,
///     source, surface ("voxel" or "smooth"), surface_seconds, for a smooth surface
///     held_off_level and held_folds (None for one stitched from chunks), and with
///     `error_against` count, ms, rms (theory eq 3.5), mean_deg, p50_deg, p95_deg,
///     p99_deg, max_deg (degrees).
#[pyfunction]
#[pyo3(signature = (volume, surface=Arg::absent(), method=Arg::absent(), *, alpha=Arg::absent(),
    radius=Arg::absent(), support=Arg::absent(), coefficients=Arg::absent(),
    iterations=Arg::absent(), band=Arg::absent(), smooth=Arg::absent(),
    error_against=Arg::absent(), repeat=Arg::absent()),
    text_signature = "(volume, surface='voxel', method='gman', *, alpha=None, radius=None, \
        support=None, coefficients=None, iterations=None, band=None, smooth=None, \
        error_against=None, repeat=1)")]
#[allow(clippy::too_many_arguments)]
pub fn normals<'py>(
    py: Python<'py>,
    volume: &Bound<'py, PyAny>,
    surface: Arg<'py>,
    method: Arg<'py>,
    alpha: Arg<'py>,
    radius: Arg<'py>,
    support: Arg<'py>,
    coefficients: Arg<'py>,
    iterations: Arg<'py>,
    band: Arg<'py>,
    smooth: Arg<'py>,
    error_against: Arg<'py>,
    repeat: Arg<'py>,
) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyDict>)> {
    let f = Func("luz.normals");
    let method = f.get_str("method", &method, "gman", METHOD_NAMES)?;
    let options = Options {
        alpha: f.get("alpha", &alpha, None)?,
        radius: f.get("radius", &radius, None)?,
        support: f.get("support", &support, None)?,
        coefficients: f.get("coefficients", &coefficients, None)?,
        iterations: f.get("iterations", &iterations, None)?,
        band: f.get("band", &band, None)?,
        smooth: f.get("smooth", &smooth, None)?,
    };
    let repeat_arg = &repeat;
    let repeat: usize = f.get("repeat", repeat_arg, 1)?;
    if let Some(obj) = repeat_arg.given() {
        if repeat == 0 {
            return Err(f.range_error("repeat", obj, "must be >= 1 (runs of the estimator)"));
        }
        if repeat > MAX_REPEAT {
            return Err(limit(format!(
                "{}: repeat = {repeat}: over the limit of {MAX_REPEAT} runs (each run is a \
                 whole estimate; the best time of a few is enough)",
                f.0
            )));
        }
    }
    let error_against = error_against.given().filter(|e| !e.is_none());
    let surface = surface.given().filter(|s| !s.is_none());
    let method = method_with(&method, &options)?;
    let estimator = method.estimator().or_py()?;
    let phantom = error_against.map(|e| phantom_of(f, e)).transpose()?;
    // A kind instead of a Surface: track `volume` here (checked before any work).
    let tracked: Option<Surface> = match surface {
        None => Some(SurfaceKind::Voxel),
        Some(s) if s.is_instance_of::<PyString>() => Some(surface_kind(&s.extract::<String>()?)?),
        Some(_) => None,
    }
    .map(|kind| track_with(f, py, volume, None, 6, kind.name(), None))
    .transpose()?;
    let given: PyRef<'py, Surface>;
    let surface: &Surface = match (&tracked, surface) {
        (Some(t), _) => t,
        (None, Some(s)) => {
            given = s.extract().map_err(|_| {
                f.type_error(
                    "surface",
                    s,
                    "a luz.Surface (from luz.track), \"voxel\" or \"smooth\"",
                )
            })?;
            &given
        }
        (None, None) => unreachable!("no surface is the voxel surface"),
    };
    let array = VolumeArray::extract(f, "volume", volume)?;
    let dims = array.dims();
    let mesh = &surface.mesh;
    if let Some(b) = &surface.binary
        && b.dims() != dims
    {
        return Err(invalid(format!(
            "{}: volume has dimensions {dims:?} (x, y, z) but the surface was tracked on {:?}",
            f.0,
            b.dims()
        )));
    }
    if let Some(p) = &phantom {
        let g = p.grid().or_py()?;
        if g.dims != dims {
            return Err(invalid(format!(
                "{}: error_against: the phantom {} has dimensions {:?} (x, y, z), the volume \
                 {dims:?}",
                f.0,
                p.label(),
                g.dims
            )));
        }
    }
    let is_bool = array.is_bool();
    check_voxels("the gray levels", dims, if is_bool { 1 } else { 5 })?;
    // A bool volume equal to the surface's own binary volume is read as that volume (a
    // comparison, no new copy); any other is segmented afresh.
    let same_binary = match (&array, &surface.binary) {
        (VolumeArray::Bool(a), Some(b)) => {
            let v = a.as_array();
            py.detach(|| Zip::from(b.data()).and(&v).all(|x, y| x == y))
        }
        (_, Some(_)) => true,
        (_, None) => false,
    };
    let ((name, n), seconds, cpu) = with_view!(&array, v => py.detach(|| {
        let own: BinaryVolume;
        let binary: &BinaryVolume = match &surface.binary {
            Some(b) if same_binary => b,
            _ => {
                own = segment_view(v, Some(surface.threshold), None, true)?.0;
                &own
            }
        };
        let gray: Volume<f32>;
        let (source, level) = if is_bool {
            (Source::binary(binary), 0.5)
        } else {
            gray = gray_view(v)?;
            let level = crate::surface::normalised_level(surface.threshold, gray.min_max());
            (Source::with_gray(binary, &gray)?, level)
        };
        let on = (None, level);
        run(repeat, || normals_on(&method, estimator.as_ref(), surface.kind, &source, mesh, on))
            .map_err(luz_pipeline::PipelineError::from)
    }))
    .or_py()?;
    let stats = PyDict::new(py);
    stats.set_item("method", name)?;
    stats.set_item("vertices", mesh.vertices.len())?;
    stats.set_item("fallbacks", n.fallbacks)?;
    stats.set_item("reasons", reasons_dict(py, &n)?)?;
    stats.set_item("seconds", seconds)?;
    stats.set_item("cpu_seconds", cpu)?;
    stats.set_item("source", if is_bool { "binary" } else { "gray" })?;
    stats.set_item("surface", surface.kind.name())?;
    stats.set_item("surface_seconds", surface.surface_seconds)?;
    if surface.kind == SurfaceKind::Smooth {
        stats.set_item("held_off_level", surface.held.map(|h| h.off_level))?;
        stats.set_item("held_folds", surface.held.map(|h| h.folds))?;
    }
    if let Some(p) = &phantom {
        let s = py.detach(|| error_stats(&n.normals, mesh, p))?;
        stats.set_item("count", s.count)?;
        for (k, v) in s.fields() {
            stats.set_item(k, v)?;
        }
    }
    Ok((normals_array(py, &n.normals), stats))
}
