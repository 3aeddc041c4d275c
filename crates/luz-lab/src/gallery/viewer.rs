//! The gallery's interactive WebGL viewers: one tracked surface with several vertex-normal
//! variants, side by side, cameras linked (`viewer.js` does the drawing with the vendored
//! three.js of `assets/viewer/`).
//!
//! The page must work opened from disk with no network, where Chromium refuses ES module
//! imports and `fetch()`. So everything is a classic script: the vendored three.js bundle,
//! the viewer code, and per surface a data script `viewer/NAME.viewer.js` that puts the
//! surface into `window.LUZ_VIEWER_DATA[NAME]`. The binary embeds the first two and writes
//! them into the output directory itself ([`write_assets`]).
//!
//! **Data layout.** One little-endian buffer, base64 in the data script, shared by the
//! variants: f32 positions (3 per vertex) at byte 0, then for each variant its unit normals
//! as normalised i16 (3 per vertex, `round(32767 n)`, so within 1.6e-5 of the estimate per
//! component), then the triangle indices (u16 when every vertex index fits, else u32), each
//! quad `[a, b, c, d]` as `(a, b, c)` and `(a, c, d)`, as in the `.glb` writer. The JSON
//! beside it gives the byte offset of every block. Next to it each variant is also written
//! as a `.glb` (`luz_surface::write_glb`) for download.

use super::{DemoContext, Figure};
use crate::Context as _;
use crate::error::ensure;
use glam::{DVec3, Vec3};
use luz_pipeline::comparison::View;
use luz_surface::QuadMesh;
use std::path::Path;

/// three.js (npm `three`, MIT) with OrbitControls as one classic script setting
/// `window.THREE`, made by `scripts/vendor-three`.
pub const THREE_JS: &str = include_str!("../../../../assets/viewer/three.min.js");
/// The licence of three.js, shipped next to it.
pub const THREE_LICENSE: &str = include_str!("../../../../assets/viewer/LICENSE-three.txt");
/// The viewer code: builds the viewers, links their cameras, checks they rendered.
pub const VIEWER_JS: &str = include_str!("viewer.js");

/// Where the vendored three.js goes, relative to the output directory.
pub const THREE_FILE: &str = "viewer/three.min.js";
/// Where its licence goes.
pub const THREE_LICENSE_FILE: &str = "viewer/LICENSE-three.txt";
/// Where the viewer code goes.
pub const VIEWER_FILE: &str = "viewer/luz-viewer.js";
/// File-name ending of a per-surface data script; a figure with such a file is shown as
/// a row of viewers.
pub const DATA_SUFFIX: &str = ".viewer.js";
/// Side of one viewer canvas (CSS pixels).
pub const CANVAS: u32 = 370;
/// The largest binary buffer (bytes, before base64) one surface may have: the page is meant
/// to stay a few megabytes and load in about a second.
pub const MAX_BYTES: usize = 16 << 20;

/// Writes the vendored three.js, its licence and the viewer code into `out/viewer/`.
pub fn write_assets(out: &Path) -> crate::Result<()> {
    for (file, text) in [
        (THREE_FILE, THREE_JS),
        (THREE_LICENSE_FILE, THREE_LICENSE),
        (VIEWER_FILE, VIEWER_JS),
    ] {
        let path = out.join(file);
        if let Some(parent) = path.parent() {
            crate::paths::create_dir_all(parent)?;
        }
        crate::paths::write(&path, text)?;
    }
    Ok(())
}

/// One normal variant of a surface.
pub struct Variant<'a> {
    /// Method name shown above its viewer.
    pub label: &'a str,
    /// File stem of its `.glb` (`viewer/NAME_STEM.glb`).
    pub stem: &'a str,
    /// Unit normal per vertex of the mesh.
    pub normals: &'a [DVec3],
    /// Its error against the analytic normals, shown beside the label, if known.
    pub error: Option<String>,
}

/// The data script of surface `name`: the shared buffer (module docs) with its layout, the
/// variants' labels and `.glb` files and the initial `view`, setting
/// `window.LUZ_VIEWER_DATA[name]`.
pub fn data_script(
    name: &str,
    title: &str,
    mesh: &QuadMesh,
    variants: &[Variant],
    view: &View,
) -> crate::Result<String> {
    let n = mesh.vertices.len();
    ensure!(
        n > 0 && !mesh.quads.is_empty(),
        "viewer {name}: the mesh has {n} vertices and {} quads; a viewer needs at least one face",
        mesh.quads.len()
    );
    ensure!(!variants.is_empty(), "viewer {name}: no normal variant");
    for v in variants {
        ensure!(
            v.normals.len() == n,
            "viewer {name}: {} has {} normals for {n} vertices",
            v.label,
            v.normals.len()
        );
    }
    let index_u16 = n <= 1 << 16;
    let index_bytes = if index_u16 { 2 } else { 4 };
    let triangles = 2 * mesh.quads.len();
    let normals_at = 12 * n;
    let indices_at = (normals_at + 6 * n * variants.len()).div_ceil(4) * 4;
    let total = indices_at + 3 * triangles * index_bytes;
    ensure!(
        total <= MAX_BYTES,
        "viewer {name}: {n} vertices and {triangles} triangles need {total} bytes, more than the {MAX_BYTES} a gallery viewer may have"
    );
    let mut bytes = luz_io::try_with_capacity("viewer data", total)?;
    for p in &mesh.vertices {
        ensure!(
            p.is_finite(),
            "viewer {name}: vertex position {p} is not finite"
        );
        for c in p.as_vec3().to_array() {
            bytes.extend_from_slice(&c.to_le_bytes());
        }
    }
    for v in variants {
        for (i, nrm) in v.normals.iter().enumerate() {
            for c in quantize(*nrm)
                .with_context(|| format!("viewer {name}: {} normal {nrm} at vertex {i}", v.label))?
            {
                bytes.extend_from_slice(&c.to_le_bytes());
            }
        }
    }
    bytes.resize(indices_at, 0);
    for &[a, b, c, d] in &mesh.quads {
        for i in [a, b, c, a, c, d] {
            ensure!(
                (i as usize) < n,
                "viewer {name}: quad index {i} outside {n} vertices"
            );
            if index_u16 {
                bytes.extend_from_slice(&(i as u16).to_le_bytes());
            } else {
                bytes.extend_from_slice(&i.to_le_bytes());
            }
        }
    }
    debug_assert_eq!(bytes.len(), total);
    let finite = |v: Vec3| -> crate::Result<[f32; 3]> {
        ensure!(
            v.is_finite(),
            "viewer {name}: view direction {v} is not finite"
        );
        Ok(v.to_array())
    };
    let meta = serde_json::json!({
        "name": name,
        "title": title,
        "vertices": n,
        "triangles": triangles,
        "index_type": if index_u16 { "u16" } else { "u32" },
        "bytes": total,
        "positions": 0,
        "indices": indices_at,
        "variants": variants.iter().enumerate().map(|(k, v)| serde_json::json!({
            "label": v.label,
            "error": v.error,
            "normals": normals_at + 6 * n * k,
            "glb": glb_file(name, v.stem),
        })).collect::<Vec<_>>(),
        "view": {
            "forward": finite(view.forward)?,
            "up": finite(view.up)?,
            "fov_deg": if view.fov_deg.is_finite() { view.fov_deg } else { 30.0 },
            "light": finite(view.light)?,
        },
        "data": super::base64::encode(&bytes),
    });
    Ok(format!(
        "/* luz demo viewer data: {} (written by luz demo; layout in viewer.rs) */\n\
         (window.LUZ_VIEWER_DATA = window.LUZ_VIEWER_DATA || {{}})[{}] = {};\n",
        title.replace("*/", "* /"),
        serde_json::to_string(name)?,
        serde_json::to_string(&meta)?
    ))
}

/// The `.glb` of variant `stem` of surface `name`, relative to the output directory.
pub fn glb_file(name: &str, stem: &str) -> String {
    format!("viewer/{name}_{stem}.glb")
}

/// Writes the data script `viewer/NAME.viewer.js` and one `.glb` per variant, and returns
/// `figure` (section, title, caption and command; its file is set here) as the gallery
/// figure that shows them as linked viewers, with the `.glb` files as its links.
pub fn write(
    ctx: &DemoContext,
    name: &str,
    figure: Figure,
    mesh: &QuadMesh,
    variants: &[Variant],
    view: &View,
) -> crate::Result<Figure> {
    let script = data_script(name, &figure.title, mesh, variants, view)?;
    let file = format!("viewer/{name}{DATA_SUFFIX}");
    crate::paths::write(&ctx.file(&file)?, &script)?;
    let mut fig = Figure { file, ..figure }
        .number("vertices", mesh.vertices.len())
        .number("triangles", 2 * mesh.quads.len())
        .number(
            "viewer data (all variants)",
            format!("{:.0} kB", script.len() as f64 / 1e3),
        );
    let mut glb_bytes = 0;
    for v in variants {
        let glb = glb_file(name, v.stem);
        let path = ctx.file(&glb)?;
        luz_surface::write_glb(&path, mesh, Some(v.normals))
            .with_context(|| format!("writing {glb}"))?;
        glb_bytes += std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
        fig = fig.link(&glb);
    }
    Ok(fig.number(
        ".glb files (each variant)",
        format!("{:.0} kB", glb_bytes as f64 / 1e3 / variants.len() as f64),
    ))
}

/// `n` normalised and as normalised i16 components, `round(32767 c)`; fails on a zero or
/// non-finite normal.
fn quantize(n: DVec3) -> crate::Result<[i16; 3]> {
    let u = n
        .try_normalize()
        .context("a viewer normal must be finite and non-zero")?;
    Ok(u.to_array()
        .map(|c| (c * 32767.0).round().clamp(-32767.0, 32767.0) as i16))
}

#[cfg(test)]
mod tests {
    use super::*;
    use luz_surface::{Connectivity, Phantom, PhantomKind};

    /// The JSON object a data script assigns.
    fn parse(script: &str) -> serde_json::Value {
        let json = script
            .split_once("] = ")
            .and_then(|(_, rest)| rest.strip_suffix(";\n"))
            .expect("assignment");
        serde_json::from_str(json).unwrap()
    }

    fn torus(d: usize) -> QuadMesh {
        let volume = Phantom::new(PhantomKind::Torus, d)
            .unwrap()
            .binary()
            .unwrap();
        luz_surface::track(&volume, Connectivity::Six).unwrap()
    }

    #[test]
    fn the_vendored_bundle_is_the_version_the_vendoring_script_pins() {
        let script = include_str!("../../../../scripts/vendor-three");
        let version = script
            .lines()
            .find_map(|l| l.strip_prefix("three_version=\""))
            .and_then(|v| v.strip_suffix('"'))
            .expect("three_version in scripts/vendor-three");
        let banner = THREE_JS.lines().next().unwrap();
        assert!(banner.contains(&format!("npm three@{version}")), "{banner}");
        assert!(THREE_LICENSE.starts_with("The MIT License"));
    }

    #[test]
    fn the_data_script_round_trips_positions_normals_and_triangles() {
        let mesh = torus(15);
        let n = mesh.vertices.len();
        let outward: Vec<DVec3> = mesh.vertices.iter().map(|p| p.normalize()).collect();
        let flipped: Vec<DVec3> = outward.iter().map(|v| -*v * 3.0).collect();
        let variants = [
            Variant {
                label: "outward",
                stem: "out",
                normals: &outward,
                error: Some("rms 0.1".into()),
            },
            Variant {
                label: "inward",
                stem: "in",
                normals: &flipped,
                error: None,
            },
        ];
        let script = data_script("t", "a torus */ x", &mesh, &variants, &View::torus()).unwrap();
        assert!(script.starts_with("/* luz demo viewer data: a torus * / x"));
        assert!(
            script.contains("(window.LUZ_VIEWER_DATA = window.LUZ_VIEWER_DATA || {})[\"t\"] = {")
        );
        let meta = parse(&script);
        let bytes = super::super::base64::tests::decode(meta["data"].as_str().unwrap());
        assert_eq!(bytes.len(), meta["bytes"].as_u64().unwrap() as usize);
        assert_eq!(meta["vertices"], n);
        assert_eq!(meta["triangles"], 2 * mesh.quads.len());
        assert_eq!(meta["index_type"], "u16");
        let f32_at = |at: usize| f32::from_le_bytes(bytes[at..at + 4].try_into().unwrap());
        let i16_at = |at: usize| i16::from_le_bytes(bytes[at..at + 2].try_into().unwrap());
        for (i, p) in mesh.vertices.iter().enumerate() {
            for k in 0..3 {
                assert_eq!(f32_at(12 * i + 4 * k), p[k] as f32);
            }
        }
        for (v, variant) in meta["variants"].as_array().unwrap().iter().zip(&variants) {
            assert_eq!(v["label"], variant.label);
            assert_eq!(v["glb"], format!("viewer/t_{}.glb", variant.stem));
            let at = v["normals"].as_u64().unwrap() as usize;
            for (i, want) in variant.normals.iter().enumerate() {
                let want = want.normalize();
                for k in 0..3 {
                    let got = f64::from(i16_at(at + 6 * i + 2 * k)) / 32767.0;
                    assert!((got - want[k]).abs() <= 0.5 / 32767.0 + 1e-12);
                }
            }
        }
        assert_eq!(meta["variants"][0]["error"], "rms 0.1");
        assert!(meta["variants"][1]["error"].is_null());
        let at = meta["indices"].as_u64().unwrap() as usize;
        assert_eq!(at % 4, 0);
        let index =
            |t: usize| u16::from_le_bytes(bytes[at + 2 * t..at + 2 * t + 2].try_into().unwrap());
        for (q, &[a, b, c, d]) in mesh.quads.iter().enumerate() {
            let got: Vec<u32> = (0..6).map(|k| u32::from(index(6 * q + k))).collect();
            assert_eq!(got, [a, b, c, a, c, d]);
        }
        assert_eq!(at + 2 * 6 * mesh.quads.len(), bytes.len());
    }

    #[test]
    fn bad_normals_and_sizes_are_errors_naming_them() {
        let mesh = torus(9);
        let mut normals = vec![DVec3::Z; mesh.vertices.len()];
        normals[3] = DVec3::ZERO;
        let variant = |normals| Variant {
            label: "m",
            stem: "m",
            normals,
            error: None,
        };
        let err = data_script("t", "t", &mesh, &[variant(&normals)], &View::torus()).unwrap_err();
        assert!(format!("{err:#}").contains("vertex 3"), "{err:#}");
        let err =
            data_script("t", "t", &mesh, &[variant(&normals[1..])], &View::torus()).unwrap_err();
        assert!(format!("{err:#}").contains("normals for"), "{err:#}");
        let big = torus(9);
        let many: Vec<Variant> = (0..(MAX_BYTES / (6 * big.vertices.len()) + 1))
            .map(|_| variant(&normals))
            .collect();
        let err = data_script("t", "t", &big, &many, &View::torus()).unwrap_err();
        assert!(format!("{err:#}").contains("more than"), "{err:#}");
    }

    #[test]
    fn the_assets_and_glb_files_are_written_and_bounded() {
        let out = std::env::temp_dir().join(format!("luz-viewer-test-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&out);
        write_assets(&out).unwrap();
        let three = std::fs::read_to_string(out.join(THREE_FILE)).unwrap();
        assert!(three.contains("var THREE=") && three.contains("OrbitControls"));
        assert!(
            three.len() < 1 << 20,
            "three.js bundle {} bytes",
            three.len()
        );
        assert!(
            std::fs::read_to_string(out.join(THREE_LICENSE_FILE))
                .unwrap()
                .contains("MIT License")
        );
        assert!(
            std::fs::read_to_string(out.join(VIEWER_FILE))
                .unwrap()
                .contains("data-webgl-blank")
        );
        let ctx = crate::gallery::test_context(&out);
        let mesh = torus(15);
        let normals: Vec<DVec3> = mesh.vertices.iter().map(|p| p.normalize()).collect();
        let variants = [Variant {
            label: "outward",
            stem: "out",
            normals: &normals,
            error: None,
        }];
        let fig = write(
            &ctx,
            "t",
            Figure::new("S", "", "T", "c", "luz x"),
            &mesh,
            &variants,
            &View::torus(),
        )
        .unwrap();
        assert_eq!(fig.file, "viewer/t.viewer.js");
        assert_eq!(fig.links, ["viewer/t_out.glb"]);
        let glb = std::fs::read(out.join("viewer/t_out.glb")).unwrap();
        assert_eq!(&glb[..4], b"glTF");
        let script = std::fs::metadata(out.join(&fig.file)).unwrap().len() as usize;
        // 12 + 6 bytes per vertex and 12 per quad, a third more for base64, a little JSON.
        let raw = 18 * mesh.vertices.len() + 12 * mesh.quads.len();
        assert!(script < raw * 4 / 3 + 2000, "{script} bytes for {raw}");
        let _ = std::fs::remove_dir_all(&out);
    }
}
