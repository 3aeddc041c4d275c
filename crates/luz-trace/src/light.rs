//! Lights (theory §8): point lights (optionally linearly polarized) and area lights
//! (emissive quads and spheres, sampled by Monte Carlo, optionally linearly polarized).

use crate::error::{Result, TraceError, check_colour, direction, finite};
use crate::ray::perpendicular;
use crate::sampler::Sampler;
use crate::scene::{LANES, for_lanes};
use glam::Vec3;
use std::f32::consts::PI;

/// Linear polarization of a light: the electric field lies at `angle_deg` from the
/// reference `axis` projected perpendicular to the propagation direction, measured
/// counter-clockwise seen by an observer looking into the beam (right-handed about the
/// propagation direction).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearPolarization {
    /// World reference axis (the 0° direction).
    pub axis: Vec3,
    /// Angle of the electric field from the axis, degrees.
    pub angle_deg: f32,
}

impl LinearPolarization {
    /// Polarization at `angle_deg` from `axis`.
    pub fn new(axis: Vec3, angle_deg: f32) -> Result<Self> {
        let axis = direction("polarization.axis", axis)?;
        if !angle_deg.is_finite() {
            return Err(TraceError::invalid(
                "polarization.angle",
                angle_deg,
                "must be finite",
            ));
        }
        Ok(LinearPolarization { axis, angle_deg })
    }

    /// The unit electric-field direction for light propagating along unit `dir`.
    pub fn field_axis(&self, dir: Vec3) -> Vec3 {
        rotate_about(
            perpendicular(self.axis, dir),
            dir,
            self.angle_deg.to_radians(),
        )
    }
}

/// Rotates `a` (perpendicular to unit `d`) by `angle` radians right-handedly about `d`.
pub fn rotate_about(a: Vec3, d: Vec3, angle: f32) -> Vec3 {
    let (s, c) = angle.sin_cos();
    a * c + d.cross(a) * s
}

/// A point light of radiant intensity `intensity` (W/sr per channel).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointLight {
    /// Position.
    pub position: Vec3,
    /// Intensity per channel; the irradiance at distance d is `intensity·cosθ/d²`.
    pub intensity: Vec3,
    /// Optional linear polarization.
    pub polarization: Option<LinearPolarization>,
}

impl PointLight {
    /// An unpolarized point light.
    pub fn new(position: Vec3, intensity: Vec3) -> Result<Self> {
        Ok(PointLight {
            position: finite("light.position", position)?,
            intensity: check_colour("light.intensity", intensity)?,
            polarization: None,
        })
    }

    /// The same light, linearly polarized.
    pub fn polarized(mut self, p: LinearPolarization) -> Self {
        self.polarization = Some(p);
        self
    }
}

/// The geometry of an area emitter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Emitter {
    /// The parallelogram `corner + s·u + t·v`, emitting on the side of `u × v`.
    Quad {
        /// Corner.
        corner: Vec3,
        /// First edge.
        u: Vec3,
        /// Second edge.
        v: Vec3,
    },
    /// A sphere emitting outwards.
    Sphere {
        /// Centre.
        centre: Vec3,
        /// Radius.
        radius: f32,
    },
}

/// An area light: an emissive shape of constant radiance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AreaLight {
    /// Primitive of the emitter.
    pub emitter: Emitter,
    /// Emitted radiance per channel.
    pub radiance: Vec3,
    /// Index of the scene object that is this emitter.
    pub object: u32,
    /// Linear polarization of the emitted light (the object's reference axis and the
    /// material's angle); `None`: unpolarized.
    pub polarization: Option<LinearPolarization>,
}

/// One light sample as seen from a shading point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LightSample {
    /// Unit direction from the shading point towards the light.
    pub wi: Vec3,
    /// Distance to the sampled light point.
    pub distance: f32,
    /// Irradiance-producing weight: the incident radiance divided by the pdf of the
    /// solid-angle sample (multiply by BRDF·cosθ to get the estimate).
    pub weight: Vec3,
}

impl AreaLight {
    /// Samples a point of the emitter as seen from `p` (a quad: uniform in area, pdf
    /// `d²/(A cosθ_l)` in solid angle; a sphere: uniform in the cone it subtends); `None`
    /// if the point faces away, lies on the emitter or inside the sphere. The one-sample
    /// case of [`AreaLight::for_each_sample`].
    #[inline]
    pub fn sample(&self, p: Vec3, sampler: &mut Sampler) -> Option<LightSample> {
        let lanes = Sampling::of(&self.emitter).lanes(p, sampler, 1);
        (lanes.kept & 1 == 1).then(|| lanes.get(0, self.radiance))
    }

    /// `n` light samples as seen from `p`, drawn from `sampler` in the order of `n` calls
    /// to [`AreaLight::sample`] and equal to theirs: `f(sample)` for each
    /// sample that faces the emitter (and is not at it), in order. They are computed eight
    /// at a time into lanes (structure of arrays), a quad's in one pass that the compiler
    /// turns into vector square roots and divisions, so the sixteen samples of a shading
    /// point (theory §8) cost two passes rather than sixteen dependent chains.
    #[inline]
    pub fn for_each_sample(
        &self,
        p: Vec3,
        sampler: &mut Sampler,
        n: u32,
        mut f: impl FnMut(LightSample),
    ) {
        self.for_each_pass(p, sampler, n, |batch| {
            for_lanes(batch.kept, |i| f(batch.get(i, self.radiance)));
        });
    }

    /// The `n` samples of [`AreaLight::for_each_sample`], drawn in the same order, as
    /// passes of up to eight lanes: `f(pass)` for each, the samples facing the emitter
    /// set in [`SampleLanes::kept`] (lanes past the pass's samples never are).
    #[inline]
    pub(crate) fn for_each_pass(
        &self,
        p: Vec3,
        sampler: &mut Sampler,
        n: u32,
        mut f: impl FnMut(&SampleLanes),
    ) {
        let shape = Sampling::of(&self.emitter);
        let mut left = n as usize;
        while left > 0 {
            let k = left.min(SAMPLE_LANES);
            f(&shape.lanes(p, sampler, k));
            left -= k;
        }
    }
}

/// An emitter as its samples need it, set up once per shading point
/// ([`AreaLight::for_each_pass`]): a quad with its unit normal and area.
#[derive(Debug, Clone, Copy)]
enum Sampling {
    /// A parallelogram emitter ([`QuadPatch`]).
    Quad(QuadPatch),
    /// A sphere emitter: centre and radius.
    Sphere(Vec3, f32),
}

impl Sampling {
    /// The set-up of `emitter`.
    #[inline(always)]
    fn of(emitter: &Emitter) -> Sampling {
        match *emitter {
            Emitter::Quad { corner, u, v } => Sampling::Quad(QuadPatch::new(corner, u, v)),
            Emitter::Sphere { centre, radius } => Sampling::Sphere(centre, radius),
        }
    }

    /// `k ≤ 8` samples as seen from `p`: a quad's in lanes, a sphere's one by one.
    #[inline(always)]
    fn lanes(&self, p: Vec3, sampler: &mut Sampler, k: usize) -> SampleLanes {
        let mut s = SampleLanes::empty();
        match *self {
            Sampling::Quad(ref quad) => {
                let (mut a, mut b) = ([0.0f32; SAMPLE_LANES], [0.0f32; SAMPLE_LANES]);
                sampler.fill_2d(&mut a, &mut b, k);
                #[cfg(target_arch = "x86_64")]
                if crate::accel::simd::avx2() {
                    // SAFETY: the CPU has AVX2.
                    unsafe { s.quad_avx2(quad, p, &a, &b, k) };
                    return s;
                }
                s.quad(quad, p, &a, &b, k);
            }
            Sampling::Sphere(centre, radius) => {
                for i in 0..k {
                    if let Some((wi, d, solid_angle)) = sphere_sample(centre, radius, p, sampler) {
                        s.set(i, wi.to_array(), d, solid_angle);
                    }
                }
            }
        }
        s
    }
}

/// A quad emitter `corner + a·u + b·v` with its unit normal `u × v / |u × v|` and area
/// `|u × v|`, the same for every sample of a shading point.
#[derive(Debug, Clone, Copy)]
struct QuadPatch {
    corner: Vec3,
    u: Vec3,
    v: Vec3,
    normal: Vec3,
    area: f32,
}

impl QuadPatch {
    /// The patch of corner `corner` and edges `u`, `v`.
    #[inline(always)]
    fn new(corner: Vec3, u: Vec3, v: Vec3) -> QuadPatch {
        let n_area = u.cross(v);
        let area = n_area.length();
        QuadPatch {
            corner,
            u,
            v,
            normal: n_area / area,
            area,
        }
    }
}

/// A direction to a sphere emitter seen from `p`, uniform in the cone it subtends, with
/// the distance to its surface and the cone's solid angle (the weight over the radiance);
/// `None` from inside the sphere.
#[inline(always)]
fn sphere_sample(
    centre: Vec3,
    radius: f32,
    p: Vec3,
    sampler: &mut Sampler,
) -> Option<(Vec3, f32, f32)> {
    let to_c = centre - p;
    let dc2 = to_c.length_squared();
    if dc2 <= radius * radius {
        return None;
    }
    let dc = dc2.sqrt();
    let axis = to_c / dc;
    let cos_max = (1.0 - radius * radius / dc2).max(0.0).sqrt();
    let (a, b) = sampler.next_2d();
    let cos_t = 1.0 - a * (1.0 - cos_max);
    let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
    let phi = 2.0 * PI * b;
    let (t1, t2) = crate::ray::orthonormal_basis(axis);
    let wi = (axis * cos_t + (t1 * phi.cos() + t2 * phi.sin()) * sin_t).normalize();
    let distance = crate::shape::intersect_sphere(centre, radius, p, wi, 0.0, f32::INFINITY)
        .unwrap_or(dc - radius);
    Some((wi, distance, 2.0 * PI * (1.0 - cos_max)))
}

/// Samples per pass of [`AreaLight::for_each_sample`]: a pass fills one batch of the
/// packet tracer's shadow rays.
pub(crate) const SAMPLE_LANES: usize = LANES;

/// Up to eight light samples seen from one point, one array per quantity.
pub(crate) struct SampleLanes {
    /// Unit directions to the light points, one array per axis.
    pub(crate) wi: [[f32; SAMPLE_LANES]; 3],
    /// Distances to the light points.
    pub(crate) distance: [f32; SAMPLE_LANES],
    /// The weight over the radiance (`A cosθ_l / d²` for a quad, the solid angle for a
    /// sphere).
    pub(crate) scale: [f32; SAMPLE_LANES],
    /// The samples kept (bit `i`: lane `i`).
    pub(crate) kept: u32,
}

impl SampleLanes {
    /// No samples.
    #[inline(always)]
    pub(crate) fn empty() -> SampleLanes {
        SampleLanes {
            wi: [[0.0; SAMPLE_LANES]; 3],
            distance: [0.0; SAMPLE_LANES],
            scale: [0.0; SAMPLE_LANES],
            kept: 0,
        }
    }

    /// The sample of lane `i` for an emitter of radiance `radiance`.
    #[inline(always)]
    pub(crate) fn get(&self, i: usize, radiance: Vec3) -> LightSample {
        LightSample {
            wi: self.dir(i),
            distance: self.distance[i],
            weight: radiance * self.scale[i],
        }
    }

    /// The direction of lane `i`.
    #[inline(always)]
    pub(crate) fn dir(&self, i: usize) -> Vec3 {
        Vec3::new(self.wi[0][i], self.wi[1][i], self.wi[2][i])
    }

    /// Lane `i` holds a kept sample.
    #[inline(always)]
    fn set(&mut self, i: usize, wi: [f32; 3], distance: f32, scale: f32) {
        for (lane, w) in self.wi.iter_mut().zip(wi) {
            lane[i] = w;
        }
        self.distance[i] = distance;
        self.scale[i] = scale;
        self.kept |= 1 << i;
    }

    /// [`SampleLanes::quad`] compiled for AVX2, in eight-wide vector code: the same
    /// operations, so the same values, and the facing samples found by one vector
    /// comparison.
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn quad_avx2(
        &mut self,
        quad: &QuadPatch,
        p: Vec3,
        a: &[f32; SAMPLE_LANES],
        b: &[f32; SAMPLE_LANES],
        k: usize,
    ) {
        use crate::accel::simd::F32x8;
        let cos_l = self.quad_lanes(quad, p, a, b);
        let facing = F32x8::load(&cos_l).gt(F32x8::zero()).bitmask();
        self.kept |= facing & !(u32::MAX << k);
    }

    /// The first `k` of the points `corner + a·u + b·v` for the pairs `(a[i], b[i])`, seen
    /// from `p` (pdf_area = 1/A, so pdf_ω = d²/(A cosθ_l) and the weight is
    /// `L A cosθ_l / d²`): all eight lanes computed ([`SampleLanes::quad_lanes`]), the
    /// samples that face the emitter kept.
    #[inline(always)]
    fn quad(
        &mut self,
        quad: &QuadPatch,
        p: Vec3,
        a: &[f32; SAMPLE_LANES],
        b: &[f32; SAMPLE_LANES],
        k: usize,
    ) {
        let cos_l = self.quad_lanes(quad, p, a, b);
        // Behind the emitter, or at it (NaN cosine): not kept.
        for (i, &c) in cos_l.iter().enumerate().take(k) {
            self.kept |= u32::from(c > 0.0) << i;
        }
    }

    /// The eight lanes of [`SampleLanes::quad`] (the branch-free loop vectorizes): their
    /// directions, distances and weights set, their emitter cosines `cosθ_l` returned.
    #[inline(always)]
    fn quad_lanes(
        &mut self,
        quad: &QuadPatch,
        p: Vec3,
        a: &[f32; SAMPLE_LANES],
        b: &[f32; SAMPLE_LANES],
    ) -> [f32; SAMPLE_LANES] {
        let QuadPatch {
            corner,
            u,
            v,
            normal,
            area,
        } = *quad;
        let mut cos_l = [0.0f32; SAMPLE_LANES];
        for (i, (&a, &b)) in a.iter().zip(b).enumerate() {
            let to = [
                corner.x + a * u.x + b * v.x - p.x,
                corner.y + a * u.y + b * v.y - p.y,
                corner.z + a * u.z + b * v.z - p.z,
            ];
            let d2 = to[0] * to[0] + to[1] * to[1] + to[2] * to[2];
            let d = d2.sqrt();
            let wi = [to[0] / d, to[1] / d, to[2] / d];
            cos_l[i] = -(wi[0] * normal.x + wi[1] * normal.y + wi[2] * normal.z);
            for (lane, w) in self.wi.iter_mut().zip(wi) {
                lane[i] = w;
            }
            self.distance[i] = d;
            self.scale[i] = area * cos_l[i] / d2;
        }
        cos_l
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn field_axis_is_perpendicular_and_rotates_by_the_angle() {
        let dir = Vec3::new(0.2, -1.0, 0.1).normalize();
        let p0 = LinearPolarization::new(Vec3::X, 0.0).unwrap();
        let p90 = LinearPolarization::new(Vec3::X, 90.0).unwrap();
        let p45 = LinearPolarization::new(Vec3::X, 45.0).unwrap();
        let (a, b, c) = (p0.field_axis(dir), p90.field_axis(dir), p45.field_axis(dir));
        assert!(a.dot(dir).abs() < 1e-6 && b.dot(dir).abs() < 1e-6);
        assert!(a.dot(b).abs() < 1e-6);
        assert!((a.dot(c) - 0.5f32.sqrt()).abs() < 1e-6);
        assert!(
            (a.cross(b) - dir).length() < 1e-5,
            "right-handed about the propagation"
        );
    }

    #[test]
    fn quad_light_irradiance_matches_the_closed_form() {
        // Irradiance below the centre of a square of side 2a at height h, radiance L
        // (four corner rectangles of the parallel-rectangle form factor):
        // E = 4 L · a/√(a²+h²) · atan(a/√(a²+h²)).
        let (a, h) = (1.0f32, 2.0f32);
        let light = AreaLight {
            emitter: Emitter::Quad {
                corner: Vec3::new(-a, -a, h),
                u: Vec3::new(0.0, 2.0 * a, 0.0),
                v: Vec3::new(2.0 * a, 0.0, 0.0),
            },
            radiance: Vec3::ONE,
            object: 0,
            polarization: None,
        };
        let mut s = Sampler::new(3, 0);
        let n = 200_000;
        let mut e = 0.0f64;
        for _ in 0..n {
            let ls = light.sample(Vec3::ZERO, &mut s).expect("faces the point");
            e += (ls.weight.x * ls.wi.z) as f64;
        }
        e /= n as f64;
        let r = (a * a + h * h).sqrt();
        let exact = 4.0 * (a / r * (a / r).atan()) as f64;
        assert!((e - exact).abs() / exact < 0.01, "{e} vs {exact}");
    }

    #[test]
    fn sphere_light_irradiance_matches_the_closed_form() {
        // A sphere of radius R at distance D straight above: E = π L (R/D)².
        let light = AreaLight {
            emitter: Emitter::Sphere {
                centre: Vec3::new(0.0, 0.0, 4.0),
                radius: 1.0,
            },
            radiance: Vec3::ONE,
            object: 0,
            polarization: None,
        };
        let mut s = Sampler::new(5, 1);
        let n = 200_000;
        let mut e = 0.0f64;
        for _ in 0..n {
            let ls = light.sample(Vec3::ZERO, &mut s).unwrap();
            e += (ls.weight.x * ls.wi.z) as f64;
        }
        e /= n as f64;
        let exact = std::f64::consts::PI / 16.0;
        assert!((e - exact).abs() / exact < 0.01, "{e} vs {exact}");
    }

    proptest::proptest! {
        /// Samples taken eight at a time are those taken one by one, bit for bit, in the
        /// same order, and leave the sampler where they leave it, for any quad or sphere,
        /// point, seed and count (points behind the quad or inside the sphere included,
        /// where every sample is dropped).
        #[test]
        fn batched_samples_are_the_single_samples(
            c in proptest::array::uniform3(-2.0f32..2.0),
            u in proptest::array::uniform3(-1.0f32..1.0),
            v in proptest::array::uniform3(-1.0f32..1.0),
            p in proptest::array::uniform3(-3.0f32..3.0),
            seed in 0u64..1000,
            n in 0u32..40,
            sphere in proptest::bool::ANY,
        ) {
            let (u, v) = (Vec3::from(u), Vec3::from(v));
            proptest::prop_assume!(u.cross(v).length() > 1e-3);
            let emitter = if sphere {
                Emitter::Sphere { centre: Vec3::from(c), radius: u.length() + 0.05 }
            } else {
                Emitter::Quad { corner: Vec3::from(c), u, v }
            };
            let light = AreaLight {
                emitter,
                radiance: Vec3::new(1.0, 2.0, 3.0),
                object: 0,
                polarization: None,
            };
            let p = Vec3::from(p);
            let (mut one, mut many) = (Sampler::new(seed, 3), Sampler::new(seed, 3));
            let bits = |ls: LightSample| {
                [ls.wi, ls.weight].map(|w| w.to_array().map(f32::to_bits)).concat()
                    .into_iter().chain([ls.distance.to_bits()]).collect::<Vec<u32>>()
            };
            let single: Vec<_> =
                (0..n).filter_map(|_| light.sample(p, &mut one)).map(bits).collect();
            let mut batched = Vec::new();
            light.for_each_sample(p, &mut many, n, |ls| batched.push(bits(ls)));
            proptest::prop_assert_eq!(&single, &batched);
            proptest::prop_assert_eq!(one.next_u32(), many.next_u32());
        }

        /// The AVX2 copy of a quad's lanes gives the baseline code's values bit for bit
        /// (where the CPU can run it), for any quad, point, pairs and count.
        #[test]
        fn quad_lanes_compiled_for_avx2_are_the_baseline_lanes(
            c in proptest::array::uniform3(-2.0f32..2.0),
            u in proptest::array::uniform3(-1.0f32..1.0),
            v in proptest::array::uniform3(-1.0f32..1.0),
            p in proptest::array::uniform3(-3.0f32..3.0),
            a in proptest::array::uniform8(0.0f32..1.0),
            b in proptest::array::uniform8(0.0f32..1.0),
            k in 0usize..=SAMPLE_LANES,
        ) {
            #[cfg(target_arch = "x86_64")]
            if crate::accel::simd::avx2_detected() {
                let [c, u, v, p] = [c, u, v, p].map(Vec3::from);
                let (mut base, mut wide) = (SampleLanes::empty(), SampleLanes::empty());
                let quad = QuadPatch::new(c, u, v);
                base.quad(&quad, p, &a, &b, k);
                // SAFETY: the CPU has AVX2.
                unsafe { wide.quad_avx2(&quad, p, &a, &b, k) };
                let bits = |s: &SampleLanes| {
                    s.wi.iter().chain([&s.distance, &s.scale]).flatten()
                        .map(|x| x.to_bits()).chain([s.kept]).collect::<Vec<u32>>()
                };
                proptest::prop_assert_eq!(bits(&base), bits(&wide));
            }
        }
    }
}
