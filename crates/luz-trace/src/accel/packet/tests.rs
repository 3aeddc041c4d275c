//! Tests: packets find what single rays find.

use super::*;
use crate::Sampler;
use crate::accel::node::octant_inv4;
use crate::scene::tests::{shadow_mismatch, soup_with};
use proptest::prelude::*;

proptest! {
    /// Packets of up to eight rays, coherent (a narrow cone from nearby origins) or not
    /// (`cone` near 1: mixed octants, whose closest hits are traced one by one and
    /// whose shadow rays go as one packet), find exactly the closest hits
    /// and shadow answers that the rays find alone, with and without the near-origin
    /// rule of smooth-normal meshes, and with exempt objects shared by the lanes (then
    /// skipped) or not.
    #[test]
    fn packets_find_what_single_rays_find(
        seed in 0u64..1_000_000, n in 1u32..160, spread in 0.2f32..4.0,
        cone in 0.0f32..1.0, count in 1usize..=8, ruled in proptest::bool::ANY,
    ) {
        let (scene, _) = soup_with(seed, n, spread, ruled);
        let mut s = Sampler::new(seed, 3);
        let mut r = || s.next_f32() * 2.0 - 1.0;
        let mut q = RayQuery::default();
        for _ in 0..40 {
            let o = Vec3::new(r(), r(), r()) * 6.0;
            let aim = (Vec3::new(r(), r(), r()) * spread - o).normalize_or(Vec3::Z);
            let rays: Vec<Ray> = (0..count)
                .map(|_| {
                    let d = (aim + Vec3::new(r(), r(), r()) * cone * 0.3).normalize_or(aim);
                    Ray::new(o + Vec3::new(r(), r(), r()) * cone * 0.2, d)
                })
                .collect();
            let mut packed = [None; LANES];
            scene.closest_hits(&mut q, &rays, &mut packed);
            for (ray, hit) in rays.iter().zip(packed) {
                prop_assert_eq!(hit, scene.closest_hit_any(&mut q, ray));
            }
            let mut surfaces = [None; LANES];
            scene.intersect_packet(&mut q, &rays, &mut surfaces);
            for (ray, hit) in rays.iter().zip(surfaces) {
                prop_assert_eq!(hit, scene.intersect_with(&mut q, ray));
            }
            let rule = SelfShadow {
                object: 0,
                distance: if ruled { 3.0 } else { 0.0 },
                side: if r() < 0.0 { -1.0 } else { 1.0 },
                exempt: [u32::MAX; 2],
            };
            // Exempt objects (the sphere, object 1, and the quad, object 2, each with
            // odds of one half): none, the same for every lane, or each lane its own.
            let pick = |a: f32, b: f32| {
                [if a < 0.0 { 1 } else { u32::MAX }, if b < 0.0 { 2 } else { u32::MAX }]
            };
            let shared = pick(r(), r());
            let mode = r();
            let shadows: Vec<ShadowRay> = rays
                .iter()
                .map(|ray| {
                    let exempt = if mode < -0.3 {
                        [u32::MAX; 2]
                    } else if mode < 0.3 {
                        shared
                    } else {
                        pick(r(), r())
                    };
                    ShadowRay {
                        origin: ray.origin,
                        dir: ray.dir,
                        dist: (r() + 1.0) * 6.0,
                        rule: SelfShadow { exempt, ..rule },
                    }
                })
                .collect();
            let free = scene.unblocked_packet(&mut q, &shadows);
            prop_assert_eq!(free >> count, 0);
            prop_assert_eq!(shadow_mismatch(&scene, &mut q, &shadows, free), None);
        }
    }
}

proptest! {
    /// The interval test of a packet keeps every child box that some lane's own test
    /// meets, at every node of a BVH, for coherent and scattered packets, in their
    /// common octant or as mixed octants; the closest-hit readying
    /// (`Lanes::finish_bounds`) gives the same octant and bounds.
    #[test]
    fn interval_tests_keep_every_box_a_lane_meets(
        seed in 0u64..1_000_000, n in 1u32..120, cone in 0.0f32..1.0, count in 1usize..=8,
    ) {
        let (scene, _) = soup_with(seed, n, 2.0, false);
        if !scene.packets_for(2) {
            return Ok(());
        }
        let mut s = Sampler::new(seed, 5);
        let mut r = || s.next_f32() * 2.0 - 1.0;
        for _ in 0..8 {
            let o = Vec3::new(r(), r(), r()) * 6.0;
            let aim = (Vec3::new(r(), r(), r()) - o).normalize_or(Vec3::Z);
            let rays: Vec<(Vec3, Vec3, f32)> = (0..count)
                .map(|_| {
                    let d = (aim + Vec3::new(r(), r(), r()) * cone).normalize_or(aim);
                    (o + Vec3::new(r(), r(), r()) * cone, d, (r() + 1.5) * 8.0)
                })
                .collect();
            // SAFETY: `packets_for` checked the CPU's AVX2.
            let mut lanes = Lanes::of(count, |i| rays[i]);
            // SAFETY: `packets_for` checked the CPU's AVX2.
            let octant = unsafe { lanes.finish() };
            let oct = octant_inv4(rays[0].1.into());
            prop_assert_eq!(octant.code, oct);
            let common = rays.iter().all(|r| octant_inv4(r.1.into()) == oct);
            prop_assert_eq!(octant.common, common);
            // The closest-hit form: the same octant and, in one octant, the same
            // bounds from three divisions.
            let mut bounded = Lanes::of(count, |i| rays[i]);
            // SAFETY: as above.
            prop_assert_eq!(unsafe { bounded.finish_bounds() }, octant);
            if common {
                let (a, b) = (&bounded.bounds, &lanes.bounds);
                prop_assert_eq!((a.o_lo, a.o_hi), (b.o_lo, b.o_hi));
                prop_assert_eq!((a.inv_lo, a.inv_hi), (b.inv_lo, b.inv_hi));
            }
            // SAFETY: as above; aligned loads of the lanes' array.
            let tmax = unsafe {
                std::arch::x86_64::_mm256_load_ps(lanes.tmax.as_ptr())
            };
            for node in &scene.bvh.nodes {
                // SAFETY: as above.
                unsafe {
                    let all = occupied(node);
                    let lanes_met = children_lanes::<true, 0>(node, &lanes, oct, tmax, all);
                    let kept = std::arch::x86_64::_mm256_movemask_ps(
                        children_interval::<true>(node, &lanes.bounds, oct, tmax),
                    ) as u32;
                    prop_assert_eq!(lanes_met & !kept, 0, "mixed");
                    if common {
                        let met = children_lanes::<false, 0>(node, &lanes, oct, tmax, all);
                        prop_assert_eq!(met, lanes_met);
                        let kept = std::arch::x86_64::_mm256_movemask_ps(
                            children_interval::<false>(node, &lanes.bounds, oct, tmax),
                        ) as u32;
                        prop_assert_eq!(met & !kept, 0, "one octant");
                    }
                }
            }
        }
    }
}

/// A lane with a non-finite origin or direction would leave the packet's bounds
/// meaningless: such packets go ray by ray, and every other ray still finds its hit.
#[test]
fn non_finite_lanes_leave_the_other_rays_their_hits() {
    let (scene, _) = soup_with(11, 120, 1.0, false);
    let mut q = RayQuery::default();
    for bad in [
        Vec3::new(f32::NAN, 0.0, 0.0),
        Vec3::new(0.0, f32::INFINITY, 0.0),
        Vec3::new(0.0, 0.0, f32::NEG_INFINITY),
    ] {
        for (spoil_direction, lane) in [false, true]
            .into_iter()
            .flat_map(|s| (0..LANES).map(move |k| (s, k)))
        {
            let mut rays: Vec<Ray> = (0..LANES)
                .map(|k| {
                    let o = Vec3::new(0.05 * k as f32, 0.02 * k as f32, 6.0);
                    Ray::new(o, (Vec3::new(0.1, 0.0, 0.0) - o).normalize())
                })
                .collect();
            if spoil_direction {
                rays[lane].dir = bad;
            } else {
                rays[lane].origin = bad;
            }
            let mut packed = [None; LANES];
            scene.closest_hits(&mut q, &rays, &mut packed);
            let alone: Vec<_> = rays
                .iter()
                .map(|r| scene.closest_hit_any(&mut q, r))
                .collect();
            assert_eq!(packed.to_vec(), alone);
            assert!(
                alone.iter().filter(|h| h.is_some()).count() >= 4,
                "the soup is hit"
            );
            let shadows: Vec<ShadowRay> = rays
                .iter()
                .map(|r| ShadowRay {
                    origin: r.origin,
                    dir: r.dir,
                    dist: 12.0,
                    rule: SelfShadow::OFF,
                })
                .collect();
            let free = scene.unblocked_packet(&mut q, &shadows);
            assert_eq!(shadow_mismatch(&scene, &mut q, &shadows, free), None);
        }
    }
}

proptest! {
    /// Two packets traced together ([`Scene::closest_hits_in_pair`]: one walk when they
    /// share an octant) give every ray the closest hit it finds alone: a pixel's
    /// sixteen camera rays (one origin, a narrow cone), wider cones whose packets may
    /// differ in octant or mix octants, and a second packet of fewer rays or none.
    #[test]
    fn paired_packets_find_what_single_rays_find(
        seed in 0u64..1_000_000, n in 1u32..160, spread in 0.2f32..4.0,
        cone in 0.0f32..1.0, counts in (1usize..=8, 0usize..=8),
    ) {
        let (scene, _) = soup_with(seed, n, spread, false);
        let mut s = Sampler::new(seed, 5);
        let mut r = || s.next_f32() * 2.0 - 1.0;
        let mut q = RayQuery::default();
        for _ in 0..30 {
            let o = Vec3::new(r(), r(), r()) * 6.0;
            let aim = (Vec3::new(r(), r(), r()) * spread - o).normalize_or(Vec3::Z);
            let mut packet = |count: usize| -> Vec<Ray> {
                (0..count)
                    .map(|_| {
                        let d = aim + Vec3::new(r(), r(), r()) * cone * cone * 0.5;
                        Ray::new(o, d.normalize_or(aim))
                    })
                    .collect()
            };
            let rays = [packet(counts.0), packet(counts.1)];
            let mut lanes = [Lanes::of_rays(&rays[0]), Lanes::of_rays(&rays[1])];
            let [a, b] = &mut lanes;
            let hits = scene.closest_hits_in_pair(&mut q, [a, b], [counts.0, counts.1]);
            for j in 0..2 {
                for (i, ray) in rays[j].iter().enumerate() {
                    prop_assert_eq!(hits[j].get(i), scene.closest_hit_any(&mut q, ray));
                }
                for i in rays[j].len()..LANES {
                    prop_assert_eq!(hits[j].id[i], u32::MAX);
                }
            }
        }
    }
}

proptest! {
    /// Queued shadow batches traced together ([`Scene::unblocked_batches`]: runs of up
    /// to eight consecutive batches of one octant walk the BVH once) give every segment
    /// the answer it gets alone: sixteen segments from one origin towards a small
    /// square (an area light's samples), and those of up to four more origins close by
    /// (the next shading points: runs of two to ten batches, longer runs split), with
    /// and without the near-origin rule and an exempt object, mixed with batches of
    /// other origins, octants and lengths.
    #[test]
    fn paired_batches_give_the_answers_of_single_rays(
        seed in 0u64..1_000_000, n in 1u32..160, spread in 0.2f32..4.0,
        ruled in proptest::bool::ANY, count in 1usize..=40,
    ) {
        let (scene, _) = soup_with(seed, n, spread, ruled);
        let mut s = Sampler::new(seed, 11);
        let mut r = || s.next_f32() * 2.0 - 1.0;
        let mut q = RayQuery::default();
        let mut queue = ShadowQueue::default();
        let mut rays = Vec::new();
        for _ in 0..count {
            let origin = Vec3::new(r(), r(), r()) * spread;
            let light = Vec3::new(r(), r(), r()) * 6.0;
            let rule = SelfShadow {
                object: 0,
                distance: if ruled { 3.0 } else { 0.0 },
                side: if r() < 0.0 { -1.0 } else { 1.0 },
                exempt: [if r() < 0.0 { 1 } else { u32::MAX }, u32::MAX],
            };
            // Sixteen samples of a square around `light` from each of one to five
            // nearby origins, or a few scattered rays.
            let points = 1 + ((r() + 1.0) * 2.5) as usize;
            let area = r() < 0.5;
            let k = if area { 16 * points } else { 1 + ((r() + 1.0) * 4.0) as usize };
            let mut from = origin;
            for i in 0..k {
                if area && i > 0 && i % 16 == 0 {
                    from = origin + Vec3::new(r(), r(), r()) * 0.05;
                }
                let target = light + Vec3::new(r(), 0.0, r()) * if area { 0.3 } else { 6.0 };
                let to = target - from;
                let ray = ShadowRay {
                    origin: from,
                    dir: to.normalize_or(Vec3::Y),
                    dist: to.length(),
                    rule,
                };
                queue.push(ray);
                rays.push(ray);
            }
        }
        let mut answers = vec![0u32; rays.len().div_ceil(LANES)];
        scene.unblocked_batches(&mut q, queue.batches_mut(), |b, free| answers[b] = free);
        for (b, chunk) in rays.chunks(LANES).enumerate() {
            prop_assert_eq!(answers[b] >> chunk.len(), 0);
            prop_assert_eq!(shadow_mismatch(&scene, &mut q, chunk, answers[b]), None, "batch {}", b);
        }
    }
}

proptest! {
    /// Eight segments queued in lanes at once ([`ShadowQueue::push_lanes_each`], and
    /// [`ShadowQueue::push_lanes`] with one origin and rule) make the batch that eight
    /// pushes one by one make: the same lanes, rules, common exempt objects and
    /// `ruled` flag, whichever rules and exemptions the lanes have; partial passes go
    /// one by one.
    #[test]
    fn segments_in_lanes_make_the_batch_of_single_pushes(
        picks in proptest::array::uniform8((0u32..3, 0u32..3, proptest::bool::ANY)),
        keep in 0u32..256, seed in 0u64..1000,
    ) {
        let mut s = Sampler::new(seed, 1);
        let mut r = || s.next_f32() * 2.0 - 1.0;
        let object = |k: u32| if k == 0 { u32::MAX } else { k };
        let rules: [SelfShadow; LANES] = picks.map(|(a, b, near)| SelfShadow {
            object: 0,
            distance: if near { 0.5 } else { 0.0 },
            side: 1.0,
            exempt: [object(a), object(b)],
        });
        let mut origins = [[0.0f32; LANES]; 3];
        let mut dir = [[0.0f32; LANES]; 3];
        let mut dist = [0.0f32; LANES];
        for i in 0..LANES {
            let d = Vec3::new(r(), r(), r() + 3.0).normalize();
            for a in 0..3 {
                (origins[a][i], dir[a][i]) = (r(), d[a]);
            }
            dist[i] = 1.0 + r().abs();
        }
        let ray = |i: usize, origin: Vec3, rule: SelfShadow| ShadowRay {
            origin,
            dir: Vec3::new(dir[0][i], dir[1][i], dir[2][i]),
            dist: dist[i],
            rule,
        };
        let lane_origin = |i: usize| Vec3::new(origins[0][i], origins[1][i], origins[2][i]);
        let same = |a: &mut ShadowQueue, b: &mut ShadowQueue| {
            prop_assert_eq!(a.len, b.len);
            for (x, y) in a.batches_mut().iter().zip(b.batches_mut().iter()) {
                prop_assert_eq!((x.len, x.ruled, x.exempt), (y.len, y.ruled, y.exempt));
                for i in 0..x.len {
                    prop_assert_eq!(x.rule(i), y.rule(i));
                }
                prop_assert_eq!(&x.dist[..x.len], &y.dist[..y.len]);
                for i in 0..x.len {
                    prop_assert_eq!(x.lanes.ray_of(i), y.lanes.ray_of(i));
                }
            }
            Ok(())
        };
        for keep in [0xff, keep] {
            let (mut each, mut one_by_one) = (ShadowQueue::default(), ShadowQueue::default());
            each.push_lanes_each(&origins, &rules, &dir, &dist, keep);
            for_lanes(keep, |i| one_by_one.push(ray(i, lane_origin(i), rules[i])));
            same(&mut each, &mut one_by_one)?;
            let (mut shared, mut one_by_one) = (ShadowQueue::default(), ShadowQueue::default());
            shared.push_lanes(lane_origin(0), rules[0], &dir, &dist, keep);
            for_lanes(keep, |i| one_by_one.push(ray(i, lane_origin(0), rules[0])));
            same(&mut shared, &mut one_by_one)?;
        }
    }
}

#[test]
fn empty_packets_and_empty_scenes() {
    let (scene, _) = soup_with(1, 4, 1.0, false);
    let mut q = RayQuery::default();
    scene.closest_hits(&mut q, &[], &mut []);
    assert_eq!(scene.unblocked_packet(&mut q, &[]), 0);
    let cam = crate::Camera::look_at(Vec3::Z, Vec3::ZERO, Vec3::Y, 40.0, 4, 4).unwrap();
    let empty = crate::SceneBuilder::new(cam).build().unwrap();
    let rays = [Ray::new(Vec3::Z, -Vec3::Z); 8];
    let mut out = [None; LANES];
    empty.intersect_packet(&mut q, &rays, &mut out);
    assert!(out.iter().all(Option::is_none));
    let shadow = ShadowRay {
        origin: Vec3::Z,
        dir: -Vec3::Z,
        dist: 2.0,
        rule: SelfShadow::OFF,
    };
    assert_eq!(empty.unblocked_packet(&mut q, &[shadow; 8]), 0xff);
}
