//! Tests of the integrators: packets against single rays, light sums, limits.

use super::*;
use crate::radiance::Rgb;
use std::path::Path;

/// A sphere on a floor under a point light and a square lamp, `samples` per area light.
fn lit_scene(samples: u32) -> Scene {
    lit_scene_with(samples, "")
}

/// [`lit_scene`] with the shapes `extra` (TOML) added.
fn lit_scene_with(samples: u32, extra: &str) -> Scene {
    let text = format!(
        r#"
[camera]
position = [0.0, 1.5, 5.0]
look_at = [0.0, 0.5, 0.0]
fov = 30.0
width = 16
height = 12

[render]
integrator = "whitted"
spp = 8
area_samples = {samples}

[materials.white]
type = "matte"
albedo = [0.8, 0.8, 0.8]

[materials.plastic]
type = "plastic"
diffuse = [0.6, 0.2, 0.2]
specular = [0.3, 0.3, 0.3]
exponent = 40.0

[materials.lamp]
type = "emissive"
radiance = [30.0, 30.0, 30.0]

[[shapes]]
type = "plane"
point = [0.0, 0.0, 0.0]
normal = [0.0, 1.0, 0.0]
size = 8.0
material = "white"

[[shapes]]
type = "sphere"
centre = [0.0, 0.6, 0.0]
radius = 0.6
material = "plastic"

[[shapes]]
type = "quad"
corner = [0.5, 3.0, 0.5]
u = [0.6, 0.0, 0.0]
v = [0.0, 0.0, 0.6]
material = "lamp"

[[lights]]
type = "point"
position = [-2.0, 3.0, 2.0]
intensity = [8.0, 8.0, 8.0]
{extra}"#
    );
    crate::scene_file::parse(&text, Path::new(".")).expect("a valid scene")
}

proptest::proptest! {
    /// The AVX2 copy of the constant-BRDF gains gives the baseline loop's gains and
    /// dropped lanes bit for bit (where the CPU can run it), directions facing away,
    /// NaN directions and zero BRDFs included.
    #[test]
    fn constant_gains_compiled_for_avx2_are_the_baseline_gains(
        n in proptest::array::uniform3(-1.0f32..1.0),
        f in proptest::array::uniform3(0.0f32..1.0),
        wi in proptest::array::uniform3(proptest::array::uniform8(-1.0f32..1.0)),
        scale in proptest::array::uniform8(0.0f32..10.0),
        zero_brdf in proptest::bool::ANY,
        nan_lane in proptest::option::of(0usize..LANES),
    ) {
        let mut wi = wi;
        if let Some(i) = nan_lane {
            wi[1][i] = f32::NAN;
        }
        #[cfg(target_arch = "x86_64")]
        if crate::accel::simd::avx2_detected() {
            let f = if zero_brdf { Vec3::ZERO } else { Vec3::from(f) };
            let pass = SampleLanes { wi, scale, kept: 0xff, ..SampleLanes::empty() };
            let (n, radiance) = (Vec3::from(n), Vec3::new(1.0, 2.0, 3.0));
            let g = Gain { value: Vec3::ZERO, target: 5 };
            let (mut base, mut wide) = ([g; LANES], [g; LANES]);
            let dropped = constant_gains_lanes(n, f, &pass, radiance, 0.0625, 3, &mut base);
            // SAFETY: the CPU has AVX2.
            let wide_dropped =
                unsafe { constant_gains_avx2(n, f, &pass, radiance, 0.0625, 3, &mut wide) };
            proptest::prop_assert_eq!(dropped, wide_dropped);
            let bits = |g: &[Gain; LANES]| {
                let word = |g: &Gain| g.value.to_array().map(f32::to_bits);
                g.iter().flat_map(|g| word(g).into_iter().chain([g.target])).collect::<Vec<_>>()
            };
            proptest::prop_assert_eq!(bits(&base), bits(&wide));
            if zero_brdf {
                proptest::prop_assert_eq!(dropped, 0xff);
            }
            if let Some(i) = nan_lane {
                proptest::prop_assert_eq!(dropped >> i & 1, 1);
            }
        }
    }
}

/// The objects exempt from a shadow ray's tests (the quad it leaves, the emitter it
/// ends at) never block it: for the light samples of every lit point of a scene with
/// a floor quad, a quad lamp and a sphere lamp, the ray is blocked with the exemptions
/// exactly when it is blocked without them, in packets and alone.
#[test]
fn exempt_objects_never_block_their_shadow_rays() {
    let sphere_lamp = r#"
[[shapes]]
type = "sphere"
centre = [-1.5, 2.0, -0.5]
radius = 0.4
material = "lamp"
"#;
    let scene = lit_scene_with(16, sphere_lamp);
    assert_eq!(scene.area_lights.len(), 2);
    let cam = &scene.camera;
    let (mut q, mut sampler) = (RayQuery::default(), Sampler::new(3, 0));
    let (mut exempt_seen, mut blocked_seen, mut rays) = (0, 0, Vec::new());
    for y in 0..cam.height {
        for x in 0..cam.width {
            let ray = cam.ray(x as f32 + 0.5, y as f32 + 0.5);
            let Some(hit) = scene.intersect_with(&mut q, &ray) else {
                continue;
            };
            if !scene.materials()[hit.material as usize].is_lit_directly() {
                continue;
            }
            let (ng, _) = facing(&hit, -ray.dir);
            let p = offset(hit.shadow_point, ng);
            for a in &scene.area_lights {
                let rule = hit.self_shadow.towards(a.object);
                a.for_each_sample(p, &mut sampler, 16, |ls| {
                    rays.push(ShadowRay {
                        origin: p,
                        dir: ls.wi,
                        dist: ls.distance,
                        rule,
                    });
                });
            }
        }
    }
    for chunk in rays.chunks(LANES) {
        let free = scene.unblocked_packet(&mut q, chunk);
        for (i, r) in chunk.iter().enumerate() {
            let plain = SelfShadow {
                exempt: [u32::MAX; 2],
                ..r.rule
            };
            let alone =
                scene.shadow_ray_from(&mut q, r.rule, r.origin, r.dir, r.dist, &mut Vec::new());
            let without =
                scene.shadow_ray_from(&mut q, plain, r.origin, r.dir, r.dist, &mut Vec::new());
            assert_eq!(alone, without, "ray {r:?}");
            assert_eq!(free >> i & 1 == 1, alone, "ray {r:?} in a packet");
            exempt_seen += usize::from(r.rule.exempt[0] != u32::MAX);
            blocked_seen += usize::from(!alone);
        }
    }
    assert!(
        exempt_seen > 100 && blocked_seen > 10,
        "{exempt_seen} {blocked_seen}"
    );
}

/// The packet tracer gives each camera ray exactly the radiance it gets alone: with
/// passes of light samples that fill the queue's batches (16) or not (13, a pass of
/// five), and when a packet's light samples outnumber the shadow rays that wait at
/// once (200 samples per point: they are traced in several rounds). The floor's
/// points under the lamp keep every sample, the sphere's sides some.
#[test]
fn packets_give_the_radiance_of_single_rays() {
    for samples in [13, 16, 200] {
        let scene = lit_scene(samples);
        // Eight lit points with a shadow ray per sample and one for the point light.
        let per_packet = LANES * (samples as usize + 1);
        assert_eq!(per_packet > MAX_PENDING, samples == 200);
        assert_packets_match_single_rays(&scene);
    }
}

/// The same where a packet's lanes take different paths: a mirror sphere (shaded
/// lane by lane, drawing the random numbers of its reflection's light samples), the
/// plastic sphere (whose point lights are taken one by one) and the matte floor (in
/// lanes), under two point lights; and under the local integrator (no area lights,
/// every point light one by one).
#[test]
fn packets_give_the_radiance_of_single_rays_when_lanes_take_different_paths() {
    let extra = r#"
[[lights]]
type = "point"
position = [2.0, 2.5, 1.0]
intensity = [4.0, 5.0, 6.0]

[materials.mirror]
type = "mirror"

[[shapes]]
type = "sphere"
centre = [-0.9, 0.35, 0.6]
radius = 0.35
material = "mirror"
"#;
    let whitted = lit_scene_with(16, extra);
    assert_eq!(whitted.point_lights.len(), 2);
    assert_packets_match_single_rays(&whitted);
    let mut local = whitted.clone();
    local.settings.integrator = IntegratorKind::Local;
    assert_packets_match_single_rays(&local);
}

/// For every pixel of `scene`, eight rays traced as a packet get the radiance that
/// each gets alone, bit for bit, all eight drawing from one sampler stream; and so do
/// sixteen camera rays handed over as directions in two packets of lanes
/// ([`radiance_from`], the renderer's path, which finds both packets' hits in one walk
/// and traces their shadow rays together), and the first eight alone that way.
fn assert_packets_match_single_rays(scene: &Scene) {
    let cam = &scene.camera;
    let mut ctx = Context::default();
    for y in 0..cam.height {
        for x in 0..cam.width {
            let points: Vec<(f32, f32)> = (0..2 * LANES)
                .map(|k| (x as f32 + 0.06 * k as f32, y as f32 + 0.3 + 0.02 * k as f32))
                .collect();
            let mut rays = [Ray::new(cam.position, cam.forward); 2 * LANES];
            cam.rays(&points[..LANES], &mut rays[..LANES]);
            cam.rays(&points[LANES..], &mut rays[LANES..]);
            let seed = u64::from(y * cam.width + x);
            let mut packed = [Sampler::new(7, seed)];
            let mut out = [Rgb::zero(); 2 * LANES];
            let owner = [0; 2 * LANES];
            let (first, second) = out.split_at_mut(LANES);
            radiance_packet(scene, &rays[..LANES], &mut packed, &owner, &mut ctx, first);
            radiance_packet(scene, &rays[LANES..], &mut packed, &owner, &mut ctx, second);
            let dirs = [
                cam.directions(&points[..LANES]),
                cam.directions(&points[LANES..]),
            ];
            let pos = cam.position;
            let mut from_lanes = [Sampler::new(7, seed)];
            let mut camera = [Rgb::zero(); 2 * LANES];
            let lanes = &mut from_lanes;
            let camera_rays = |n| CameraRays {
                origin: pos,
                dirs: &dirs,
                n,
            };
            radiance_from(
                scene,
                &camera_rays(2 * LANES),
                lanes,
                &owner,
                &mut ctx,
                &mut camera,
            );
            let mut from_one = [Sampler::new(7, seed)];
            let mut one = [Rgb::zero(); LANES];
            let lanes = &mut from_one;
            radiance_from(
                scene,
                &camera_rays(LANES),
                lanes,
                &owner,
                &mut ctx,
                &mut one,
            );
            let mut alone = Sampler::new(7, seed);
            for (k, ray) in rays.iter().enumerate() {
                let single: Rgb = radiance(scene, ray, &mut alone, &mut ctx);
                let l = out[k].intensity();
                assert_eq!(single.intensity(), l, "pixel ({x}, {y}), ray {k}");
                let c = camera[k].intensity();
                assert_eq!(c, l, "pixel ({x}, {y}), ray {k}, camera lanes");
                if k < LANES {
                    let c = one[k].intensity();
                    assert_eq!(c, l, "pixel ({x}, {y}), ray {k}, one packet");
                }
                assert!(l.is_finite());
            }
        }
    }
}
