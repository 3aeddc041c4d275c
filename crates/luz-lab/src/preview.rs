//! A quick preview of a quad mesh: orthographic projection, z-buffer, flat shading by the
//! face normal, so the blocky voxel surface is visible as it is.
//!
//! The mesh is drawn at [`SUPERSAMPLE`] times the size and filtered down with a tent filter
//! one output pixel wide, so voxel faces smaller than a pixel (a D = 421 ball in 640
//! pixels) average to their mean colour instead of aliasing into moiré.

use glam::{DMat3, DVec3};
use image::{Rgb, RgbImage};
use luz_surface::QuadMesh;

/// Samples per output pixel along each axis.
pub const SUPERSAMPLE: u32 = 4;

/// Half-width of the tent filter, in output pixels: 1.5 leaves detail finer than about two
/// pixels (terraces of a large voxel ball) at a few per cent of its contrast, where a
/// narrower filter lets it beat against the pixel grid.
const FILTER_RADIUS: f32 = 1.5;

/// Renders `mesh` seen from azimuth `azimuth` and elevation `elevation` (degrees) into a
/// `size`×`size` image; the mesh is scaled to fit with a small border.
pub fn render(mesh: &QuadMesh, size: u32, azimuth: f64, elevation: f64) -> RgbImage {
    let fine = render_sharp(mesh, size * SUPERSAMPLE, azimuth, elevation);
    filter_down(&fine, SUPERSAMPLE)
}

/// The `fine` image reduced by `k` in each direction: each output pixel is the tent-weighted
/// mean of the samples within one output pixel of its centre.
fn filter_down(fine: &RgbImage, k: u32) -> RgbImage {
    let (w, h) = (fine.width() / k, fine.height() / k);
    let k = k as i64;
    // Tent weights of the samples within FILTER_RADIUS output pixels of the centre.
    let reach = (FILTER_RADIUS * k as f32).ceil() as i64;
    let taps: Vec<(i64, f32)> = (-reach..reach)
        .map(|d| {
            let offset = (d as f32 + 0.5) / k as f32; // in output pixels
            (d, (1.0 - offset.abs() / FILTER_RADIUS).max(0.0))
        })
        .collect();
    let (fw, fh) = (fine.width() as i64, fine.height() as i64);
    // Horizontal pass into floats, then the vertical pass.
    let mut rows = vec![[0f32; 3]; (w as usize) * fh as usize];
    for y in 0..fh {
        for x in 0..w as i64 {
            let centre = x * k + k / 2;
            let (mut acc, mut weight) = ([0f32; 3], 0f32);
            for &(d, t) in &taps {
                let sx = centre + d;
                if (0..fw).contains(&sx) {
                    let p = fine.get_pixel(sx as u32, y as u32).0;
                    for c in 0..3 {
                        acc[c] += t * f32::from(p[c]);
                    }
                    weight += t;
                }
            }
            rows[(y * w as i64 + x) as usize] = acc.map(|a| a / weight);
        }
    }
    let mut out = RgbImage::new(w, h);
    for y in 0..h as i64 {
        let centre = y * k + k / 2;
        for x in 0..w as i64 {
            let (mut acc, mut weight) = ([0f32; 3], 0f32);
            for &(d, t) in &taps {
                let sy = centre + d;
                if (0..fh).contains(&sy) {
                    let p = rows[(sy * w as i64 + x) as usize];
                    for c in 0..3 {
                        acc[c] += t * p[c];
                    }
                    weight += t;
                }
            }
            let px = acc.map(|a| (a / weight).round().clamp(0.0, 255.0) as u8);
            out.put_pixel(x as u32, y as u32, Rgb(px));
        }
    }
    out
}

/// [`render`] without the filter: one sample per pixel.
fn render_sharp(mesh: &QuadMesh, size: u32, azimuth: f64, elevation: f64) -> RgbImage {
    let mut img = RgbImage::from_pixel(size, size, Rgb([250, 250, 250]));
    if mesh.vertices.is_empty() || size == 0 {
        return img;
    }
    // Camera looks along −z with y up. Turn the world about its z axis by the azimuth, map
    // world z to camera up and world y to depth, then tilt down by the elevation.
    let upright = DMat3::from_cols(DVec3::X, DVec3::NEG_Z, DVec3::Y);
    let to_cam = DMat3::from_rotation_x(elevation.to_radians())
        * upright
        * DMat3::from_rotation_z(-azimuth.to_radians());
    let cam: Vec<DVec3> = mesh.vertices.iter().map(|&v| to_cam * v).collect();
    let (lo, hi) = cam
        .iter()
        .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(a, b), &p| {
            (a.min(p), b.max(p))
        });
    let centre = (lo + hi) / 2.0;
    let extent = (hi - lo).x.max((hi - lo).y).max(1e-9);
    let scale = 0.9 * size as f64 / extent;
    let s = size as f64;
    let project = |p: DVec3| {
        DVec3::new(
            s / 2.0 + (p.x - centre.x) * scale,
            s / 2.0 - (p.y - centre.y) * scale,
            p.z,
        )
    };
    let light = DVec3::new(-0.4, 0.6, 0.7).normalize();
    let mut depth = vec![f64::NEG_INFINITY; (size * size) as usize];
    for (q, surfel) in mesh.quads.iter().zip(&mesh.surfels) {
        let n = to_cam * surfel.direction.vector();
        if n.z <= 0.0 {
            continue; // back face
        }
        let shade = 0.25 + 0.75 * n.dot(light).max(0.0);
        // Colour by axis so the three face orientations read apart.
        let base = match surfel.direction.axis() {
            0 => DVec3::new(0.95, 0.55, 0.45),
            1 => DVec3::new(0.5, 0.85, 0.5),
            _ => DVec3::new(0.5, 0.65, 0.95),
        };
        let c = base * shade * 255.0;
        let colour = Rgb([c.x as u8, c.y as u8, c.z as u8]);
        let p = q.map(|i| project(cam[i as usize]));
        for tri in [[p[0], p[1], p[2]], [p[0], p[2], p[3]]] {
            fill(&mut img, &mut depth, tri, colour);
        }
    }
    img
}

/// Fills a screen-space triangle (x, y in pixels, z larger = nearer) with depth test.
fn fill(img: &mut RgbImage, depth: &mut [f64], t: [DVec3; 3], colour: Rgb<u8>) {
    let (w, h) = (img.width() as i64, img.height() as i64);
    let minx = t
        .iter()
        .map(|p| p.x)
        .fold(f64::INFINITY, f64::min)
        .floor()
        .max(0.0) as i64;
    let maxx = (t
        .iter()
        .map(|p| p.x)
        .fold(f64::NEG_INFINITY, f64::max)
        .ceil() as i64)
        .min(w - 1);
    let miny = t
        .iter()
        .map(|p| p.y)
        .fold(f64::INFINITY, f64::min)
        .floor()
        .max(0.0) as i64;
    let maxy = (t
        .iter()
        .map(|p| p.y)
        .fold(f64::NEG_INFINITY, f64::max)
        .ceil() as i64)
        .min(h - 1);
    let edge =
        |a: DVec3, b: DVec3, x: f64, y: f64| (b.x - a.x) * (y - a.y) - (b.y - a.y) * (x - a.x);
    let area = edge(t[0], t[1], t[2].x, t[2].y);
    if area.abs() < 1e-12 {
        return;
    }
    for y in miny..=maxy {
        for x in minx..=maxx {
            let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
            let w0 = edge(t[1], t[2], px, py) / area;
            let w1 = edge(t[2], t[0], px, py) / area;
            let w2 = edge(t[0], t[1], px, py) / area;
            if w0 < 0.0 || w1 < 0.0 || w2 < 0.0 {
                continue;
            }
            let z = w0 * t[0].z + w1 * t[1].z + w2 * t[2].z;
            let i = (y * w + x) as usize;
            if z > depth[i] {
                depth[i] = z;
                img.put_pixel(x as u32, y as u32, colour);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{filter_down, render};
    use image::{Rgb, RgbImage};
    use luz_surface::{Connectivity, Phantom, PhantomKind, track};

    #[test]
    fn detail_finer_than_a_pixel_averages_out() {
        // Stripes one sample wide: the filtered image is their mean grey everywhere inside.
        let fine = RgbImage::from_fn(64, 64, |x, _| {
            if x % 2 == 0 {
                Rgb([0, 0, 0])
            } else {
                Rgb([200, 200, 200])
            }
        });
        let out = filter_down(&fine, 4);
        assert_eq!(out.dimensions(), (16, 16));
        for x in 1..15 {
            assert_eq!(out.get_pixel(x, 8).0, [100, 100, 100], "x = {x}");
        }
    }

    #[test]
    fn a_ball_fills_the_middle_of_its_preview() {
        let volume = Phantom::new(PhantomKind::Ball, 21)
            .unwrap()
            .binary()
            .unwrap();
        let mesh = track(&volume, Connectivity::Six).unwrap();
        let img = render(&mesh, 64, 30.0, 25.0);
        assert_eq!(img.dimensions(), (64, 64));
        assert_ne!(img.get_pixel(32, 32).0, [250, 250, 250]);
        assert_eq!(img.get_pixel(0, 0).0, [250, 250, 250]);
    }
}
