//! Rendering a scene: tiles in parallel with rayon, one seeded sampler stream per pixel
//! (identical output for identical seeds, whatever the thread schedule).

use crate::film::Image;
use crate::integrator::{CameraRays, Context, radiance_from};
use crate::polarized::PolarizedRgb;
use crate::radiance::{Radiance, Rgb};
use crate::ray::perpendicular;
use crate::sampler::Sampler;
use crate::scene::LANES;
use crate::scene::Scene;
use glam::{Vec3, Vec4};
use rayon::prelude::*;
use std::mem::MaybeUninit;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// Tile edge in pixels.
pub const TILE: u32 = 16;

/// The pixels of one tile inside the image's (not yet initialized) buffers: one slice per
/// tile row, of the radiance and (polarized renders) of the Stokes vectors.
struct TileTarget<'a> {
    index: u32,
    rgb: Vec<&'a mut [MaybeUninit<Vec3>]>,
    stokes: Vec<&'a mut [MaybeUninit<[Vec4; 3]>]>,
}

/// Splits the row-major `pixels` (width `w`) into the tiles' row slices, appended to
/// `push(tile, slice)`.
fn split_tiles<'a, T>(
    pixels: &'a mut [T],
    w: u32,
    tiles_x: u32,
    mut push: impl FnMut(usize, &'a mut [T]),
) {
    for (y, row) in pixels.chunks_mut(w.max(1) as usize).enumerate() {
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

/// Stack that rayon's worker threads are trusted to hold: half of their default 2 MiB.
const TRUSTED_STACK: usize = 1 << 20;

/// Renders with an explicit radiance type (e.g. to compare the two paths).
///
/// The integrators recurse once per bounce. A scene whose `max_depth` needs more stack
/// than [`TRUSTED_STACK`] ([`crate::scene::render_stack_size`]) is rendered on a pool of
/// its own, as many threads as the current one, each with the stack it needs; depths
/// above [`crate::scene::MAX_DEPTH`], and counts over their limits
/// ([`crate::scene::MAX_SPP`], [`crate::scene::MAX_AREA_SAMPLES`],
/// [`crate::scene::MAX_CAMERA_SAMPLES`]), set after the scene was built, are rendered at
/// those limits.
pub fn render_as<R: Radiance>(
    scene: &Scene,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> (Image, RenderStats) {
    let s = &scene.settings;
    let pixels = u64::from(scene.camera.width) * u64::from(scene.camera.height);
    let spp_limit = (crate::scene::MAX_CAMERA_SAMPLES / pixels.max(1))
        .clamp(1, u64::from(crate::scene::MAX_SPP)) as u32;
    if s.max_depth > crate::scene::MAX_DEPTH
        || s.spp > spp_limit
        || s.area_samples > crate::scene::MAX_AREA_SAMPLES
    {
        let mut held = scene.clone();
        held.settings.max_depth = s.max_depth.min(crate::scene::MAX_DEPTH);
        held.settings.spp = s.spp.min(spp_limit);
        held.settings.area_samples = s.area_samples.min(crate::scene::MAX_AREA_SAMPLES);
        return render_as::<R>(&held, progress);
    }
    let stack = crate::scene::render_stack_size(scene.settings.max_depth);
    if stack > TRUSTED_STACK {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(rayon::current_num_threads())
            .stack_size(stack)
            .build();
        return match pool {
            Ok(pool) => pool.install(|| render_in_pool::<R>(scene, progress)),
            Err(_) => {
                // No threads of our own: the deepest paths the trusted stack holds.
                let mut shallower = scene.clone();
                shallower.settings.max_depth = (0..scene.settings.max_depth)
                    .rev()
                    .find(|&d| crate::scene::render_stack_size(d) <= TRUSTED_STACK)
                    .unwrap_or(0);
                render_in_pool::<R>(&shallower, progress)
            }
        };
    }
    render_in_pool::<R>(scene, progress)
}

/// [`render_as`] on the current rayon pool.
fn render_in_pool<R: Radiance>(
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
    let strata = Strata::new(spp);
    // Tiles write straight into the image's buffers: no per-tile buffers, no serial copy
    // afterwards and no zero fill first (the Stokes layers are 48 bytes per pixel, 13 MB
    // at 640×420: a fill is a pass over memory that also evicts the caches before the
    // tiles write the same bytes again).
    let n = (w * h) as usize;
    let n_stokes = if R::POLARIZED { n } else { 0 };
    let mut rgb: Vec<Vec3> = Vec::with_capacity(n);
    let mut stokes: Vec<[Vec4; 3]> = Vec::with_capacity(n_stokes);
    let mut targets: Vec<TileTarget> = (0..total as u32)
        .map(|index| TileTarget {
            index,
            rgb: Vec::with_capacity(TILE as usize),
            stokes: Vec::with_capacity(if R::POLARIZED { TILE as usize } else { 0 }),
        })
        .collect();
    split_tiles(&mut rgb.spare_capacity_mut()[..n], w, tiles_x, |t, s| {
        targets[t].rgb.push(s)
    });
    split_tiles(
        &mut stokes.spare_capacity_mut()[..n_stokes],
        w,
        tiles_x,
        |t, s| targets[t].stokes.push(s),
    );
    let rays: u64 = targets
        .into_par_iter()
        // One tile per job, so that a thread out of work can take any tile not yet
        // started. Left to itself, rayon stops splitting after a few halvings and runs
        // the last pieces (a quarter of the image at 2 threads) as serial loops no other
        // thread can share; tiles differ in cost (sky, lit floor, penumbra), so one
        // thread then ends alone: 8 % of the area light's time at 2 threads.
        .with_max_len(1)
        .map(|target| {
            let TileTarget {
                index: tile,
                rgb: rows,
                stokes: mut stokes_rows,
            } = target;
            debug_assert!(R::POLARIZED != stokes_rows.is_empty() || rows.is_empty());
            let tx = (tile % tiles_x) * TILE;
            let ty = (tile / tiles_x) * TILE;
            let mut ctx = Context::default();
            for (j, row) in rows.into_iter().enumerate() {
                let stokes = stokes_rows.get_mut(j).map(|r| &mut **r);
                render_row::<R>(scene, &strata, (tx, ty + j as u32), row, stokes, &mut ctx);
            }
            let d = done.fetch_add(1, Ordering::Relaxed) + 1;
            progress(d, total);
            ctx.rays
        })
        .sum();
    // SAFETY: `split_tiles` cut the first `n` spare elements of `rgb` into disjoint row
    // slices that cover all of them, and every tile wrote every element of its slices (the
    // loops run over the slices themselves); the Stokes buffer (`n_stokes` = `n` when
    // polarized, else 0) was cut the same way and written at the same positions. A panic
    // in a tile propagates out of the iterator before this point.
    unsafe {
        rgb.set_len(n);
        stokes.set_len(n_stokes);
    }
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

/// One tile row starting at pixel `start`: its pixels' samples in order, sixteen at a time
/// as two packets of eight (samples of one pixel, or of several when there are fewer than
/// sixteen per pixel), each pixel drawing from its own sampler stream: first its camera
/// samples of the two packets, then what their shading draws. Writes the row's radiance (and
/// Stokes vectors into `stokes` when polarized).
fn render_row<R: Radiance>(
    scene: &Scene,
    strata: &Strata,
    start: (u32, u32),
    row: &mut [MaybeUninit<Vec3>],
    mut stokes: Option<&mut [MaybeUninit<[Vec4; 3]>]>,
    ctx: &mut Context,
) {
    const T: usize = TILE as usize;
    let (x0, y) = start;
    let (w, seed) = (scene.camera.width, scene.settings.seed);
    let spp = scene.settings.spp.max(1);
    let n = row.len().min(T);
    let mut samplers: [Sampler; T] =
        std::array::from_fn(|i| Sampler::new(seed, u64::from(y * w + x0) + i as u64));
    let mut cells = [strata.cells(); T];
    let mut sums = [Vec3::ZERO; T];
    let mut st = [[Vec4::ZERO; 3]; T];
    let mut points = [(0.0f32, 0.0f32); PAIR];
    let mut owner = [0usize; PAIR];
    let mut k = 0;
    let (mut a, mut b) = ([0.5f32; LANES], [0.5f32; LANES]);
    for i in 0..n {
        let x = (x0 + i as u32) as f32;
        let mut left = spp as usize;
        while left > 0 {
            // The samples of pixel `i` that fit in the packet, drawn at once.
            let m = left.min(LANES - k % LANES);
            if spp > 1 {
                samplers[i].fill_2d(&mut a, &mut b, m);
            }
            for j in 0..m {
                let (jx, jy) = if spp == 1 {
                    (0.5, 0.5)
                } else {
                    let cell = cells[i].next().unwrap_or((0, 0));
                    strata.jitter(cell, (a[j], b[j]))
                };
                (points[k + j], owner[k + j]) = ((x + jx, y as f32 + jy), i);
            }
            (k, left) = (k + m, left - m);
            if k == PAIR {
                trace_batch::<R>(
                    scene,
                    &points,
                    &owner,
                    &mut samplers,
                    ctx,
                    &mut sums,
                    &mut st,
                );
                k = 0;
            }
        }
    }
    if k > 0 {
        let (p, o) = (&points[..k], &owner[..k]);
        trace_batch::<R>(scene, p, o, &mut samplers, ctx, &mut sums, &mut st);
    }
    for i in 0..n {
        row[i].write(sums[i] / spp as f32);
        if let Some(stokes) = stokes.as_deref_mut() {
            stokes[i].write(st[i].map(|v| v / spp as f32));
        }
    }
}

/// Camera rays traced at a time: two packets ([`radiance_from`]).
const PAIR: usize = 2 * LANES;

/// Traces the camera rays through the image `points` (at most sixteen; pixel `owner[k]` of
/// the row for point `k`) as two packets and adds their radiance (and Stokes vectors) to
/// their pixels' sums.
fn trace_batch<R: Radiance>(
    scene: &Scene,
    points: &[(f32, f32)],
    owner: &[usize],
    samplers: &mut [Sampler],
    ctx: &mut Context,
    sums: &mut [Vec3],
    stokes: &mut [[Vec4; 3]],
) {
    let cam = &scene.camera;
    let m = points.len();
    let (first, second) = points.split_at(m.min(LANES));
    let dirs = [cam.directions(first), cam.directions(second)];
    let mut ls = [R::zero(); PAIR];
    let rays = CameraRays {
        origin: cam.position,
        dirs: &dirs,
        n: m,
    };
    radiance_from(scene, &rays, samplers, owner, ctx, &mut ls);
    // The pixels' sums in the order of the samples, each run of one pixel's samples added
    // in a register.
    let mut k = 0;
    while k < m {
        let i = owner[k];
        let mut sum = sums[i];
        while k < m && owner[k] == i {
            sum += ls[k].intensity();
            if R::POLARIZED {
                let (d, l) = (&dirs[k / LANES], k % LANES);
                let dir = Vec3::new(d[0][l], d[1][l], d[2][l]);
                let v = ls[k].stokes_with(|| perpendicular(cam.right, -dir));
                for c in 0..3 {
                    stokes[i][c] += v[c];
                }
            }
            k += 1;
        }
        sums[i] = sum;
    }
}

/// A √n × √n stratification (rounded up) of the pixel for `n` samples: sample `s` lies
/// in cell `s mod k²`, row by row.
#[derive(Debug, Clone, Copy)]
struct Strata {
    /// Cells per side.
    k: u32,
    /// `k` as a float (the divisor of the jittered positions).
    kf: f32,
}

impl Strata {
    /// The stratification for `n` samples per pixel.
    fn new(n: u32) -> Self {
        let k = (n as f32).sqrt().ceil() as u32;
        Strata { k, kf: k as f32 }
    }

    /// The cells of samples 0, 1, 2, … of a pixel, in order.
    fn cells(&self) -> Cells {
        Cells {
            k: self.k,
            column: 0,
            row: 0,
        }
    }

    /// The position of the sample of cell `cell` ([`Strata::cells`]) jittered by the
    /// uniform pair `(a, b)`.
    #[inline]
    fn jitter(&self, cell: (u32, u32), (a, b): (f32, f32)) -> (f32, f32) {
        ((cell.0 as f32 + a) / self.kf, (cell.1 as f32 + b) / self.kf)
    }
}

/// The (column, row) cells of a pixel's samples in order (no division per sample).
#[derive(Debug, Clone, Copy)]
struct Cells {
    k: u32,
    column: u32,
    row: u32,
}

impl Iterator for Cells {
    type Item = (u32, u32);

    #[inline]
    fn next(&mut self) -> Option<(u32, u32)> {
        let cell = (self.column, self.row);
        self.column += 1;
        if self.column == self.k {
            self.column = 0;
            self.row += 1;
            if self.row == self.k {
                self.row = 0;
            }
        }
        Some(cell)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Camera;
    use crate::light::PointLight;
    use crate::material::Material;
    use crate::scene::{Primitive, SceneBuilder};

    fn scene(width: u32, height: u32) -> Scene {
        let cam =
            Camera::look_at(Vec3::new(0.0, 0.0, 3.0), Vec3::ZERO, Vec3::Y, 50.0, 8, 8).unwrap();
        let mut b = SceneBuilder::new(cam);
        let m = b
            .material(Material::Matte {
                albedo: Vec3::splat(0.5),
            })
            .unwrap();
        b.shape(
            Primitive::Sphere {
                centre: Vec3::ZERO,
                radius: 1.0,
            },
            m,
            None,
        )
        .unwrap();
        b.point_light(PointLight::new(Vec3::new(1.0, 2.0, 3.0), Vec3::splat(10.0)).unwrap());
        let mut s = b.build().unwrap();
        s.camera.width = width;
        s.camera.height = height;
        s
    }

    #[test]
    fn every_pixel_is_written_whatever_the_tile_remainder() {
        // Sizes that are not multiples of the tile edge, and an empty image.
        for (w, h) in [(37, 21), (16, 16), (1, 33), (0, 5)] {
            let s = scene(w, h);
            let (rgb, _) = render_as::<Rgb>(&s, &|_, _| {});
            let (pol, _) = render_as::<PolarizedRgb>(&s, &|_, _| {});
            let n = (w * h) as usize;
            assert_eq!(rgb.rgb.len(), n);
            assert!(rgb.stokes.is_none());
            let st = pol.stokes.as_ref().unwrap();
            assert_eq!((pol.rgb.len(), st.len()), (n, n));
            for y in 0..h {
                for x in 0..w {
                    let (a, b) = (rgb.pixel(x, y), pol.pixel(x, y));
                    assert!(a.is_finite() && (a - b).abs().max_element() <= 1e-6 * a.max_element());
                    let s0 = st[(y * w + x) as usize].map(|v| v.x);
                    assert_eq!(Vec3::from_array(s0), b);
                }
            }
            // Light reaches the sphere in the middle of every non-empty image.
            if n > 0 {
                assert!(rgb.pixel(w / 2, h / 2).max_element() > 0.0);
            }
        }
    }
}
