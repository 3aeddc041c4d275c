//! The gallery of `luz demo`: every part run end to end on embedded defaults, written as
//! a page that works offline straight from disk.
//!
//! Each part (surface, smooth surfaces, blobs, normals, ART, patterns, polarization,
//! renders, normal comparisons) is `fn(&DemoContext) -> Result<Vec<Figure>>`: it writes its
//! files under `ctx.out` and returns one [`Figure`] per picture, chart or table, with a
//! caption, the command that remakes it and the numbers it measured. [`run`] runs the
//! parts in order, keeps going when one fails (the failure is shown on the page), and
//! writes `index.html` ([`page`]). A figure whose file is a viewer data script
//! (`viewer/NAME.viewer.js`) is shown as a row of linked WebGL viewers ([`viewer`]); every
//! run writes the vendored three.js and the viewer code beside the page.
//!
//! **Re-running.** After a part succeeds its figures are recorded in
//! `OUT/.cache/PART.json` with a key made of everything the part's output depends on
//! ([`cache`]): the running executable itself (so any code change counts), the mode
//! (quick or full) and the names, sizes and modification times of the files in the data
//! directory. A later run with the same key whose files are all still present reuses the
//! part and says so in the log and on the page; `force` redoes everything.

mod art;
mod base64;
mod blob;
pub mod cache;
mod compare;
mod normals;
pub mod page;
mod pattern;
mod polar;
mod render;
mod smooth;
mod stokes;
mod surface;
pub mod viewer;

use crate::{Progress, Report, Result};
use cache::PartCache;
use std::path::PathBuf;
use std::time::Instant;

/// What every gallery part receives.
pub struct DemoContext<'a> {
    /// Output directory; parts write files below it and refer to them relative to it.
    pub out: PathBuf,
    /// Quick mode: smaller sizes, coarser sweeps.
    pub quick: bool,
    /// The repository's `data/` directory (real volumes and meshes).
    pub data: PathBuf,
    /// Where progress and log lines go.
    pub report: &'a dyn Report,
}

impl DemoContext<'_> {
    /// The command that remakes the figures of part `slug` alone, in this run's mode and
    /// into `out/`.
    pub fn remake(&self, slug: &str) -> String {
        format!(
            "luz demo{} --only {slug} --out out",
            if self.quick { " --quick" } else { "" }
        )
    }

    /// Path of `name` inside the output directory, creating parent directories.
    pub fn file(&self, name: &str) -> Result<PathBuf> {
        let path = self.out.join(name);
        if let Some(parent) = path.parent() {
            crate::paths::create_dir_all(parent)?;
        }
        Ok(path)
    }
}

/// One item of the gallery: a file under the output directory and what it shows.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Figure {
    /// Section heading the figure belongs to (e.g. "Surface tracking").
    pub section: String,
    /// Path relative to the output directory (PNG or SVG shown as an image; other files linked).
    pub file: String,
    /// Short title.
    pub title: String,
    /// What the figure shows and how to read it.
    pub caption: String,
    /// The `luz …` command that reproduces it.
    pub command: String,
    /// Measured numbers shown under the figure, as (name, value) pairs.
    pub numbers: Vec<(String, String)>,
    /// More files under the output directory linked for download (e.g. the `.glb` meshes
    /// of a viewer figure, one per normal variant).
    #[serde(default)]
    pub links: Vec<String>,
    /// Shown across the page's whole width (rows of panels), not in the two-column flow.
    #[serde(default)]
    pub wide: bool,
    /// What this figure shares with the figures next to it that carry the same text: the
    /// page shows it once, above the first of them, and the caption says only what is
    /// particular to the figure.
    #[serde(default)]
    pub lead: String,
}

impl Figure {
    /// A figure with no numbers yet.
    pub fn new(section: &str, file: &str, title: &str, caption: &str, command: &str) -> Self {
        Figure {
            section: section.into(),
            file: file.into(),
            title: title.into(),
            caption: caption.into(),
            command: command.into(),
            numbers: Vec::new(),
            links: Vec::new(),
            wide: false,
            lead: String::new(),
        }
    }

    /// Shows the figure across the page's whole width.
    pub fn wide(mut self) -> Self {
        self.wide = true;
        self
    }

    /// Sets the text the figure shares with its neighbours ([`Figure::lead`]).
    pub fn lead(mut self, text: &str) -> Self {
        self.lead = text.into();
        self
    }

    /// Adds a file linked for download.
    pub fn link(mut self, file: &str) -> Self {
        self.links.push(file.into());
        self
    }

    /// Adds a measured number.
    pub fn number(mut self, name: &str, value: impl std::fmt::Display) -> Self {
        self.numbers.push((name.into(), value.to_string()));
        self
    }
}

/// A part: its slug (`luz demo --only SLUG`), its name (the page section) and what makes
/// its figures.
type Part = (
    &'static str,
    &'static str,
    fn(&DemoContext) -> Result<Vec<Figure>>,
);

/// The gallery parts in the order they run.
const PARTS: [Part; 9] = [
    (surface::PART, "Surface tracking", surface::demo),
    (smooth::PART, "Smooth surfaces", smooth::demo),
    (blob::PART, "Blobs", blob::demo),
    (normals::PART, "Normals", normals::demo),
    (art::PART, "ART and SMAN", art::demo),
    (pattern::PART, "Diffraction patterns", pattern::demo),
    (polar::PART, "Polarization", polar::demo),
    (render::PART, "Rendering", render::demo),
    (compare::PART, "Normals in renders", compare::demo),
];

/// The slugs of the parts, in the order they run (`luz demo --only`).
pub fn part_slugs() -> Vec<&'static str> {
    PARTS.iter().map(|p| p.0).collect()
}

/// What a gallery run makes.
#[derive(Debug, Clone)]
pub struct Settings {
    /// Output directory (created if missing).
    pub out: PathBuf,
    /// Smaller sizes and coarser sweeps.
    pub quick: bool,
    /// Redo every part, even those whose inputs did not change since the last run.
    pub force: bool,
    /// The repository's `data/` directory ([`crate::paths::data_dir`]).
    pub data: PathBuf,
    /// Only the parts with these slugs ([`part_slugs`]); every part when empty.
    pub only: Vec<String>,
}

/// What a gallery run did.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The page written.
    pub index: PathBuf,
    /// Figures on it.
    pub figures: usize,
    /// Parts that failed, with their messages (shown on the page).
    pub failures: Vec<(String, String)>,
    /// Wall seconds of the run.
    pub seconds: f64,
}

/// Runs every part (reusing those whose inputs did not change, unless `settings.force`)
/// and writes the page; progress (parts done) and the log go to `report`. A failing part
/// does not stop the run: it is listed in [`Outcome::failures`] and on the page.
pub fn run(settings: &Settings, report: &dyn Report) -> Result<Outcome> {
    for slug in &settings.only {
        crate::error::ensure!(
            part_slugs().contains(&slug.as_str()),
            "--only {slug}: no such part (the parts: {})",
            part_slugs().join(", ")
        );
    }
    let parts: Vec<Part> = PARTS
        .into_iter()
        .filter(|p| settings.only.is_empty() || settings.only.iter().any(|s| s == p.0))
        .collect();
    crate::paths::create_dir_all(&settings.out)?;
    viewer::write_assets(&settings.out)?;
    let ctx = DemoContext {
        out: settings.out.clone(),
        quick: settings.quick,
        data: settings.data.clone(),
        report,
    };
    let started = Instant::now();
    let build = cache::build_key();
    let mut figures = Vec::new();
    let mut failures = Vec::new();
    let mut reused = Vec::new();
    for (done, &(_, name, part)) in parts.iter().enumerate() {
        report.progress(Progress {
            step: "luz demo",
            done: done as u64,
            total: parts.len() as u64,
            unit: "parts",
        });
        match run_part(&ctx, name, part, &build, settings.force) {
            PartRun::Reused(mut f) => {
                figures.append(&mut f);
                reused.push(name);
            }
            PartRun::Made(mut f) => figures.append(&mut f),
            PartRun::Failed(message) => failures.push((name.to_string(), message)),
        }
    }
    report.progress(Progress {
        step: "luz demo",
        done: parts.len() as u64,
        total: parts.len() as u64,
        unit: "parts",
    });
    let index = settings.out.join("index.html");
    crate::paths::write(
        &index,
        page::index_html(
            &figures,
            &failures,
            &reused,
            &page::Run {
                quick: settings.quick,
                only: &settings.only,
                seconds: started.elapsed().as_secs_f64(),
            },
        ),
    )?;
    Ok(Outcome {
        index,
        figures: figures.len(),
        failures,
        seconds: started.elapsed().as_secs_f64(),
    })
}

/// How one part went.
enum PartRun {
    /// Its recorded figures were reused.
    Reused(Vec<Figure>),
    /// It ran and made these figures.
    Made(Vec<Figure>),
    /// It failed with this message.
    Failed(String),
}

/// Runs (or reuses) one part and records it for re-runs.
fn run_part(
    ctx: &DemoContext,
    name: &str,
    part: fn(&DemoContext) -> Result<Vec<Figure>>,
    build: &str,
    force: bool,
) -> PartRun {
    let report = ctx.report;
    let t = Instant::now();
    let key = cache::part_key(build, name, ctx.quick, &ctx.data);
    let path = PartCache::path(&ctx.out, name);
    if !force && let Some(cached) = PartCache::load(&path, &key, &ctx.out) {
        report.line(&format!(
            "luz demo: {name}: inputs unchanged since the last run (same luz build, mode and data); reusing its {} figure(s) (made in {:.1} s; --force redoes it)",
            cached.figures.len(),
            cached.seconds
        ));
        return PartRun::Reused(cached.figures);
    }
    report.line(&format!("luz demo: {name} …"));
    match part(ctx) {
        Ok(f) => {
            let seconds = t.elapsed().as_secs_f64();
            report.line(&format!(
                "luz demo: {name}: {} figure(s) in {seconds:.1} s",
                f.len()
            ));
            let record = PartCache {
                key,
                seconds,
                figures: f.clone(),
            };
            if let Err(e) = record.store(&path) {
                report.line(&format!(
                    "luz demo: could not record {name} for re-runs: {}",
                    crate::message(&e)
                ));
            }
            PartRun::Made(f)
        }
        Err(e) => {
            let message = crate::message(&e);
            report.line(&format!("luz demo: {name} failed: {message}"));
            PartRun::Failed(message)
        }
    }
}

/// Scratch directories for the tests of the parts.
#[cfg(test)]
pub(crate) fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("luz-lab-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The repository's data directory, for the tests of the parts.
#[cfg(test)]
pub(crate) fn test_context(out: &std::path::Path) -> DemoContext<'static> {
    DemoContext {
        out: out.to_path_buf(),
        quick: true,
        data: crate::paths::data_dir(),
        report: &crate::Quiet,
    }
}
