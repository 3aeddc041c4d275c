//! The recursion's stack use, measured.

use super::*;
use crate::polarized::PolarizedRgb;
use crate::radiance::Rgb;
use std::path::Path;

/// A ray into a glass sphere (reflected inside at every bounce), a polarizer in front.
fn glass(depth: u32) -> Scene {
    let text = format!(
        r#"
[camera]
position = [0.0, 0.0, 5.0]
look_at = [0.0, 0.0, 0.0]
width = 4
height = 4
[render]
max_depth = {depth}
[materials.glass]
type = "glass"
ior = 1.5
[materials.pol]
type = "polarizer"
angle = 10.0
[[shapes]]
type = "sphere"
centre = [0.0, 0.0, 0.0]
radius = 1.0
material = "glass"
[[shapes]]
type = "sphere"
centre = [0.0, 0.0, 0.0]
radius = 2.0
material = "pol"
[[lights]]
type = "point"
position = [2.0, 4.0, 3.0]
intensity = [20.0, 20.0, 20.0]
"#
    );
    crate::scene_file::parse(&text, Path::new(".")).expect("a valid scene")
}

/// Stack bytes between the shallowest and deepest frame of one path at `depth`.
fn stack_of<R: Radiance>(depth: u32) -> usize {
    let scene = glass(depth);
    let ray = Ray::new(
        Vec3::new(0.0, 0.0, 5.0),
        Vec3::new(0.3, 0.2, -5.0).normalize(),
    );
    std::thread::Builder::new()
        .stack_size(64 << 20)
        .spawn(move || {
            let mut ctx = Context::default();
            let mut sampler = Sampler::new(0, 0);
            let top = {
                let here = 0u8;
                std::hint::black_box(std::ptr::addr_of!(here)) as usize
            };
            let _: R = radiance(&scene, &ray, &mut sampler, &mut ctx);
            top - ctx.stack_low
        })
        .expect("a thread")
        .join()
        .expect("no panic")
}

/// The stack of one recursion level stays under [`crate::scene::STACK_PER_LEVEL`], for
/// both radiance types, so that the render's threads hold [`crate::scene::MAX_DEPTH`].
#[test]
fn one_bounce_takes_less_stack_than_the_stated_bound() {
    for (name, per_level) in [
        ("rgb", (stack_of::<Rgb>(400) - stack_of::<Rgb>(200)) / 200),
        (
            "polarized",
            (stack_of::<PolarizedRgb>(400) - stack_of::<PolarizedRgb>(200)) / 200,
        ),
    ] {
        eprintln!("{name}: {per_level} bytes per level");
        assert!(per_level > 0, "{name}: the path did not recurse");
        assert!(
            per_level <= crate::scene::STACK_PER_LEVEL,
            "{name}: {per_level} bytes per level"
        );
    }
}
