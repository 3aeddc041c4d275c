//! Ray intersection of the primitive shapes: sphere, parallelogram quad and triangle.
//!
//! Each function returns the ray parameter of the nearest hit in `(tmin, tmax)` (or
//! `None`), plus what shading needs. Edges and corners count as inside (closed shapes),
//! so rays along shared edges of a mesh never slip through.

use glam::{Vec3, Vec3A};

/// Smallest ray parameter accepted, relative to the scene scale (avoids self-hits).
pub const T_MIN: f32 = 1e-4;

/// Nearest hit of the ray `o + t·d` (unit `d`) with the sphere of `centre` and `radius`,
/// for `t` in `(tmin, tmax)`. Solved in the numerically stable form (no cancellation
/// when the ray starts far away).
#[inline(always)]
pub fn intersect_sphere(
    centre: Vec3,
    radius: f32,
    o: Vec3,
    d: Vec3,
    tmin: f32,
    tmax: f32,
) -> Option<f32> {
    let oc = o - centre;
    let b = oc.dot(d);
    // Distance² from the centre to the line, computed without subtracting large numbers.
    let perp = oc - b * d;
    let disc = radius * radius - perp.length_squared();
    if disc < 0.0 {
        return None;
    }
    let sq = disc.sqrt();
    let q = if b > 0.0 { -b - sq } else { -b + sq };
    let c = oc.length_squared() - radius * radius;
    let (t0, t1) = if b > 0.0 { (q, c / q) } else { (c / q, q) };
    let (t0, t1) = if t0 <= t1 { (t0, t1) } else { (t1, t0) };
    if t0 > tmin && t0 < tmax {
        Some(t0)
    } else if t1 > tmin && t1 < tmax {
        Some(t1)
    } else {
        None
    }
}

/// Hit of the ray with the parallelogram `corner + s·u + t·v`, `s, t ∈ [0, 1]`; returns
/// `(t, s, t_param)`.
pub fn intersect_quad(
    corner: Vec3,
    u: Vec3,
    v: Vec3,
    o: Vec3,
    d: Vec3,
    tmin: f32,
    tmax: f32,
) -> Option<(f32, f32, f32)> {
    QuadGeometry::new(corner, u, v).intersect(o, d, tmin, tmax)
}

/// A parallelogram `corner + s·u + t·v` with its plane and dual basis precomputed, so a
/// ray test costs three dot products and one division (theory §8).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuadGeometry {
    /// Corner.
    pub corner: Vec3A,
    /// Unnormalised plane normal `u × v`.
    pub n: Vec3A,
    /// Dual vector of `u`: `(v × n)/|n|²`, so `s = (p − corner)·du`.
    pub du: Vec3A,
    /// Dual vector of `v`: `(n × u)/|n|²`, so `t = (p − corner)·dv`.
    pub dv: Vec3A,
}

impl QuadGeometry {
    /// Precomputes the plane and dual basis of the parallelogram (edges not parallel).
    pub fn new(corner: Vec3, u: Vec3, v: Vec3) -> Self {
        let n = u.cross(v);
        let nn = n.length_squared();
        QuadGeometry {
            corner: corner.into(),
            n: n.into(),
            du: (v.cross(n) / nn).into(),
            dv: (n.cross(u) / nn).into(),
        }
    }

    /// Nearest hit in `(tmin, tmax)` of the ray `o + t·d`: `(t, s, t_param)`; edges are
    /// inside.
    #[inline(always)]
    pub fn intersect(
        &self,
        o: impl Into<Vec3A>,
        d: impl Into<Vec3A>,
        tmin: f32,
        tmax: f32,
    ) -> Option<(f32, f32, f32)> {
        let (o, d) = (o.into(), d.into());
        let denom = self.n.dot(d);
        if denom == 0.0 {
            return None;
        }
        let t = self.n.dot(self.corner - o) / denom;
        if !(t > tmin && t < tmax) {
            return None;
        }
        let p = o + d * t - self.corner;
        let s = p.dot(self.du);
        let w = p.dot(self.dv);
        if (0.0..=1.0).contains(&s) && (0.0..=1.0).contains(&w) {
            Some((t, s, w))
        } else {
            None
        }
    }
}

/// Möller–Trumbore hit of the ray with the triangle `(v0, v0 + e1, v0 + e2)`; returns
/// `(t, b1, b2)` with barycentrics `(1 − b1 − b2, b1, b2)`. Edges are inside.
#[inline(always)]
pub fn intersect_triangle<V: Into<Vec3A>>(
    v0: V,
    e1: V,
    e2: V,
    o: V,
    d: V,
    tmin: f32,
    tmax: f32,
) -> Option<(f32, f32, f32)> {
    let (v0, e1, e2, o, d) = (v0.into(), e1.into(), e2.into(), o.into(), d.into());
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let inv = 1.0 / det;
    let s = o - v0;
    let b1 = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&b1) {
        return None;
    }
    let q = s.cross(e1);
    let b2 = d.dot(q) * inv;
    if b2 < 0.0 || b1 + b2 > 1.0 {
        return None;
    }
    let t = e2.dot(q) * inv;
    if t > tmin && t < tmax {
        Some((t, b1, b2))
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn unit(x: f32, y: f32, z: f32) -> Option<Vec3> {
        let v = Vec3::new(x, y, z);
        (v.length() > 1e-2).then(|| v.normalize())
    }

    #[test]
    fn sphere_head_on_hits_at_distance_minus_radius() {
        let t = intersect_sphere(
            Vec3::ZERO,
            2.0,
            Vec3::new(0.0, 0.0, 10.0),
            -Vec3::Z,
            T_MIN,
            f32::INFINITY,
        );
        assert!((t.unwrap() - 8.0).abs() < 1e-5);
        // From inside: the far wall.
        let t = intersect_sphere(Vec3::ZERO, 2.0, Vec3::ZERO, Vec3::X, T_MIN, f32::INFINITY);
        assert!((t.unwrap() - 2.0).abs() < 1e-6);
    }

    #[test]
    fn sphere_from_far_away_keeps_precision() {
        let t = intersect_sphere(
            Vec3::ZERO,
            1.0,
            Vec3::new(0.0, 0.0, 1e4),
            -Vec3::Z,
            T_MIN,
            f32::INFINITY,
        )
        .unwrap();
        assert!((t - (1e4 - 1.0)).abs() < 2e-3);
    }

    proptest! {
        #[test]
        fn sphere_hit_lies_on_surface_and_matches_analytic_distance(
            ox in -5.0f32..5.0, oy in -5.0f32..5.0, oz in 4.0f32..8.0,
            tx in -1.5f32..1.5, ty in -1.5f32..1.5,
        ) {
            let o = Vec3::new(ox, oy, oz);
            let d = (Vec3::new(tx, ty, 0.0) - o).normalize();
            let r = 1.2;
            // Analytic: distance of the line from the centre decides hit or miss.
            let b = o.dot(d);
            let h2 = o.length_squared() - b * b;
            let hit = intersect_sphere(Vec3::ZERO, r, o, d, T_MIN, f32::INFINITY);
            if h2 < r * r - 1e-3 {
                let t = hit.expect("line passes inside the sphere");
                prop_assert!((t - (-b - (r * r - h2).sqrt())).abs() < 1e-3);
                prop_assert!(((o + d * t).length() - r).abs() < 1e-4);
            } else if h2 > r * r + 1e-3 {
                prop_assert!(hit.is_none());
            }
        }

        #[test]
        fn grazing_sphere_rays_are_consistent(y in -1e-3f32..1e-3) {
            // A ray tangent to the unit sphere (up to ±1e-3): hits iff |offset| <= r.
            let o = Vec3::new(-5.0, 1.0 + y, 0.0);
            let hit = intersect_sphere(Vec3::ZERO, 1.0, o, Vec3::X, T_MIN, f32::INFINITY);
            if y < -1e-5 {
                let t = hit.expect("inside the tangent");
                prop_assert!((t - (5.0 - (1.0 - (1.0 + y) * (1.0 + y)).sqrt())).abs() < 2e-3);
            }
            if y > 1e-5 {
                prop_assert!(hit.is_none());
            }
        }

        #[test]
        fn quad_hit_matches_plane_and_bounds(
            px in -0.5f32..1.5, py in -0.5f32..1.5,
            dx in -0.5f32..0.5, dy in -0.5f32..0.5,
        ) {
            let corner = Vec3::new(0.0, 0.0, 0.0);
            let u = Vec3::new(2.0, 0.0, 0.0);
            let v = Vec3::new(0.0, 3.0, 0.0);
            let target = Vec3::new(px * 2.0, py * 3.0, 0.0);
            let o = target + Vec3::new(dx, dy, 1.0) * 4.0;
            let d = (target - o).normalize();
            let hit = intersect_quad(corner, u, v, o, d, T_MIN, f32::INFINITY);
            let inside = (0.0..=1.0).contains(&px) && (0.0..=1.0).contains(&py);
            let margin = px.min(py).min(1.0 - px).min(1.0 - py).abs();
            if margin > 1e-4 {
                prop_assert_eq!(hit.is_some(), inside);
            }
            if let Some((t, s, w)) = hit {
                prop_assert!((t - (target - o).length()).abs() < 1e-3);
                prop_assert!((s - px).abs() < 1e-4 && (w - py).abs() < 1e-4);
            }
        }

        #[test]
        fn triangle_barycentrics_reproduce_the_hit_point(
            a in 0.0f32..1.0, b in 0.0f32..1.0,
            ox in -3.0f32..3.0, oy in -3.0f32..3.0, oz in 1.0f32..3.0,
        ) {
            prop_assume!(a + b <= 1.0);
            let v0 = Vec3::new(0.1, -0.2, 0.3);
            let e1 = Vec3::new(1.0, 0.2, -0.1);
            let e2 = Vec3::new(-0.3, 1.1, 0.2);
            let target = v0 + a * e1 + b * e2;
            let o = target + Vec3::new(ox, oy, oz);
            let Some(d) = unit(target.x - o.x, target.y - o.y, target.z - o.z) else { return Ok(()); };
            let margin = a.min(b).min(1.0 - a - b);
            let hit = intersect_triangle(v0, e1, e2, o, d, T_MIN, f32::INFINITY);
            if margin > 1e-4 {
                let (t, b1, b2) = hit.expect("interior point");
                prop_assert!((b1 - a).abs() < 1e-3 && (b2 - b).abs() < 1e-3);
                prop_assert!((o + d * t - target).length() < 1e-3);
            }
        }

        #[test]
        fn rays_along_a_shared_edge_hit_one_of_the_two_triangles(s in 0.001f32..0.999, h in 0.5f32..3.0) {
            // Two triangles sharing the edge from (0,0,0) to (1,1,0); aim exactly at the edge.
            let a = Vec3::ZERO;
            let b = Vec3::new(1.0, 0.0, 0.0);
            let c = Vec3::new(1.0, 1.0, 0.0);
            let d4 = Vec3::new(0.0, 1.0, 0.0);
            let target = Vec3::new(s, s, 0.0);
            let o = target + Vec3::new(0.0, 0.0, h);
            let d = -Vec3::Z;
            let t1 = intersect_triangle(a, b - a, c - a, o, d, T_MIN, f32::INFINITY);
            let t2 = intersect_triangle(a, c - a, d4 - a, o, d, T_MIN, f32::INFINITY);
            prop_assert!(t1.is_some() || t2.is_some());
        }
    }

    #[test]
    fn ray_in_the_triangle_plane_misses() {
        let hit = intersect_triangle(
            Vec3::ZERO,
            Vec3::X,
            Vec3::Y,
            Vec3::new(-1.0, 0.2, 0.0),
            Vec3::X,
            T_MIN,
            f32::INFINITY,
        );
        assert!(hit.is_none());
        let hit = intersect_quad(
            Vec3::ZERO,
            Vec3::X,
            Vec3::Y,
            Vec3::new(-1.0, 0.2, 0.0),
            Vec3::X,
            T_MIN,
            f32::INFINITY,
        );
        assert!(hit.is_none());
    }
}
