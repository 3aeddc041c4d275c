//! `luz demo`: runs every part end to end on embedded defaults and writes a gallery page.
//!
//! Each part of the tool (surface, normals, art, pattern, polar, render) exposes
//! `demo(&DemoContext) -> Vec<Figure>`: it writes its files under `ctx.out` and returns one
//! [`Figure`] per picture, chart or table, with a caption, the command that reproduces it
//! and the numbers it measured. This module runs the parts in order, keeps going when one
//! fails (the failure is shown on the page and the exit status is non-zero), and writes
//! `index.html`, a single page that works offline straight from disk. A figure whose file is
//! a viewer data script (`viewer/NAME.viewer.js`) is shown as a row of linked WebGL viewers
//! ([`viewer`]); every run writes the vendored three.js and the viewer code beside the page.
//!
//! **Re-running.** After a part succeeds its figures are recorded in
//! `OUT/.cache/PART.json` with a key made of everything the part's output depends on: the
//! `luz` executable itself (so any code change counts), the mode (`--quick` or full) and the
//! names, sizes and modification times of the files in the data directory. A later run with
//! the same key whose files are all still present reuses the part and says so on the
//! terminal and on the page; `--force` redoes everything.

mod art;
mod blob;
mod compare;
mod normals;
mod pattern;
mod polar;
mod preview;
mod render;
mod smooth;
mod surface;
mod viewer;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `luz demo`.
#[derive(clap::Args)]
pub struct Args {
    /// Output directory (created if missing).
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Smaller sizes and coarser sweeps (finishes in under two minutes).
    #[arg(long)]
    pub quick: bool,
    /// Redo every part, even those whose inputs did not change since the last run.
    #[arg(long)]
    pub force: bool,
}

/// What every demo part receives.
pub struct DemoContext {
    /// Output directory; parts write files below it and refer to them relative to it.
    pub out: PathBuf,
    /// Quick mode: smaller sizes, coarser sweeps.
    pub quick: bool,
    /// The repository's `data/` directory (real volumes and meshes).
    pub data: PathBuf,
}

impl DemoContext {
    /// Path of `name` inside the output directory, creating parent directories.
    pub fn file(&self, name: &str) -> anyhow::Result<PathBuf> {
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
        }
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

type Part = (
    &'static str,
    fn(&DemoContext) -> anyhow::Result<Vec<Figure>>,
);

/// The demo parts in the order they run.
const PARTS: [Part; 9] = [
    ("Surface tracking", surface::demo),
    ("Smooth surfaces", smooth::demo),
    ("Blobs", blob::demo),
    ("Normals", normals::demo),
    ("ART and SMAN", art::demo),
    ("Diffraction patterns", pattern::demo),
    ("Polarization", polar::demo),
    ("Rendering", render::demo),
    ("Normals in renders", compare::demo),
];

/// Runs `luz demo`.
pub fn run(args: Args) -> anyhow::Result<()> {
    crate::paths::create_dir_all(&args.out)?;
    viewer::write_assets(&args.out)?;
    let ctx = DemoContext {
        out: args.out.clone(),
        quick: args.quick,
        data: crate::paths::data_dir(),
    };
    let started = Instant::now();
    let build = build_key();
    let mut figures = Vec::new();
    let mut failures = Vec::new();
    let mut reused = Vec::new();
    for (name, part) in PARTS {
        let t = Instant::now();
        let key = part_key(&build, name, &ctx);
        let cache = PartCache::path(&ctx.out, name);
        if !args.force
            && let Some(cached) = PartCache::load(&cache, &key, &ctx.out)
        {
            eprintln!(
                "luz demo: {name}: inputs unchanged since the last run (same luz build, mode and data); reusing its {} figure(s) (made in {:.1} s; --force redoes it)",
                cached.figures.len(),
                cached.seconds
            );
            figures.extend(cached.figures);
            reused.push(name);
            continue;
        }
        eprintln!("luz demo: {name} …");
        match part(&ctx) {
            Ok(mut f) => {
                let seconds = t.elapsed().as_secs_f64();
                eprintln!("luz demo: {name}: {} figure(s) in {seconds:.1} s", f.len());
                let record = PartCache {
                    key,
                    seconds,
                    figures: f.clone(),
                };
                if let Err(e) = record.store(&cache) {
                    eprintln!("luz demo: could not record {name} for re-runs: {e:#}");
                }
                figures.append(&mut f);
            }
            Err(e) => {
                eprintln!("luz demo: {name} failed: {e:#}");
                failures.push((name, format!("{e:#}")));
            }
        }
    }
    let index = args.out.join("index.html");
    crate::paths::write(
        &index,
        index_html(
            &figures,
            &failures,
            &reused,
            args.quick,
            started.elapsed().as_secs_f64(),
        ),
    )?;
    eprintln!(
        "luz demo: wrote {} ({} figures) in {:.1} s",
        index.display(),
        figures.len(),
        started.elapsed().as_secs_f64()
    );
    if !failures.is_empty() {
        anyhow::bail!("{} demo part(s) failed; see the page", failures.len());
    }
    Ok(())
}

/// What a part's output depends on besides its own inputs: the running executable.
fn build_key() -> String {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    match std::env::current_exe().and_then(std::fs::read) {
        Ok(bytes) => bytes.hash(&mut h),
        // Without the executable's bytes nothing can be known to be unchanged.
        Err(_) => std::time::SystemTime::now().hash(&mut h),
    }
    format!("{:016x}", h.finish())
}

/// The cache key of one part: the build, the part, the mode and the data files' names,
/// sizes and modification times.
fn part_key(build: &str, part: &str, ctx: &DemoContext) -> String {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    (build, part, ctx.quick).hash(&mut h);
    let mut files: Vec<_> = std::fs::read_dir(&ctx.data)
        .map(|d| d.filter_map(Result::ok).collect())
        .unwrap_or_default();
    files.sort_by_key(|e| e.file_name());
    for e in files {
        e.file_name().hash(&mut h);
        if let Ok(m) = e.metadata() {
            m.len().hash(&mut h);
            m.modified().ok().hash(&mut h);
        }
    }
    format!("{build}-{:016x}", h.finish())
}

/// A part's figures recorded for re-runs (module docs).
#[derive(serde::Serialize, serde::Deserialize)]
struct PartCache {
    key: String,
    seconds: f64,
    figures: Vec<Figure>,
}

impl PartCache {
    fn path(out: &Path, part: &str) -> PathBuf {
        let slug: String = part
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() {
                    c.to_ascii_lowercase()
                } else {
                    '-'
                }
            })
            .collect();
        out.join(".cache").join(format!("{slug}.json"))
    }

    /// The record at `path` if its key is `key` and every figure file is still in `out`.
    fn load(path: &Path, key: &str, out: &Path) -> Option<PartCache> {
        let record: PartCache = serde_json::from_slice(&std::fs::read(path).ok()?).ok()?;
        let present = |f: &Figure| {
            std::iter::once(&f.file)
                .chain(&f.links)
                .all(|file| out.join(file).is_file())
        };
        (record.key == key && record.figures.iter().all(present)).then_some(record)
    }

    fn store(&self, path: &Path) -> anyhow::Result<()> {
        if let Some(parent) = path.parent() {
            crate::paths::create_dir_all(parent)?;
        }
        crate::paths::write(path, serde_json::to_vec_pretty(self)?)?;
        Ok(())
    }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn index_html(
    figures: &[Figure],
    failures: &[(&str, String)],
    reused: &[&str],
    quick: bool,
    seconds: f64,
) -> String {
    let mut h = String::new();
    h.push_str(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <title>luz demo</title>\n<style>\n\
         body{font-family:sans-serif;max-width:1200px;margin:auto;padding:1em;color:#222}\n\
         figure{display:inline-block;vertical-align:top;width:560px;margin:0.5em;}\n\
         figure img{max-width:100%;border:1px solid #ccc}\n\
         figcaption{font-size:0.9em}\ncode{background:#f3f3f3;padding:0 0.2em}\n\
         table.n{border-collapse:collapse;font-size:0.85em}\n\
         table.n td{border:1px solid #ddd;padding:0 0.4em}\n.fail{color:#a00}\n\
         figure.viewers{display:block;width:auto}\n\
         .luz-viewers{display:flex;flex-wrap:wrap;gap:8px}\n\
         .luz-viewer canvas{display:block;border:1px solid #ccc;touch-action:none;cursor:grab}\n\
         .luz-viewer-label{font-size:0.9em;text-align:center;padding:0.2em}\n\
         body.viewers-only{padding:4px}\n\
         body.viewers-only>:not(figure.viewers),body.viewers-only figcaption{display:none}\n\
         body.viewers-only figure.viewers{margin:0 0 4px 0}\n\
         </style>\n</head>\n<body>\n<h1>luz demo</h1>\n",
    );
    let _ = writeln!(
        h,
        "<p>Every figure below was made by <code>luz demo{}</code> (this run: {:.1} s{}); \
         each caption gives the command that remakes it alone.</p>",
        if quick { " --quick" } else { "" },
        seconds,
        if reused.is_empty() {
            ""
        } else {
            ", reusing earlier parts"
        }
    );
    if !reused.is_empty() {
        let _ = writeln!(
            h,
            "<p>Reused from an earlier run with the same luz build, mode and data (their \
             figures and numbers are from that run; <code>--force</code> redoes them): {}.</p>",
            escape(&reused.join(", "))
        );
    }
    for (name, err) in failures {
        let _ = writeln!(
            h,
            "<p class=\"fail\">Part <b>{}</b> failed: {}</p>",
            escape(name),
            escape(err)
        );
    }
    let mut section = "";
    let mut viewers = 0;
    for f in figures {
        if f.section != section {
            section = &f.section;
            let _ = writeln!(h, "<h2>{}</h2>", escape(section));
        }
        let is_image = f.file.ends_with(".png") || f.file.ends_with(".svg");
        let viewer_name = f
            .file
            .strip_suffix(viewer::DATA_SUFFIX)
            .map(|p| p.rsplit('/').next().unwrap_or(p));
        if let Some(name) = viewer_name {
            // Turned by viewer.js once the page's scripts ran; one canvas per variant, whose
            // .glb files are the figure's links.
            let variants = f.links.iter().filter(|l| l.ends_with(".glb")).count();
            let _ = writeln!(
                h,
                "<figure class=\"viewers\"{}>\n<div class=\"luz-viewers\" data-mesh=\"{}\" \
                 data-variants=\"{variants}\" data-size=\"{}\"></div>\n\
                 <noscript>The viewers need JavaScript.</noscript>\n\
                 <script src=\"{}\"></script>",
                if viewers == 0 { " id=\"viewers\"" } else { "" },
                escape(name),
                viewer::CANVAS,
                escape(&f.file)
            );
            viewers += 1;
        } else {
            h.push_str("<figure>\n");
        }
        if is_image {
            let _ = writeln!(
                h,
                "<a href=\"{0}\"><img src=\"{0}\" alt=\"{1}\"></a>",
                escape(&f.file),
                escape(&f.title)
            );
        }
        let _ = writeln!(
            h,
            "<figcaption><b>{}</b>. {}<br>Command: <code>{}</code>",
            escape(&f.title),
            escape(&f.caption),
            escape(&f.command)
        );
        if !is_image {
            let _ = write!(h, "<br>File: <a href=\"{0}\">{0}</a>", escape(&f.file));
        }
        if !f.links.is_empty() {
            h.push_str("<br>Download:");
            for l in &f.links {
                let _ = write!(h, " <a href=\"{0}\" download>{0}</a>", escape(l));
            }
        }
        if !f.numbers.is_empty() {
            h.push_str("<table class=\"n\">");
            for (k, v) in &f.numbers {
                let _ = write!(h, "<tr><td>{}</td><td>{}</td></tr>", escape(k), escape(v));
            }
            h.push_str("</table>");
        }
        h.push_str("</figcaption>\n</figure>\n");
    }
    if viewers > 0 {
        let _ = writeln!(
            h,
            "<p>The viewers use three.js (MIT licence, <a href=\"{}\">{}</a>), shipped with \
             the page.</p>\n<script src=\"{}\"></script>\n<script src=\"{}\"></script>",
            viewer::THREE_LICENSE_FILE,
            viewer::THREE_LICENSE_FILE,
            viewer::THREE_FILE,
            viewer::VIEWER_FILE
        );
    }
    // A page opened from disk has nothing to report to; the check only leaves its result
    // where a headless browser (scripts/check-demo-page) can read it.
    h.push_str(
        "<script>\nwindow.addEventListener('load', function () {\n\
         var bad = Array.prototype.filter.call(document.images, function (i) {\n\
         return !i.complete || i.naturalWidth === 0; });\n\
         document.body.setAttribute('data-broken-images', String(bad.length));\n\
         bad.forEach(function (i) { console.error('image did not load: ' + i.src); });\n\
         });\n</script>\n",
    );
    h.push_str("</body>\n</html>\n");
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("luz-demo-test-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn a_recorded_part_is_reused_only_with_the_same_key_and_its_files_present() {
        let out = scratch("cache");
        std::fs::write(out.join("a.png"), b"png").unwrap();
        let record = PartCache {
            key: "k1".into(),
            seconds: 2.5,
            figures: vec![Figure::new("S", "a.png", "A", "caption", "luz x").number("rms", 1e-3)],
        };
        let path = PartCache::path(&out, "ART and SMAN");
        assert!(path.ends_with(".cache/art-and-sman.json"));
        record.store(&path).unwrap();
        let back = PartCache::load(&path, "k1", &out).expect("same key reuses");
        assert_eq!(back.figures.len(), 1);
        assert_eq!(
            back.figures[0].numbers,
            vec![("rms".into(), "0.001".into())]
        );
        assert!(
            PartCache::load(&path, "k2", &out).is_none(),
            "other key redoes"
        );
        std::fs::remove_file(out.join("a.png")).unwrap();
        assert!(
            PartCache::load(&path, "k1", &out).is_none(),
            "missing file redoes"
        );
        let _ = std::fs::remove_dir_all(&out);
    }

    #[test]
    fn the_key_changes_with_the_mode_the_part_and_the_data() {
        let data = scratch("data");
        let ctx = |quick| DemoContext {
            out: data.clone(),
            quick,
            data: data.clone(),
        };
        let k = part_key("b", "Normals", &ctx(true));
        assert_eq!(k, part_key("b", "Normals", &ctx(true)));
        assert_ne!(k, part_key("b", "Normals", &ctx(false)));
        assert_ne!(k, part_key("b", "Blobs", &ctx(true)));
        assert_ne!(k, part_key("c", "Normals", &ctx(true)));
        std::fs::write(data.join("new.raw"), b"1234").unwrap();
        assert_ne!(k, part_key("b", "Normals", &ctx(true)));
        let _ = std::fs::remove_dir_all(&data);
    }

    #[test]
    fn the_page_shows_every_figure_and_names_reused_and_failed_parts() {
        let figures = vec![
            Figure::new("Sec <1>", "x/a.png", "A & B", "cap", "luz a"),
            Figure::new("Sec <1>", "x/t.csv", "Table", "cap", "luz b"),
        ];
        let page = index_html(
            &figures,
            &[("Render", "boom".into())],
            &["Blobs"],
            true,
            3.0,
        );
        assert_eq!(page.matches("<h2>").count(), 1);
        assert!(page.contains("<h2>Sec &lt;1&gt;</h2>"));
        assert!(page.contains("<img src=\"x/a.png\" alt=\"A &amp; B\">"));
        assert!(page.contains("<a href=\"x/t.csv\">x/t.csv</a>"));
        assert!(page.contains("Reused from an earlier run") && page.contains("Blobs"));
        assert!(page.contains("Part <b>Render</b> failed: boom"));
        assert!(page.contains("luz demo --quick"));
        assert!(
            !page.contains("http://") && !page.contains("https://"),
            "offline page"
        );
    }

    #[test]
    fn a_viewer_figure_becomes_linked_viewers_whose_scripts_are_written() {
        let figures = vec![
            Figure::new("S", "a.png", "A", "cap", "luz a"),
            Figure::new("S", "viewer/torus.viewer.js", "Turn", "cap", "luz b")
                .link("viewer/torus_face.glb")
                .link("viewer/torus_gman.glb")
                .link("viewer/torus_sman.glb"),
        ];
        let page = index_html(&figures, &[], &[], true, 1.0);
        assert!(page.contains(
            "<figure class=\"viewers\" id=\"viewers\">\n<div class=\"luz-viewers\" data-mesh=\"torus\" data-variants=\"3\""
        ));
        assert!(page.contains("<script src=\"viewer/torus.viewer.js\"></script>"));
        assert!(page.contains("<a href=\"viewer/torus_sman.glb\" download>"));
        // The page loads the vendored three.js before the viewer code, both classic scripts
        // (no type="module": Chromium blocks module imports from file:// pages).
        let three = page.find("<script src=\"viewer/three.min.js\">").unwrap();
        let code = page.find("<script src=\"viewer/luz-viewer.js\">").unwrap();
        assert!(three < code);
        assert!(!page.contains("type=\"module\""));
        let out = scratch("assets");
        viewer::write_assets(&out).unwrap();
        for file in [
            viewer::THREE_FILE,
            viewer::VIEWER_FILE,
            viewer::THREE_LICENSE_FILE,
        ] {
            assert!(page.contains(file), "{file} not on the page");
            assert!(out.join(file).is_file(), "{file} not written");
        }
        let _ = std::fs::remove_dir_all(&out);
        // A page without viewer figures loads no viewer scripts.
        let plain = index_html(&figures[..1], &[], &[], true, 1.0);
        assert!(!plain.contains("three.min.js") && !plain.contains("class=\"luz-viewers\""));
    }
}
