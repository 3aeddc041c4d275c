//! A quick preview of a quad mesh: orthographic projection, z-buffer, flat shading by the
//! face normal, so the blocky voxel surface is visible as it is.

use glam::{DMat3, DVec3};
use image::{Rgb, RgbImage};
use luz_surface::QuadMesh;

/// Renders `mesh` seen from azimuth `azimuth` and elevation `elevation` (degrees) into a
/// `size`×`size` image; the mesh is scaled to fit with a small border.
pub fn render(mesh: &QuadMesh, size: u32, azimuth: f64, elevation: f64) -> RgbImage {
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
