//! The pattern textures stored with luz-trace's scene files are what luz-fraunhofer
//! computes today (examples/scene_patterns.rs writes them; rerun it if this fails).

#[path = "../examples/scene_patterns.rs"]
#[allow(dead_code)]
mod scene_patterns;

#[test]
fn stored_scene_patterns_are_current() {
    let dir = scene_patterns::default_dir();
    for name in scene_patterns::NAMES {
        let diff =
            scene_patterns::stored_difference(&dir, name).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(
            diff, 0.0,
            "{name}.exr differs from the computed pattern by {diff}: run \
             `cargo run --release -p luz-fraunhofer --example scene_patterns`"
        );
    }
}
