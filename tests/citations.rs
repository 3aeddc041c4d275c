//! Every citation of the theory page in the repository points at something that exists.
//!
//! Code, docs and help texts cite docs/theory.md as "theory §4.6" (a section) and
//! "eq 3.5" (an equation marked `(eq 3.5)` on that page). This test reads every tracked
//! text file of the repository and checks that each cited section has a heading
//! (`## 4.` or `### 4.6`) and each cited equation its mark, and that no citation names a
//! document the repository does not have.

use std::collections::BTreeSet;
use std::fs;
use std::path::{Path, PathBuf};

/// Text files that may cite the theory page.
const EXTENSIONS: [&str; 6] = ["rs", "py", "md", "html", "toml", "svg"];
/// Folders that are not the project's own text (build output, vendored viewers).
const SKIP: [&str; 5] = ["target", ".git", "assets", "node_modules", "__pycache__"];

fn repository() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn text_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        let name = entry.file_name().to_string_lossy().into_owned();
        if path.is_dir() {
            if !SKIP.contains(&name.as_str()) && !name.starts_with('.') {
                text_files(&path, out);
            }
        } else if path
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| EXTENSIONS.contains(&e))
        {
            out.push(path);
        }
    }
}

/// Section numbers ("4", "4.6") with a heading on the theory page.
fn sections(theory: &str) -> BTreeSet<String> {
    theory
        .lines()
        .filter_map(|l| {
            let rest = l.strip_prefix("## ").or_else(|| l.strip_prefix("### "))?;
            let number = rest.split_whitespace().next()?.trim_end_matches('.');
            number
                .chars()
                .all(|c| c.is_ascii_digit() || c == '.')
                .then(|| number.to_string())
        })
        .collect()
}

/// The numbers "N" or "N.M" that follow `marker` in `text` (e.g. "theory §" → "4.6").
fn numbers_after<'a>(text: &'a str, marker: &'a str) -> impl Iterator<Item = String> + 'a {
    let word_start = move |i: usize| {
        i == 0
            || !text[..i]
                .chars()
                .next_back()
                .is_some_and(char::is_alphanumeric)
    };
    text.match_indices(marker)
        .filter(move |(i, _)| word_start(*i))
        .map(move |(i, _)| {
            let rest = &text[i + marker.len()..];
            let number: String = rest
                .chars()
                .take_while(|c| c.is_ascii_digit() || *c == '.')
                .collect();
            number.trim_end_matches('.').to_string()
        })
}

#[test]
fn every_cited_theory_section_and_equation_exists() {
    let root = repository();
    let theory = fs::read_to_string(root.join("docs/theory.md")).expect("docs/theory.md");
    let known = sections(&theory);
    assert!(known.contains("4.6") && known.contains("8"), "{known:?}");
    let mut files = Vec::new();
    text_files(&root, &mut files);
    assert!(files.len() > 100, "only {} text files found", files.len());
    let mut bad = Vec::new();
    let mut cited = 0;
    for file in &files {
        let Ok(text) = fs::read_to_string(file) else {
            continue;
        };
        let name = file
            .strip_prefix(&root)
            .unwrap_or(file)
            .display()
            .to_string();
        if name == "tests/citations.rs" {
            continue; // this file names the patterns it looks for
        }
        if text.contains("SPEC §") || text.contains("SPEC eq") {
            bad.push(format!(
                "{name}: cites SPEC, a document the repository does not have"
            ));
        }
        // "theory §4, §7" and "theory §2–§3": every § after a "theory" on the same line.
        for line in text
            .lines()
            .filter(|l| l.contains("theory §") || l.contains("theory.md §"))
        {
            let from = line
                .find("theory §")
                .or_else(|| line.find("theory.md §"))
                .unwrap_or(0);
            for number in numbers_after(&line[from..], "§") {
                cited += 1;
                if number.is_empty() || !known.contains(&number) {
                    bad.push(format!("{name}: theory §{number} has no heading: {line}"));
                }
            }
        }
        for marker in ["eq ", "eqs "] {
            for number in numbers_after(&text, marker).filter(|n| n.contains('.')) {
                cited += 1;
                if !theory.contains(&format!("(eq {number})")) {
                    bad.push(format!(
                        "{name}: eq {number} is not marked on the theory page"
                    ));
                }
            }
        }
    }
    assert!(cited > 100, "only {cited} citations found");
    assert!(
        bad.is_empty(),
        "{} bad citations:\n{}",
        bad.len(),
        bad.join("\n")
    );
}

/// The README's crate table names every volume format the readers take, in the words of
/// the one list the help texts use (`luz_surface::io::VOLUME_FORMATS`).
#[test]
fn the_readme_lists_the_formats_the_readers_take() {
    let readme = fs::read_to_string(repository().join("README.md")).unwrap();
    assert!(
        readme.contains(luz_surface::io::VOLUME_FORMATS),
        "README.md's luz-surface row should list: {}",
        luz_surface::io::VOLUME_FORMATS
    );
}
