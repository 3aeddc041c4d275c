//! The gallery page: one offline HTML file with every figure, its caption, the command
//! that remakes it and its numbers; viewer figures become rows of linked WebGL viewers.

use super::{Figure, viewer};
use std::fmt::Write as _;

/// `s` with the HTML special characters escaped.
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// What the page says of the run that made it.
pub struct Run<'a> {
    /// Quick mode.
    pub quick: bool,
    /// The parts it was limited to (`--only`); empty for all.
    pub only: &'a [String],
    /// Its wall seconds.
    pub seconds: f64,
}

/// The page of `figures` (in order, a heading per section), the `failures` of parts that
/// failed, the parts `reused` from an earlier run, and the `run` that made them.
pub fn index_html(
    figures: &[Figure],
    failures: &[(String, String)],
    reused: &[&str],
    run: &Run,
) -> String {
    let (quick, seconds) = (run.quick, run.seconds);
    let mut h = String::new();
    h.push_str(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <title>luz demo</title>\n<style>\n\
         body{font-family:sans-serif;max-width:1200px;margin:auto;padding:1em;color:#222}\n\
         figure{display:inline-block;vertical-align:top;width:560px;margin:0.5em;}\n\
         figure img{max-width:100%;border:1px solid #ccc}\n\
         figure.wide{display:block;width:auto}\n\
         p.lead{max-width:60em;margin:0.8em 0.5em 0.2em}\n\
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
        "<p>Every figure below was made by <code>luz demo{}{}</code> (this run: {:.1} s{}); \
         each caption gives the command that remakes it alone.</p>",
        if quick { " --quick" } else { "" },
        if run.only.is_empty() {
            String::new()
        } else {
            escape(&format!(" --only {}", run.only.join(",")))
        },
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
    let mut lead = "";
    let mut viewers = 0;
    for f in figures {
        if f.section != section {
            section = &f.section;
            lead = "";
            let _ = writeln!(h, "<h2>{}</h2>", escape(section));
        }
        if f.lead != lead {
            lead = &f.lead;
            if !lead.is_empty() {
                let _ = writeln!(h, "<p class=\"lead\">{}</p>", escape(lead));
            }
        }
        figure_html(&mut h, f, &mut viewers);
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

/// Appends figure `f` to the page `h`: its image or its row of viewers (`viewers` counts
/// the viewer figures so far), caption, command, links and numbers.
fn figure_html(h: &mut String, f: &Figure, viewers: &mut usize) {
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
            if *viewers == 0 { " id=\"viewers\"" } else { "" },
            escape(name),
            viewer::CANVAS,
            escape(&f.file)
        );
        *viewers += 1;
    } else if f.wide {
        h.push_str("<figure class=\"wide\">\n");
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_page_shows_every_figure_and_names_reused_and_failed_parts() {
        let figures = vec![
            Figure::new("Sec <1>", "x/a.png", "A & B", "cap", "luz a"),
            Figure::new("Sec <1>", "x/t.csv", "Table", "cap", "luz b"),
            Figure::new("Sec <1>", "x/w.png", "Wide", "cap", "luz c").wide(),
        ];
        let page = index_html(
            &figures,
            &[("Render".into(), "boom".into())],
            &["Blobs"],
            &Run {
                quick: true,
                only: &[],
                seconds: 3.0,
            },
        );
        assert_eq!(page.matches("<h2>").count(), 1);
        assert!(page.contains("<h2>Sec &lt;1&gt;</h2>"));
        assert!(page.contains("<img src=\"x/a.png\" alt=\"A &amp; B\">"));
        assert!(page.contains("<a href=\"x/t.csv\">x/t.csv</a>"));
        assert!(page.contains("Reused from an earlier run") && page.contains("Blobs"));
        assert!(page.contains("Part <b>Render</b> failed: boom"));
        assert!(page.contains("luz demo --quick"));
        assert!(page.contains("<figure class=\"wide\">\n<a href=\"x/w.png\">"));
        assert!(
            !page.contains("http://") && !page.contains("https://"),
            "offline page"
        );
    }

    #[test]
    fn shared_text_is_shown_once_above_the_figures_that_share_it() {
        let fig = |file: &str, lead: &str| Figure::new("S", file, file, "own", "luz x").lead(lead);
        let figures = vec![
            fig("a.png", "Shared <text>."),
            fig("b.png", "Shared <text>."),
            fig("c.png", ""),
            fig("d.png", "Shared <text>."),
        ];
        let run = Run {
            quick: true,
            only: &[],
            seconds: 1.0,
        };
        let page = index_html(&figures, &[], &[], &run);
        assert_eq!(
            page.matches("<p class=\"lead\">Shared &lt;text&gt;.</p>")
                .count(),
            2
        );
        let lead = page.find("class=\"lead\"").unwrap();
        assert!(lead < page.find("a.png").unwrap());
        assert!(page.find("b.png").unwrap() < page.rfind("class=\"lead\"").unwrap());
        assert!(page.rfind("class=\"lead\"").unwrap() < page.find("d.png").unwrap());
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
        let run = Run {
            quick: true,
            only: &[],
            seconds: 1.0,
        };
        let page = index_html(&figures, &[], &[], &run);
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
        let out = crate::gallery::scratch("assets");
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
        let plain = index_html(&figures[..1], &[], &[], &run);
        assert!(!plain.contains("three.min.js") && !plain.contains("class=\"luz-viewers\""));
    }
}
