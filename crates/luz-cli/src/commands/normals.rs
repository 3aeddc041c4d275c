//! `luz normals`: vertex normals of a tracked surface by any method of luz-normals, and
//! their error against the analytic normals of phantoms (docs/theory.md §4, eq 3.5).

use crate::input::{ChunkArg, Input, InputArgs, SurfaceArg, labelled_path};
use crate::progress::spinner;
use crate::stages::Stages;
use anyhow::Context;
use luz_pipeline::{Method, MethodOptions};
use std::path::PathBuf;

/// Arguments of `luz normals`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub input: InputArgs,
    #[command(flatten)]
    pub surface: SurfaceArg,
    #[command(flatten)]
    pub chunk: ChunkArg,
    /// Method: face-average, sobel-trilinear, sobel-tricubic, sobel-bspline, gman[:ALPHA],
    /// ii[:R], covariance-blob[:A], sman[:FILE]. Which to use: gman with --surface smooth for
    /// gray or binary voxels of thick structures; gman or sobel-tricubic on the voxel surface
    /// for thin ones (wires, one-voxel sheets); sman:FILE for projections (`luz art
    /// --source projections`); ii:R to compare with DGtal (docs/normals.md).
    #[arg(long, default_value = "gman")]
    pub method: String,
    /// GMAN taper α (same as --method gman:ALPHA).
    #[arg(long, value_parser = crate::input::positive)]
    pub alpha: Option<f64>,
    /// SMAN coefficient file written by `luz art --out` (same as --method sman:FILE).
    #[arg(long)]
    pub coefficients: Option<PathBuf>,
    /// Write the mesh with its normals (.ply, .obj or .glb).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print a JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// The method of `--method` with `--alpha` and `--coefficients` folded in.
pub fn method_of(args: &Args) -> anyhow::Result<Method> {
    let options = MethodOptions {
        alpha: args.alpha,
        coefficients: args.coefficients.clone(),
        names: ["--alpha", "--coefficients"],
    };
    Ok(Method::parse(&args.method, "--method")?.with_options(&options)?)
}

/// Runs `luz normals`.
pub fn run(args: Args) -> anyhow::Result<()> {
    args.input.check()?;
    let method = method_of(&args)?;
    if let Method::SmanFile(c) = &method {
        let option = match args.coefficients {
            Some(_) => "--coefficients",
            None => "--method sman:FILE",
        };
        crate::input::check_input_file(option, c)?;
    }
    if let Some(out) = &args.out {
        args.input.check_output(out)?;
        if let Method::SmanFile(c) = &method {
            luz_io::check_not_input(out, [c])?;
        }
    }
    method.estimator()?;
    let mut objects = Vec::new();
    let mut st = Stages::start();
    let mut each = |label: Option<i64>, data: luz_pipeline::Dataset| -> anyhow::Result<()> {
        st.lap("load");
        let out = args.out.as_ref().map(|o| labelled_path(o, label));
        if let Some(out) = &out {
            args.input.check_output(out)?;
        }
        let j = one_surface(&args, &method, &data, label, out.as_deref(), &mut st)?;
        objects.push(j);
        st = Stages::start();
        Ok(())
    };
    match args.input.blocks_or_whole(&args.chunk)? {
        Input::Blocks(volume, side) if method.reach()?.is_some() => {
            st.lap("load");
            objects.push(in_blocks(&args, &method, &volume, side, &mut st)?);
        }
        Input::Blocks(volume, _) => each(
            None,
            luz_pipeline::Dataset::volume(
                &args
                    .input
                    .volume
                    .as_deref()
                    .unwrap_or(std::path::Path::new("volume"))
                    .display()
                    .to_string(),
                &volume.whole()?,
                args.input.threshold,
            )?,
        )?,
        Input::Whole(data) => each(None, data)?,
        Input::Each => args.input.each_dataset(each)?,
    }
    if args.json {
        match objects.as_slice() {
            [j] if j.get("label").is_none() => println!("{j}"),
            all => println!("{}", serde_json::json!({ "labels": all })),
        }
    }
    Ok(())
}

/// One surface of `luz normals`: tracked, placed for `--surface smooth`, given `method`'s
/// normals, written to `out`; prints the text summary (without `--json`) and returns the
/// JSON object.
fn one_surface(
    args: &Args,
    method: &Method,
    data: &luz_pipeline::Dataset,
    label: Option<i64>,
    out: Option<&std::path::Path>,
    st: &mut Stages,
) -> anyhow::Result<serde_json::Value> {
    let show = !args.json;
    let surface = spinner("luz normals: tracking", show, || {
        data.surface(args.surface.surface)
    })?;
    st.lap("surface");
    let step = format!("luz normals: {} normals", method.label());
    let r = spinner(&step, show, || data.normals(method, &surface))?;
    st.lap("normals");
    if let Some(out) = out {
        luz_surface::write_mesh(out, &surface.mesh, Some(&r.normals.normals))
            .with_context(|| format!("writing {}", out.display()))?;
        st.lap("write");
    }
    let mesh = &surface.mesh;
    let mut j = serde_json::json!({
        "method": r.method,
        "vertices": mesh.vertices.len(),
        "fallbacks": r.normals.fallbacks,
        "seconds": r.seconds,
        "cpu_seconds": r.cpu_seconds,
        "track_seconds": surface.seconds,
        "surface": args.surface.surface.name(),
        "surface_seconds": surface.surface_seconds,
        "threshold": data.threshold,
        "source": if data.gray.is_some() { "gray" } else { "binary" },
    });
    let reasons: serde_json::Map<String, serde_json::Value> = r
        .normals
        .reasons
        .iter()
        .map(|(reason, n)| (reason.name().to_string(), (*n).into()))
        .collect();
    j["reasons"] = reasons.into();
    if let Some(l) = label {
        j["label"] = l.into();
    }
    if let Some(p) = &surface.placement {
        j["held_off_level"] = p.held.off_level.into();
        j["held_folds"] = p.held.folds.into();
        j["thin_parts"] = p.thin_parts.into();
    }
    if let Some(s) = &r.stats {
        let o = j.as_object_mut().context("json object")?;
        for (k, v) in s.fields() {
            o.insert(k.into(), serde_json::json!(v));
        }
    }
    st.add_to(&mut j);
    if args.json {
        return Ok(j);
    }
    if let Some(l) = label {
        print!("label {l}: ");
    }
    println!(
        "{}: {} vertices, {} fallbacks, {:.4} s (tracking {:.3} s, {} surface {:.3} s)",
        r.method,
        mesh.vertices.len(),
        r.normals.fallbacks,
        r.seconds,
        surface.seconds,
        args.surface.surface.name(),
        surface.surface_seconds
    );
    for (reason, n) in &r.normals.reasons {
        println!(
            "{n} vertices where the method's assumptions broke: {}",
            reason.name()
        );
    }
    if let Some(p) = &surface.placement {
        println!(
            "placement: {} vertices held back ({} off level, {} against folds)",
            p.held.total(),
            p.held.off_level,
            p.held.folds
        );
    }
    if let Some(s) = &r.stats {
        println!(
            "ms {:.6e}  rms {:.6e}  angle mean {:.4}° p50 {:.4}° p95 {:.4}° p99 {:.4}° max {:.4}°",
            s.ms, s.rms, s.mean_deg, s.p50_deg, s.p95_deg, s.p99_deg, s.max_deg
        );
    }
    if let Some(out) = out {
        println!("wrote {}", out.display());
    }
    println!("whole run {}", st.text());
    Ok(j)
}

/// `luz normals` on a volume file tracked in blocks of `side` voxels
/// ([`luz_pipeline::chunks`]; `method` is local): writes the mesh with its normals, prints
/// the summary and returns its JSON. The per-vertex fallback counts are not kept across
/// blocks (`fallbacks` is null).
fn in_blocks(
    args: &Args,
    method: &Method,
    volume: &crate::input::Blocks,
    side: usize,
    st: &mut Stages,
) -> anyhow::Result<serde_json::Value> {
    use luz_pipeline::chunks::ChunkSettings;
    let kind = args.surface.surface;
    let settings = ChunkSettings::for_source(
        volume.source(),
        args.input.threshold,
        method.clone(),
        kind,
        luz_surface::Connectivity::Six,
    )?;
    let (chunked, seconds) =
        crate::input::in_blocks("luz normals", volume.source(), side, &settings, !args.json)?;
    st.lap("surface_and_normals");
    if let Some(out) = &args.out {
        luz_surface::write_mesh(out, &chunked.mesh, Some(&chunked.normals))
            .with_context(|| format!("writing {}", out.display()))?;
        st.lap("write");
    }
    let vertices = chunked.mesh.vertices.len();
    let mut j = serde_json::json!({
        "method": method.label(),
        "vertices": vertices,
        "fallbacks": null,
        "seconds": seconds,
        "surface": kind.name(),
        "surface_seconds": chunked.placement_seconds,
        "threshold": settings.threshold,
        "source": if settings.gray_range.is_some() { "gray" } else { "binary" },
        "blocks": chunked.tasks,
        "block_side": side,
    });
    st.add_to(&mut j);
    if !args.json {
        println!(
            "{}: {vertices} vertices in {} blocks of {side}³ voxels, {seconds:.3} s (fallbacks are not counted in blocks)",
            method.label(),
            chunked.tasks
        );
        if let Some(out) = &args.out {
            println!("wrote {}", out.display());
        }
        println!("whole run {}", st.text());
    }
    Ok(j)
}
