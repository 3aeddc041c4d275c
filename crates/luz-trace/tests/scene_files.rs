//! The scene files shipped in `scenes/`: every one parses and builds (meshes and pattern
//! textures found relative to the file), says what it shows in `[about]`, and has a name
//! of its own (the file's stem, so that a scene is found by name). Build only, no renders.

use luz_trace::scene_file::{ShapeExtension, read};
use luz_trace::{Mesh, TraceError};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Stands in for the `type = "volume"` shapes that luz-pipeline adds (a tracked voxel
/// surface): one quad, so that the rest of such a scene is checked here too.
struct VolumeStandIn;

impl ShapeExtension for VolumeStandIn {
    fn kind(&self) -> &str {
        "volume"
    }
    fn mesh(&self, _: toml::Table, _: &Path, _: &str) -> Result<Mesh, TraceError> {
        let p = [
            glam::Vec3::ZERO,
            glam::Vec3::X,
            glam::Vec3::ONE,
            glam::Vec3::Y,
        ];
        Mesh::new(p.to_vec(), None, Vec::new(), vec![[0, 1, 2, 3]])
    }
}

fn scene_files() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|entry| entry.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    files
}

#[test]
fn every_scene_file_builds_and_says_what_it_shows() {
    let files = scene_files();
    assert!(files.len() >= 30, "only {} scene files", files.len());
    let mut names: BTreeMap<String, PathBuf> = BTreeMap::new();
    for path in &files {
        let file =
            read(path, &[&VolumeStandIn]).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let scene = file
            .build(path.parent().unwrap())
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(
            scene.primitive_count() > 0,
            "{}: no primitives",
            path.display()
        );
        let about = &file.about;
        for (field, value) in [
            ("description", &about.description),
            ("caption", &about.caption),
        ] {
            assert!(
                value.as_deref().is_some_and(|t| !t.trim().is_empty()),
                "{}: [about] {field} is missing or empty",
                path.display()
            );
        }
        let stem = path.file_stem().unwrap().to_string_lossy().into_owned();
        let name = about.name.clone().unwrap_or_else(|| stem.clone());
        assert_eq!(
            name,
            stem,
            "{}: [about] name differs from the file name",
            path.display()
        );
        if let Some(other) = names.insert(name.clone(), path.clone()) {
            panic!(
                "scene name `{name}` is used by both {} and {}",
                other.display(),
                path.display()
            );
        }
    }
}
