//! Rendering a scene: tiles in parallel with rayon, one seeded sampler stream per pixel
//! (identical output for identical seeds, whatever the thread schedule).

use crate::film::Image;
use crate::integrator::{Context, radiance};
use crate::polarized::PolarizedRgb;
use crate::radiance::{Radiance, Rgb};
use crate::ray::perpendicular;
use crate::sampler::Sampler;
use crate::scene::Scene;
use glam::{Vec3, Vec4};
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// Tile edge in pixels.
pub const TILE: u32 = 16;

/// The pixels of one tile inside the image: one slice per tile row, of the radiance and
/// (polarized renders) of the Stokes vectors.
struct TileTarget<'a> {
    index: u32,
    rgb: Vec<&'a mut [Vec3]>,
    stokes: Vec<&'a mut [[Vec4; 3]]>,
}

/// A vector of `n` copies of `value`, filled in parallel (the first touch of a large
/// image's pages then happens on every thread rather than on the caller's alone).
fn filled<T: Copy + Send + Sync>(value: T, n: usize) -> Vec<T> {
    let mut v = Vec::with_capacity(n);
    v.par_extend(rayon::iter::repeat_n(value, n));
    v
}

/// Splits the row-major `pixels` (width `w`) into the tiles' row slices, appended to
/// `push(tile, slice)`.
fn split_tiles<'a, T>(
    pixels: &'a mut [T],
    w: u32,
    tiles_x: u32,
    mut push: impl FnMut(usize, &'a mut [T]),
) {
    for (y, row) in pixels.chunks_mut(w as usize).enumerate() {
        let base = (y as u32 / TILE * tiles_x) as usize;
        for (i, piece) in row.chunks_mut(TILE as usize).enumerate() {
            push(base + i, piece);
        }
    }
}

/// Figures of one render.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RenderStats {
    /// Wall-clock seconds of the render (excluding scene building).
    pub seconds: f64,
    /// Rays traced (camera, secondary, shadow).
    pub rays: u64,
    /// Whether the polarized radiance type was used.
    pub polarized: bool,
}

impl RenderStats {
    /// Millions of rays per second.
    pub fn mrays_per_s(&self) -> f64 {
        self.rays as f64 / self.seconds.max(1e-12) / 1e6
    }
}

/// Renders with the radiance type the scene needs ([`Scene::needs_polarization`]).
pub fn render(scene: &Scene) -> (Image, RenderStats) {
    render_with_progress(scene, &|_, _| {})
}

/// As [`render`], calling `progress(done_tiles, total_tiles)` as tiles finish.
pub fn render_with_progress(
    scene: &Scene,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> (Image, RenderStats) {
    if scene.needs_polarization() {
        render_as::<PolarizedRgb>(scene, progress)
    } else {
        render_as::<Rgb>(scene, progress)
    }
}

/// Renders with an explicit radiance type (e.g. to compare the two paths).
pub fn render_as<R: Radiance>(
    scene: &Scene,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> (Image, RenderStats) {
    let start = Instant::now();
    let cam = &scene.camera;
    let (w, h) = (cam.width, cam.height);
    let tiles_x = w.div_ceil(TILE);
    let tiles_y = h.div_ceil(TILE);
    let total = (tiles_x * tiles_y) as usize;
    let done = AtomicUsize::new(0);
    let spp = scene.settings.spp.max(1);
    let seed = scene.settings.seed;
    // Tiles write straight into the image (no per-tile buffers and no serial copy
    // afterwards: the Stokes layers are 48 bytes per pixel).
    let n = (w * h) as usize;
    let mut rgb = filled(Vec3::ZERO, n);
    let mut stokes = if R::POLARIZED {
        filled([Vec4::ZERO; 3], n)
    } else {
        Vec::new()
    };
    let mut targets: Vec<TileTarget> = (0..total as u32)
        .map(|index| TileTarget {
            index,
            rgb: Vec::with_capacity(TILE as usize),
            stokes: Vec::with_capacity(if R::POLARIZED { TILE as usize } else { 0 }),
        })
        .collect();
    split_tiles(&mut rgb, w, tiles_x, |t, s| targets[t].rgb.push(s));
    split_tiles(&mut stokes, w, tiles_x, |t, s| targets[t].stokes.push(s));
    let rays: u64 = targets
        .into_par_iter()
        .map(|mut target| {
            let tile = target.index;
            let tx = (tile % tiles_x) * TILE;
            let ty = (tile / tiles_x) * TILE;
            let tw = TILE.min(w - tx);
            let th = TILE.min(h - ty);
            let mut ctx = Context::default();
            for (j, y) in (ty..ty + th).enumerate() {
                for (i, x) in (tx..tx + tw).enumerate() {
                    let mut sampler = Sampler::new(seed, (y * w + x) as u64);
                    let mut sum = Vec3::ZERO;
                    let mut st = [Vec4::ZERO; 3];
                    for s in 0..spp {
                        let (jx, jy) = if spp == 1 {
                            (0.5, 0.5)
                        } else {
                            stratified(s, spp, &mut sampler)
                        };
                        let ray = cam.ray(x as f32 + jx, y as f32 + jy);
                        let l: R = radiance(scene, &ray, &mut sampler, &mut ctx);
                        sum += l.intensity();
                        if R::POLARIZED {
                            let v = l.stokes_with(|| perpendicular(cam.right, -ray.dir));
                            for c in 0..3 {
                                st[c] += v[c];
                            }
                        }
                    }
                    target.rgb[j][i] = sum / spp as f32;
                    if R::POLARIZED {
                        target.stokes[j][i] = st.map(|v| v / spp as f32);
                    }
                }
            }
            let d = done.fetch_add(1, Ordering::Relaxed) + 1;
            progress(d, total);
            ctx.rays
        })
        .sum();
    let image = Image {
        width: w,
        height: h,
        rgb,
        stokes: R::POLARIZED.then_some(stokes),
    };
    let stats = RenderStats {
        seconds: start.elapsed().as_secs_f64(),
        rays,
        polarized: R::POLARIZED,
    };
    (image, stats)
}

/// Jittered sample `s` of `n` in a √n × √n stratification (rounded up).
fn stratified(s: u32, n: u32, sampler: &mut Sampler) -> (f32, f32) {
    let k = (n as f32).sqrt().ceil() as u32;
    let (a, b) = sampler.next_2d();
    let cell = s % (k * k);
    (
        ((cell % k) as f32 + a) / k as f32,
        ((cell / k) as f32 + b) / k as f32,
    )
}
