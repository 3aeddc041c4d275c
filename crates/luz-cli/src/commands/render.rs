//! `luz render`: renders a TOML scene file (which may hold `type = "volume"` shapes), a
//! built-in scene, or — the main user job — a volume file or phantom in one step: tracked,
//! given normals and rendered with the thesis's comparison lighting; several methods make a
//! labelled side-by-side panel (the thesis's Fig 4.3/4.4).

use crate::input::InputArgs;
use crate::progress::spinner;
use crate::stages::Stages;
use anyhow::{Context as _, bail};
use luz_pipeline::Method;
use luz_pipeline::comparison::{View, render_panels};
use luz_trace::scene_file::{self, ShapeExtension};
use luz_trace::{RenderStats, ToneMap};
use std::path::{Path, PathBuf};

/// Arguments of `luz render`.
#[derive(clap::Args)]
pub struct Args {
    /// Scene file (TOML; see crates/luz-trace/scenes/). Its shapes may include
    /// `type = "volume"` (a tracked voxel surface with computed normals).
    pub scene: Option<PathBuf>,
    /// Render a built-in scene instead (see --list).
    #[arg(long)]
    pub example: Option<String>,
    /// List the built-in scenes and exit.
    #[arg(long)]
    pub list: bool,
    /// Render a volume or phantom instead: --volume FILE [--threshold T] or --phantom
    /// ball|torus [--size D], with a camera that frames it and the thesis's comparison
    /// lighting (Phong without ambient, one light near the camera).
    #[command(flatten)]
    pub input: InputArgs,
    /// Surface for --volume/--phantom.
    #[command(flatten)]
    pub surface: crate::input::SurfaceArg,
    /// Normal method(s) for --volume/--phantom: one method, or several separated by commas
    /// for a labelled side-by-side panel (e.g. face-average,gman,sman).
    #[arg(long, default_value = "gman")]
    pub normals: String,
    /// Side of each square panel in pixels (--volume/--phantom).
    #[arg(long, default_value_t = 480)]
    pub resolution: u32,
    /// Output image: .png (sRGB) or .exr (linear; polarized renders add s0..s3 layers).
    #[arg(long, default_value = "render.png")]
    pub out: PathBuf,
    /// Samples per pixel (overrides the scene).
    #[arg(long)]
    pub spp: Option<u32>,
    /// Sampler seed (overrides the scene).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Exposure multiplier for the PNG.
    #[arg(long, default_value_t = 1.0, value_parser = crate::input::positive_f32)]
    pub exposure: f32,
    /// Print a JSON summary {"seconds","rays","mrays_per_s","polarized", …} on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Checks the output path's extension before any work: `.png`, or `.exr` where allowed.
fn check_output(out: &Path, exr: bool) -> anyhow::Result<()> {
    match out.extension().and_then(|e| e.to_str()) {
        Some("png") => Ok(()),
        Some("exr") if exr => Ok(()),
        _ if exr => bail!("--out {}: must end in .png or .exr", out.display()),
        _ => bail!(
            "--out {}: a side-by-side panel must end in .png",
            out.display()
        ),
    }
}

/// Runs `luz render`.
pub fn run(args: Args) -> anyhow::Result<()> {
    if args.list {
        for s in luz_lab::scenes::list()? {
            println!("{:25} {}", s.name, s.description);
        }
        return Ok(());
    }
    if args.input.phantom.is_some() || args.input.volume.is_some() {
        if args.scene.is_some() || args.example.is_some() {
            bail!("give a scene file, --example NAME or --volume/--phantom, not several");
        }
        // The volume comparison renders one sample at each pixel centre, with no sampler.
        for (given, name) in [
            (args.spp.is_some(), "--spp"),
            (args.seed.is_some(), "--seed"),
        ] {
            if given {
                bail!(
                    "{name} applies to scene renders only: --volume/--phantom renders one \
                     sample at each pixel centre"
                );
            }
        }
        return render_volume(&args);
    }
    check_output(&args.out, true)?;
    let mut st = Stages::start();
    let path = match (&args.scene, &args.example) {
        (Some(path), None) => path.clone(),
        (None, Some(name)) => luz_lab::scenes::find(name)?.path,
        (Some(_), Some(_)) => bail!("give either a scene file or --example, not both"),
        (None, None) => bail!("give a scene file, --example NAME, --volume FILE or --list"),
    };
    if let Some(spp) = args.spp {
        anyhow::ensure!(
            (1..=luz_trace::MAX_SPP).contains(&spp),
            "--spp {spp}: must lie in 1..={} (the limit of samples per pixel)",
            luz_trace::MAX_SPP
        );
    }
    // Every file the scene names, before any work; the material libraries its meshes name
    // are known once they are read, and checked before the render starts.
    let extensions: [&dyn ShapeExtension; 1] = [&luz_pipeline::VolumeShapes];
    luz_io::check_not_input(&args.out, scene_file::named_inputs(&path, &extensions)?)?;
    let show = !args.json;
    // Reading builds the volume shapes of the file (tracking, normals, SMAN fits).
    let file = spinner("luz render: reading the scene", show, || {
        scene_file::read(&path, &extensions)
    })?;
    st.lap("load");
    let mut inputs = file.inputs.clone();
    let base = path.parent().unwrap_or(Path::new("."));
    let mut scene = spinner("luz render: building the scene", show, || {
        file.build_reporting(base, &mut inputs)
    })?;
    luz_io::check_not_input(&args.out, &inputs)?;
    if let Some(spp) = args.spp {
        luz_trace::check_camera_samples(scene.camera.width, scene.camera.height, spp, "--spp")?;
        scene.settings.spp = spp;
    }
    if let Some(seed) = args.seed {
        scene.settings.seed = seed;
    }
    let (w, h) = (scene.camera.width, scene.camera.height);
    luz_io::check_memory(
        &format!("the {w} × {h} film of the render"),
        luz_trace::Image::memory_estimate(w, h, scene.needs_polarization()),
    )?;
    st.lap("build");
    let bar = crate::progress::Bars::single("luz render", 0, "tiles", !args.json);
    let (image, stats) = luz_trace::render_with_progress(&scene, &|done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    });
    bar.finish_and_clear();
    st.lap("render");
    image.write(
        &args.out,
        ToneMap::Clamp {
            exposure: args.exposure,
        },
    )?;
    st.lap("write");
    if args.json {
        println!("{}", summary_json(&stats, &st));
    } else {
        eprintln!(
            "luz render: {} ({}x{}, {} spp) {}; {} rays, {:.2} Mrays/s{}",
            args.out.display(),
            image.width,
            image.height,
            scene.settings.spp,
            st.text(),
            stats.rays,
            stats.mrays_per_s(),
            if stats.polarized { ", polarized" } else { "" }
        );
    }
    Ok(())
}

/// `{"seconds", "load_s", "build_s", "render_s", "write_s", "rays", …}`: `seconds` is the
/// whole time, the sum of the stages; the ray rate is of the render alone.
fn summary_json(s: &RenderStats, st: &Stages) -> serde_json::Value {
    let mut j = serde_json::json!({
        "rays": s.rays,
        "mrays_per_s": s.mrays_per_s(),
        "polarized": s.polarized,
    });
    st.add_to(&mut j);
    j["seconds"] = j["total_seconds"].clone();
    j
}

/// `luz render --volume FILE --normals a,b,c`: track, assign each method's normals, render
/// one framed panel per method and write the image or the labelled row.
fn render_volume(args: &Args) -> anyhow::Result<()> {
    let methods = args
        .normals
        .split(',')
        .map(|m| Method::parse(m.trim(), "--normals"))
        .collect::<Result<Vec<_>, _>>()?;
    check_output(&args.out, methods.len() == 1)?;
    args.input.check_output(&args.out)?;
    anyhow::ensure!(
        (16..=4096).contains(&args.resolution),
        "--resolution {}: must be between 16 and 4096 pixels",
        args.resolution
    );
    let estimators = methods
        .iter()
        .map(Method::estimator)
        .collect::<Result<Vec<_>, _>>()?;
    let show = !args.json;
    let mut st = Stages::start();
    let data = spinner("luz render: reading the volume", show, || {
        args.input.dataset()
    })?;
    st.lap("load");
    let surface = spinner("luz render: tracking", show, || {
        data.surface(args.surface.surface)
    })?;
    let mut runs = Vec::with_capacity(estimators.len());
    for (m, e) in methods.iter().zip(&estimators) {
        if !args.json {
            eprintln!("luz render: {} normals …", e.name());
        }
        let step = format!("luz render: {} normals", e.name());
        runs.push(
            spinner(&step, show, || data.normals(m, &surface))
                .with_context(|| format!("{} normals", e.name()))?,
        );
    }
    st.lap("build");
    let normals: Vec<&[glam::DVec3]> = runs.iter().map(|r| r.normals.normals.as_slice()).collect();
    let panels = spinner("luz render: rendering", show, || {
        render_panels(&surface.mesh, &normals, &View::oblique(), args.resolution)
    })?;
    st.lap("render");
    let tone = ToneMap::Clamp {
        exposure: args.exposure,
    };
    if let [(image, _)] = panels.as_slice() {
        image.write(&args.out, tone)?;
    } else {
        let images: Vec<Vec<u8>> = panels.iter().map(|(i, _)| i.to_srgb8(tone)).collect();
        let labels: Vec<&str> = methods.iter().map(Method::label).collect();
        luz_lab::panel::write_row(&args.out, &images, &labels, args.resolution)?;
    }
    st.lap("write");
    let render_seconds: f64 = panels.iter().map(|(_, s)| s.seconds).sum();
    if args.json {
        let methods: Vec<serde_json::Value> = runs
            .iter()
            .map(|r| {
                let mut j = serde_json::json!({
                    "method": r.method,
                    "seconds": r.seconds,
                    "fallbacks": r.normals.fallbacks,
                });
                if let Some(s) = &r.stats {
                    j["rms"] = s.rms.into();
                    j["mean_deg"] = s.mean_deg.into();
                }
                j
            })
            .collect();
        let mut j = serde_json::json!({
                "out": args.out.display().to_string(),
                "vertices": surface.mesh.vertices.len(),
                "quads": surface.mesh.quads.len(),
                "threshold": data.threshold,
                "track_seconds": surface.seconds,
                "surface": args.surface.surface.name(),
                "surface_seconds": surface.surface_seconds,
                "render_seconds": render_seconds,
                "methods": methods,
        });
        st.add_to(&mut j);
        j["seconds"] = j["total_seconds"].clone();
        println!("{j}");
    } else {
        eprintln!(
            "luz render: {} ({} quads; {} panel(s) of {}²) {}",
            args.out.display(),
            surface.mesh.quads.len(),
            panels.len(),
            args.resolution,
            st.text()
        );
    }
    Ok(())
}
