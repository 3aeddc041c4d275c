//! The built-in scenes: the TOML files of `crates/luz-trace/scenes/`, each with its name,
//! description and caption in an `[about]` table. Users copy and edit them; `luz render
//! --example NAME` and the demo read them from the same folder.

use crate::Context as _;
use luz_trace::Scene;
use std::path::PathBuf;

/// One built-in scene.
pub struct BuiltIn {
    /// Its name (`luz render --example NAME`).
    pub name: String,
    /// One line saying what it shows.
    pub description: String,
    /// What to look for in the image.
    pub caption: String,
    /// The scene file.
    pub path: PathBuf,
}

/// Every built-in scene, sorted by name.
pub fn list() -> crate::Result<Vec<BuiltIn>> {
    let dir = crate::paths::scenes_dir();
    let entries = std::fs::read_dir(&dir)
        .with_context(|| format!("reading the scenes folder {}", dir.display()))?;
    let mut scenes = Vec::new();
    for e in entries {
        let path = e
            .with_context(|| format!("reading {}", dir.display()))?
            .path();
        if path.extension().is_none_or(|x| x != "toml") {
            continue;
        }
        scenes.push(about(path)?);
    }
    scenes.sort_by(|a, b| a.name.cmp(&b.name));
    Ok(scenes)
}

/// The `[about]` of one scene file.
fn about(path: PathBuf) -> crate::Result<BuiltIn> {
    let text = luz_io::read_to_string_limited(&path, luz_trace::scene_file::MAX_SCENE_BYTES)?;
    let table: toml::Table =
        toml::from_str(&text).with_context(|| format!("parsing {}", path.display()))?;
    let field = |key: &str| {
        table
            .get("about")
            .and_then(|a| a.get(key))
            .and_then(toml::Value::as_str)
            .map(str::to_string)
    };
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    Ok(BuiltIn {
        name: field("name").unwrap_or(stem),
        description: field("description").unwrap_or_default(),
        caption: field("caption").unwrap_or_default(),
        path,
    })
}

/// The built-in scene `name`.
pub fn find(name: &str) -> crate::Result<BuiltIn> {
    let all = list()?;
    let known: Vec<&str> = all.iter().map(|s| s.name.as_str()).collect();
    let known = known.join(", ");
    all.into_iter()
        .find(|s| s.name == name)
        .with_context(|| format!("--example {name}: unknown scene (known: {known})"))
}

/// Loads the built-in scene `name`.
pub fn load(name: &str) -> crate::Result<Scene> {
    Ok(luz_pipeline::load_scene(&find(name)?.path)?)
}
