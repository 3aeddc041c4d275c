//! The input options that several commands share: a phantom or a volume file, and the one
//! threshold rule (`luz_surface::segment`); and the checks every command runs before its
//! work starts: options that do not apply are errors ([`refuse_unused`]), input paths exist
//! and are regular files or directories ([`check_input_file`], [`check_input_dir`]).
//!
//! Options of the phantom (`--size`, `--tube`, `--margin`, `--gray`) conflict with
//! `--volume`, and those of a volume (`--threshold`, `--label`) with `--phantom`. The
//! conflicts are stated both ways on purpose: clap counts a `requires` as met when the
//! required option conflicts with one that is present, so `requires = "volume"` alone let
//! `--phantom ball --threshold 3` through and dropped the threshold.

use luz_pipeline::{Dataset, SurfaceKind};
use luz_surface::{Phantom, PhantomKind};
use std::path::PathBuf;

/// The help text of `--threshold`, the same for every command.
pub const THRESHOLD_HELP: &str = "Threshold for --volume: a voxel is object iff its value is >= t. \
Default: midway between the smallest and largest finite value; a constant volume, or a \
threshold that selects no voxel, is an error";

fn phantom_kind(s: &str) -> Result<PhantomKind, String> {
    s.parse()
        .map_err(|e: luz_surface::SurfaceError| e.to_string())
}

/// `--phantom … --size … --tube … --margin … --gray` or `--volume … --threshold …`.
#[derive(clap::Args, Debug, Clone)]
pub struct InputArgs {
    /// Analytic phantom: `ball` or `torus` (errors are measured against its analytic
    /// normals).
    #[arg(long, value_parser = phantom_kind, conflicts_with = "volume")]
    pub phantom: Option<PhantomKind>,
    /// Phantom size D: lattice points along the outer diameter.
    #[arg(long, default_value_t = 61, conflicts_with = "volume")]
    pub size: usize,
    /// Torus tube radius r in voxels (then R = D/2 − r); default r = D/6, R = D/3.
    #[arg(long, requires = "phantom", conflicts_with = "volume", value_parser = positive)]
    pub tube: Option<f64>,
    /// Background voxels on every side of a phantom.
    #[arg(long, default_value_t = Phantom::DEFAULT_MARGIN, requires = "phantom", conflicts_with = "volume")]
    pub margin: usize,
    /// Use the partial-volume (gray-level) phantom, 8³ samples per voxel: estimators and
    /// fits read its gray levels on the voxel-centre surface (`luz surface` tracks it
    /// thresholded at 0.5).
    #[arg(long, requires = "phantom", conflicts_with = "volume")]
    pub gray: bool,
    #[arg(long, help = format!("Volume file: {}", luz_surface::io::VOLUME_FORMATS))]
    pub volume: Option<PathBuf>,
    #[arg(long, help = THRESHOLD_HELP, requires = "volume", conflicts_with = "phantom", value_parser = finite)]
    pub threshold: Option<f64>,
    /// Label map input: the surface of the voxels equal to N (`--label 3`), or of every
    /// label other than 0, each as its own surface (`--label all`: `luz surface` and `luz
    /// normals`; outputs get `_labelN` before the extension). Estimators read the label's
    /// 0/1 indicator. Shared boundaries are meshed once per label, on the same faces.
    #[arg(long, requires = "volume", conflicts_with_all = ["threshold", "phantom"], value_parser = label_choice)]
    pub label: Option<LabelChoice>,
}

/// `--label N` or `--label all`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LabelChoice {
    /// One label.
    One(i64),
    /// Every label other than 0.
    All,
}

fn label_choice(s: &str) -> Result<LabelChoice, String> {
    match s.trim() {
        "all" => Ok(LabelChoice::All),
        t => t
            .parse::<i64>()
            .map(LabelChoice::One)
            .map_err(|_| format!("{s:?} is neither a whole number nor `all`")),
    }
}

impl InputArgs {
    /// The phantom these options describe, if any.
    pub fn phantom(&self) -> anyhow::Result<Option<Phantom>> {
        let Some(kind) = self.phantom else {
            return Ok(None);
        };
        let mut p = Phantom::new(kind, self.size)?.with_margin(self.margin)?;
        if let Some(t) = self.tube {
            p = p.with_tube(t)?;
        }
        Ok(Some(p))
    }

    /// The files these options read: the volume and, for raw volumes, its JSON sidecar.
    pub fn files(&self) -> Vec<PathBuf> {
        match &self.volume {
            Some(v) => vec![v.clone(), luz_surface::io::sidecar_path(v)],
            None => Vec::new(),
        }
    }

    /// Refuses an output `out` that is one of the input files (after resolving links and
    /// relative paths), a directory, or in a directory that does not exist, before any
    /// work starts ([`check_output_path`]).
    pub fn check_output(&self, out: &std::path::Path) -> anyhow::Result<()> {
        check_output_path("--out", out)?;
        Ok(luz_io::check_not_input(out, self.files())?)
    }

    /// Checks the input before any work: `--volume` exists and is a regular file or a
    /// directory (a DICOM series), never a FIFO or a device, and the phantom options
    /// describe a phantom.
    pub fn check(&self) -> anyhow::Result<()> {
        if let Some(v) = &self.volume {
            match std::fs::metadata(v) {
                Ok(m) if m.is_dir() => {}
                _ => check_input_file("--volume", v)?,
            }
        }
        self.phantom()?;
        Ok(())
    }

    /// The dataset: the phantom (gray levels with `--gray`) or the volume file segmented
    /// by the threshold rule.
    pub fn dataset(&self) -> anyhow::Result<Dataset> {
        match (self.phantom()?, &self.volume, self.label) {
            (Some(p), None, _) => Ok(Dataset::phantom(&p, self.gray)?),
            (None, Some(path), None) => Ok(Dataset::read(path, self.threshold)?),
            (None, Some(path), Some(LabelChoice::One(l))) => {
                let v = std::sync::Arc::new(luz_surface::read_volume(path)?);
                Ok(Dataset::label(&path.display().to_string(), &v, l)?)
            }
            (None, Some(_), Some(LabelChoice::All)) => anyhow::bail!(
                "--label all makes one surface per label; this command takes one surface: give --label N"
            ),
            _ => anyhow::bail!("give --phantom ball|torus [--size D] or --volume FILE"),
        }
    }

    /// Every dataset these options describe, each with its label (`None` unless
    /// `--label all`): one per label of a label map, else the one [`Self::dataset`].
    /// Calls `each` in label order, building one dataset at a time.
    pub fn each_dataset(
        &self,
        mut each: impl FnMut(Option<i64>, Dataset) -> anyhow::Result<()>,
    ) -> anyhow::Result<()> {
        match (&self.volume, self.label) {
            (Some(path), Some(LabelChoice::All)) => {
                let v = std::sync::Arc::new(luz_surface::read_volume(path)?);
                let labels = luz_surface::labels(&v)?;
                anyhow::ensure!(
                    !labels.is_empty(),
                    "--label all: {} has no voxel with a label other than 0",
                    path.display()
                );
                for l in labels {
                    each(
                        Some(l.value),
                        Dataset::label(&path.display().to_string(), &v, l.value)?,
                    )?;
                }
                Ok(())
            }
            _ => each(None, self.dataset()?),
        }
    }
}

/// `--chunk`: how `luz surface` and `luz normals` track a volume file.
#[derive(clap::Args, Debug, Clone)]
pub struct ChunkArg {
    /// Track a volume file in blocks of SIDE voxels, each read with the halo its method
    /// needs, in parallel, and stitched by global vertex keys (the same surface and
    /// normals): only the volume in the type its file holds and the running blocks are in
    /// memory, not 6 bytes per voxel. `auto` (default) does so for volumes of more than
    /// 256³ voxels, in blocks of 128; `0` tracks the whole volume at once. Label maps and
    /// phantoms are tracked whole; SMAN (not local) refuses blocks.
    #[arg(long, default_value = "auto", value_parser = chunk_choice)]
    pub chunk: ChunkChoice,
}

/// A `--chunk` value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ChunkChoice {
    /// Blocks of 128 for volumes over 256³ voxels.
    Auto,
    /// Blocks of this side (0: the whole volume).
    Side(usize),
}

fn chunk_choice(s: &str) -> Result<ChunkChoice, String> {
    match s.trim() {
        "auto" => Ok(ChunkChoice::Auto),
        t => t
            .parse::<usize>()
            .map(ChunkChoice::Side)
            .map_err(|_| format!("{s:?} is neither `auto` nor a side in voxels")),
    }
}

impl ChunkArg {
    /// The block side for a volume of `voxels`, or `None` to track it whole.
    pub fn side_for(&self, voxels: usize) -> Option<usize> {
        match self.chunk {
            ChunkChoice::Auto => (voxels > 256 * 256 * 256).then_some(128),
            ChunkChoice::Side(0) => None,
            ChunkChoice::Side(n) => Some(n),
        }
    }
}

/// Tracks `volume` in blocks of `side` voxels with `settings`
/// ([`luz_pipeline::chunks::track_in_chunks`]) under a progress bar of the blocks labelled
/// `step` (on a terminal, with `show`): the result and its wall seconds.
pub fn in_blocks(
    step: &str,
    volume: &dyn luz_pipeline::chunks::BlockSource,
    side: usize,
    settings: &luz_pipeline::chunks::ChunkSettings,
    show: bool,
) -> anyhow::Result<(luz_pipeline::chunks::Chunked, f64)> {
    let bar = crate::progress::Bars::single(&format!("{step}: blocks"), 0, "blocks", show);
    let t = std::time::Instant::now();
    let chunked = luz_pipeline::chunks::track_in_chunks(volume, side, settings, &|done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    })?;
    bar.finish_and_clear();
    Ok((chunked, t.elapsed().as_secs_f64()))
}

/// A volume file to track in blocks: in memory in the type it holds, or read in place a
/// block at a time (raw files with a sidecar, raw-encoded NRRD: [`luz_surface::VoxelFile`]),
/// so that a volume larger than memory can be tracked.
pub enum Blocks {
    /// Read whole, in the type its file holds.
    Memory(luz_surface::AnyVolume),
    /// Read block by block from its file.
    File(luz_surface::VoxelFile),
}

impl Blocks {
    /// Where the blocks come from.
    pub fn source(&self) -> &dyn luz_pipeline::chunks::BlockSource {
        match self {
            Blocks::Memory(v) => v,
            Blocks::File(f) => f,
        }
    }

    /// The whole volume, read from its file if it is not in memory (for methods that are
    /// not local).
    pub fn whole(self) -> anyhow::Result<luz_surface::AnyVolume> {
        Ok(match self {
            Blocks::Memory(v) => v,
            Blocks::File(f) => luz_surface::read_volume(f.path())?,
        })
    }
}

/// What a command that can track in blocks runs on ([`InputArgs::blocks_or_whole`]).
pub enum Input {
    /// A volume file, to track in blocks of this side.
    Blocks(Blocks, usize),
    /// A volume file to track whole.
    Whole(Dataset),
    /// Phantoms and label maps: [`InputArgs::each_dataset`].
    Each,
}

impl InputArgs {
    /// A volume file (no label map) read in the type its file holds, to track in blocks
    /// when `chunk` says so, or as its dataset; [`Input::Each`] for the other inputs.
    pub fn blocks_or_whole(&self, chunk: &ChunkArg) -> anyhow::Result<Input> {
        match (self.phantom, &self.volume, self.label) {
            (None, Some(path), None) if chunk.chunk != ChunkChoice::Side(0) => {
                if let Some(file) = luz_surface::VoxelFile::open(path)?
                    && let Some(side) = chunk.side_for(file.dims().iter().product())
                {
                    return Ok(Input::Blocks(Blocks::File(file), side));
                }
                let v = luz_surface::read_volume(path)?;
                let voxels = v.dims().iter().product();
                Ok(match chunk.side_for(voxels) {
                    Some(side) => Input::Blocks(Blocks::Memory(v), side),
                    None => Input::Whole(Dataset::volume(
                        &path.display().to_string(),
                        &v,
                        self.threshold,
                    )?),
                })
            }
            _ => Ok(Input::Each),
        }
    }
}

/// Fails when `option` was given although it does not apply; `why` says what it needs.
/// Options are never dropped silently (docs/limits.md).
pub fn refuse_unused(given: bool, option: &str, why: &str) -> anyhow::Result<()> {
    anyhow::ensure!(!given, "{option} does not apply here: {why}");
    Ok(())
}

/// Fails unless `path`, the value of `option`, is a regular file: it is missing, a
/// directory, or a FIFO, socket or device (which could block or never end). Call it
/// before any work starts.
pub fn check_input_file(option: &str, path: &std::path::Path) -> anyhow::Result<()> {
    luz_io::check_input_file(path).map_err(|e| anyhow::anyhow!("{option}: {e}"))
}

/// Fails unless a file can be written at `path`, the value of `option`: it is not a
/// directory, and its directory exists (so a long run does not end in "No such file or
/// directory"). Writing itself stays atomic and may still fail (a full disk).
pub fn check_output_path(option: &str, path: &std::path::Path) -> anyhow::Result<()> {
    if path.is_dir() {
        anyhow::bail!(
            "{option}: {} is a directory, expected a file",
            path.display()
        );
    }
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => std::path::Path::new("."),
    };
    match std::fs::metadata(dir) {
        Ok(m) if m.is_dir() => Ok(()),
        Ok(_) => anyhow::bail!("{option}: {} is not a directory", dir.display()),
        Err(e) => anyhow::bail!("{option}: cannot write {}: {e}", path.display()),
    }
}

/// Fails unless `path`, the value of `option`, is a directory.
pub fn check_input_dir(option: &str, path: &std::path::Path) -> anyhow::Result<()> {
    match std::fs::metadata(path) {
        Ok(m) if m.is_dir() => Ok(()),
        Ok(_) => anyhow::bail!("{option}: {} is not a directory", path.display()),
        Err(e) => anyhow::bail!("{option}: cannot open {}: {e}", path.display()),
    }
}

/// `out` with `_labelN` before its extension (`mesh.ply` → `mesh_label3.ply`), or `out`
/// itself for `None`.
pub fn labelled_path(out: &std::path::Path, label: Option<i64>) -> PathBuf {
    match label {
        None => out.to_path_buf(),
        Some(l) => {
            let stem = out
                .file_stem()
                .map(|s| s.to_string_lossy())
                .unwrap_or_default();
            let name = match out.extension() {
                Some(e) => format!("{stem}_label{l}.{}", e.to_string_lossy()),
                None => format!("{stem}_label{l}"),
            };
            out.with_file_name(name)
        }
    }
}

/// `--surface voxel|smooth`, for the commands that make a surface.
#[derive(clap::Args, Debug, Clone)]
pub struct SurfaceArg {
    /// Surface: `voxel` (the tracked quads, vertices at voxel corners) or `smooth` (each
    /// vertex moved inside its cell onto the level set of the voxels' blob expansion,
    /// corrected for curvature, with that field's normal there; same quads and topology).
    #[arg(long, default_value = "voxel", value_parser = surface_kind)]
    pub surface: SurfaceKind,
}

fn surface_kind(s: &str) -> Result<SurfaceKind, String> {
    SurfaceKind::parse(s, "--surface").map_err(|e| e.to_string())
}

/// A clap value parser: a finite number (NaN and ±inf are refused, naming the option).
pub fn finite(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(v) => Err(format!("{v} is not a finite number")),
        Err(e) => Err(format!("{s:?} is not a number ({e})")),
    }
}

/// A clap value parser: a finite number > 0.
pub fn positive(s: &str) -> Result<f64, String> {
    let v = finite(s)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(format!("{v} must be > 0"))
    }
}

/// A clap value parser: a finite number ≥ 0.
pub fn non_negative(s: &str) -> Result<f64, String> {
    let v = finite(s)?;
    if v >= 0.0 {
        Ok(v)
    } else {
        Err(format!("{v} must be >= 0"))
    }
}

/// A clap value parser: a finite f32 > 0 (that f32 can hold).
pub fn positive_f32(s: &str) -> Result<f32, String> {
    let v = positive(s)?;
    if v <= f64::from(f32::MAX) {
        Ok(v as f32)
    } else {
        Err(format!("{v} is too large"))
    }
}
