//! The record of a gallery part for re-runs (the module docs of [`crate::gallery`]): its
//! figures under a key made of the build, the part, the mode and the data files.

use super::Figure;
use std::path::{Path, PathBuf};

/// What a part's output depends on besides its own inputs: the running executable.
pub fn build_key() -> String {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    match std::env::current_exe().and_then(std::fs::read) {
        Ok(bytes) => bytes.hash(&mut h),
        // Without the executable's bytes nothing can be known to be unchanged.
        Err(_) => std::time::SystemTime::now().hash(&mut h),
    }
    format!("{:016x}", h.finish())
}

/// The cache key of one part: the build, the part, the mode (`quick`) and the names,
/// sizes and modification times of the files in `data`.
pub fn part_key(build: &str, part: &str, quick: bool, data: &Path) -> String {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    (build, part, quick).hash(&mut h);
    let mut files: Vec<_> = std::fs::read_dir(data)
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
pub struct PartCache {
    /// The key it was made under ([`part_key`]).
    pub key: String,
    /// Seconds the part took.
    pub seconds: f64,
    /// Its figures.
    pub figures: Vec<Figure>,
}

impl PartCache {
    /// Where the record of `part` lives under the output directory `out`.
    pub fn path(out: &Path, part: &str) -> PathBuf {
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
    pub fn load(path: &Path, key: &str, out: &Path) -> Option<PartCache> {
        let record: PartCache = serde_json::from_slice(&std::fs::read(path).ok()?).ok()?;
        let present = |f: &Figure| {
            std::iter::once(&f.file)
                .chain(&f.links)
                .all(|file| out.join(file).is_file())
        };
        (record.key == key && record.figures.iter().all(present)).then_some(record)
    }

    /// Writes the record to `path`.
    pub fn store(&self, path: &Path) -> crate::Result<()> {
        if let Some(parent) = path.parent() {
            crate::paths::create_dir_all(parent)?;
        }
        crate::paths::write(path, serde_json::to_vec_pretty(self)?)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_recorded_part_is_reused_only_with_the_same_key_and_its_files_present() {
        let out = crate::gallery::scratch("cache");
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
        let data = crate::gallery::scratch("data");
        let k = part_key("b", "Normals", true, &data);
        assert_eq!(k, part_key("b", "Normals", true, &data));
        assert_ne!(k, part_key("b", "Normals", false, &data));
        assert_ne!(k, part_key("b", "Blobs", true, &data));
        assert_ne!(k, part_key("c", "Normals", true, &data));
        std::fs::write(data.join("new.raw"), b"1234").unwrap();
        assert_ne!(k, part_key("b", "Normals", true, &data));
        let _ = std::fs::remove_dir_all(&data);
    }
}
