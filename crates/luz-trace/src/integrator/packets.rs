//! Camera rays in packets: their closest hits found together, their shading points lit
//! in lanes, and their shadow rays queued and traced in batches.

use super::*;

/// Up to sixteen camera rays as the camera hands them over: from `origin` along the unit
/// directions of lanes `0..n` of `dirs[0]` and then of `dirs[1]` (eight in the first;
/// [`crate::Camera::directions`]).
#[derive(Debug, Clone, Copy)]
pub(crate) struct CameraRays<'a> {
    /// The camera's position.
    pub(crate) origin: Vec3,
    /// The two packets' directions, one array per axis.
    pub(crate) dirs: &'a [[[f32; LANES]; 3]; 2],
    /// Rays in use (at most sixteen).
    pub(crate) n: usize,
}

/// [`radiance_packet`] of camera rays `rays`: from `origin` along the unit directions of
/// lanes `0..n` of `dirs[0]` and then of `dirs[1]` (`n ≤ 16`, eight in the first;
/// [`crate::Camera::directions`]), without making [`Ray`]s first. The two packets are shaded
/// one after the other, as [`radiance_packet`] would shade them, but their closest hits
/// are found in one walk of the BVH when they share an octant
/// ([`Scene::closest_hits_in_pair`]: a pixel's sixteen samples meet nearly the same boxes).
///
/// # Panics
/// If `n` is above sixteen, there are fewer owners or places in `out`, or an owner is past
/// the end of `samplers`.
pub(crate) fn radiance_from<R: Radiance>(
    scene: &Scene,
    rays: &CameraRays,
    samplers: &mut [Sampler],
    owner: &[usize],
    ctx: &mut Context,
    out: &mut [R],
) {
    let CameraRays { origin, dirs, n } = *rays;
    assert!(
        n <= 2 * LANES && out.len() >= n && owner.len() >= n,
        "at most sixteen rays, an owner and a place for each"
    );
    let (na, nb) = (n.min(LANES), n.saturating_sub(LANES));
    let mut a = Lanes::from_origin(origin, &dirs[0], na);
    if nb == 0 || scene.has_filters() {
        radiance_lanes(scene, a, na, samplers, owner, ctx, out);
        if nb > 0 {
            let b = Lanes::from_origin(origin, &dirs[1], nb);
            let (owner, out) = (&owner[LANES..], &mut out[LANES..]);
            radiance_lanes(scene, b, nb, samplers, owner, ctx, out);
        }
        return;
    }
    let mut b = Lanes::from_origin(origin, &dirs[1], nb);
    let [ha, hb] = scene.closest_hits_in_pair(&mut ctx.query, [&mut a, &mut b], [na, nb]);
    shade_packets(
        scene,
        [(&a, &ha, na), (&b, &hb, nb)],
        samplers,
        owner,
        ctx,
        out,
    );
}

/// [`radiance_packet`] of the rays in lanes `0..n` of `lanes` (not yet ready).
#[inline(always)]
pub(super) fn radiance_lanes<R: Radiance>(
    scene: &Scene,
    mut lanes: Lanes,
    n: usize,
    samplers: &mut [Sampler],
    owner: &[usize],
    ctx: &mut Context,
    out: &mut [R],
) {
    if scene.has_filters() {
        for (i, o) in out.iter_mut().enumerate().take(n) {
            *o = radiance(scene, &lanes.ray_of(i), &mut samplers[owner[i]], ctx);
        }
        return;
    }
    let hits = scene.closest_hits_in_lanes(&mut ctx.query, &mut lanes, n);
    let none = (&lanes, &hits, 0);
    shade_packets(scene, [(&lanes, &hits, n), none], samplers, owner, ctx, out);
}

/// The shading of [`radiance_packet`] for one or two packets of rays (`packets[j]`: the
/// lanes, their closest hits and the rays in use, none for a second packet that is not
/// there), the second's owners and radiance from index 8 of `owner` and `out`: each packet
/// shaded as alone ([`shade_lanes`]), then the shadow rays of both traced together (a point
/// light's two batches walk the BVH as a pair, [`Scene::unblocked_batches`]).
///
/// Always inlined, into its two callers ([`radiance_from`] and [`radiance_packet`]); the
/// light loops it reaches that are not shared by every packet stay out of line
/// ([`area_lights_deferred`], [`point_lights_deferred`]).
#[inline(always)]
pub(super) fn shade_packets<R: Radiance>(
    scene: &Scene,
    packets: [(&Lanes, &PacketHits, usize); 2],
    samplers: &mut [Sampler],
    owner: &[usize],
    ctx: &mut Context,
    out: &mut [R],
) {
    ctx.start_packet();
    let [(la, ha, na), (lb, hb, nb)] = packets;
    let mut lit = [
        shade_lanes(scene, (la, ha, na), samplers, owner, ctx, out, 0),
        0,
    ];
    if nb > 0 {
        let (owner, out) = (&owner[LANES..], &mut out[LANES..]);
        lit[1] = shade_lanes(scene, (lb, hb, nb), samplers, owner, ctx, out, LANES);
    }
    ctx.flush_pending(scene);
    for (j, &(lanes, _, _)) in packets.iter().enumerate() {
        for_lanes(lit[j], |i| {
            let dir = Vec3::new(lanes.d[0][i], lanes.d[1][i], lanes.d[2][i]);
            out[j * LANES + i] = R::unpolarized(ctx.direct[j * LANES + i], -dir)
        });
    }
}

/// The shading of [`radiance_packet`] for the rays in lanes `0..n` of `lanes` (in a scene
/// without filters), whose closest hits are `hits` (`packet` is `(lanes, hits, n)`): the radiance of the lanes that need no
/// shadow rays goes to `out`, and the others' shadow rays are queued, their gains going to
/// camera rays `first + i` of [`Context::direct`]. Returns those lanes (bit `i`: lane `i`),
/// whose radiance [`shade_packets`] writes once the queue is flushed.
#[inline(always)]
pub(super) fn shade_lanes<R: Radiance>(
    scene: &Scene,
    packet: (&Lanes, &PacketHits, usize),
    samplers: &mut [Sampler],
    owner: &[usize],
    ctx: &mut Context,
    out: &mut [R],
    first: usize,
) -> u32 {
    let (lanes, hits, n) = packet;
    ctx.rays += n as u64;
    // Point lights draw no random numbers: those of the shading points with a constant
    // BRDF are taken after the loop, light by light for all of them in lanes, as the last
    // samples of each camera ray, where the single-ray path takes them too.
    let lanes_for_points =
        scene.settings.integrator == IntegratorKind::Whitted && !scene.point_lights.is_empty();
    // Reused from packet to packet (a fresh one costs a fill and a copy per packet): lanes
    // not in use keep finite values of earlier packets, which no result reads.
    let mut lit = ctx
        .lit
        .take()
        .unwrap_or_else(|| Box::new(LitLanes::empty()));
    lit.used = 0;
    let mut deferred = 0u32;
    let mut surfaces = ctx.hits.take().unwrap_or_default();
    scene.surfaces_of(lanes, hits, &mut surfaces);
    let records = &surfaces.records;
    let (normals, origins) = facing_lanes(records, &lanes.d);
    // The viewer's direction, the shading normal and the shadow origin of lane `i`, for
    // the lanes that take their light samples one by one.
    let frame = |i: usize| {
        let wo = -Vec3::new(lanes.d[0][i], lanes.d[1][i], lanes.d[2][i]);
        (wo, normals.get(i), origins.get(i))
    };
    // By index: a zipped, enumerated iterator keeps more state alive across the loop's
    // large body (4 % more instructions on the bunny scene).
    for i in 0..n {
        if hits.id[i] == u32::MAX {
            out[i] = R::unpolarized(scene.settings.background, frame(i).0);
            continue;
        }
        let m = &scene.materials()[records.material[i] as usize];
        if !m.is_lit_directly() {
            let (sampler, hit) = (&mut samplers[owner[i]], scene.record_of(records, i));
            out[i] = shade(scene, &lanes.ray_of(i), Some(hit), 0, sampler, ctx);
            continue;
        }
        if scene.settings.integrator == IntegratorKind::Whitted {
            // The BRDF's product is built only for area lights (without them, building it
            // cost a stall per sample on writing and reading back the normal).
            if !scene.area_lights.is_empty() {
                let ((wo, n, p), hit) = (frame(i), scene.record_of(records, i));
                let at = ShadingPoint {
                    scene,
                    m,
                    hit: &hit,
                    p,
                    n,
                    wo,
                };
                area_lights_deferred::<R>(&at, &mut samplers[owner[i]], first + i, ctx);
            }
            if let (Some(brdf), true) = (m.constant_brdf(), lanes_for_points) {
                lit.set(i, brdf);
                deferred |= 1 << i;
                continue;
            }
        }
        if !scene.point_lights.is_empty() {
            let ((wo, n, p), hit) = (frame(i), scene.record_of(records, i));
            let at = ShadingPoint {
                scene,
                m,
                hit: &hit,
                p,
                n,
                wo,
            };
            point_lights_deferred::<R>(&at, first + i, ctx);
        }
        deferred |= 1 << i;
    }
    if lit.used != 0 {
        (lit.point, lit.origin) = (records.point.axes(), origins.axes());
        (lit.normal, lit.rules) = (normals.axes(), records.rules);
        for l in &scene.point_lights {
            point_light_lanes(scene, l, &lit, first as u32, ctx);
        }
    }
    ctx.lit = Some(lit);
    ctx.hits = Some(surfaces);
    deferred
}

/// The area lights' samples of a shading point of camera ray `target` under whitted, drawn
/// from `sampler` into the queue ([`Deferred`]). Out of line, so that the sample loops
/// are compiled once, whichever of [`shade_packets`]'s calls reaches them.
#[inline(never)]
pub(super) fn area_lights_deferred<R: Radiance>(
    at: &ShadingPoint,
    sampler: &mut Sampler,
    target: usize,
    ctx: &mut Context,
) {
    let ShadingPoint {
        scene,
        m,
        hit,
        p,
        n: ns,
        wo,
    } = *at;
    let f = BrdfCos::new(m, hit, ns, wo);
    let mut sink = Deferred {
        target: target as u32,
    };
    whitted_area_lights::<R, _>(scene, &f, hit, p, sampler, ctx, &mut sink);
}

/// The point lights' samples of a shading point of camera ray `target` that
/// [`point_light_lanes`] does not take, one by one into the queue ([`Deferred`]): all of
/// them under the local integrator, those of BRDFs that are not constant under whitted.
/// Out of line, which keeps the packet loop of the common case small.
#[inline(never)]
pub(super) fn point_lights_deferred<R: Radiance>(
    at: &ShadingPoint,
    target: usize,
    ctx: &mut Context,
) {
    let mut sink = Deferred {
        target: target as u32,
    };
    let ShadingPoint {
        scene,
        m,
        hit,
        p,
        n: ns,
        wo,
    } = *at;
    match scene.settings.integrator {
        IntegratorKind::Local => local_direct::<R, _>(at, ctx, &mut sink),
        IntegratorKind::Whitted => {
            let f = BrdfCos::new(m, hit, ns, wo);
            whitted_point_lights::<R, _>(scene, &f, hit, p, ctx, &mut sink)
        }
    }
}

/// The shading points of a packet with a constant BRDF under the whitted integrator, in
/// lanes (structure of arrays) for their point lights ([`point_light_lanes`]).
#[derive(Debug)]
pub(super) struct LitLanes {
    /// Hit points.
    pub(super) point: [[f32; LANES]; 3],
    /// Shadow origins.
    pub(super) origin: [[f32; LANES]; 3],
    /// Shading normals on the viewer's side.
    pub(super) normal: [[f32; LANES]; 3],
    /// The constant BRDFs ([`Material::constant_brdf`]).
    pub(super) brdf: [[f32; LANES]; 3],
    /// Near-origin rules.
    pub(super) rules: [SelfShadow; LANES],
    /// Lanes in use (bit `i`: lane `i`).
    pub(super) used: u32,
}

impl LitLanes {
    /// No lanes.
    #[inline(always)]
    pub(super) fn empty() -> LitLanes {
        LitLanes {
            point: [[0.0; LANES]; 3],
            origin: [[0.0; LANES]; 3],
            normal: [[0.0; LANES]; 3],
            brdf: [[0.0; LANES]; 3],
            rules: [SelfShadow::OFF; LANES],
            used: 0,
        }
    }

    /// Lane `i` in use, with constant BRDF `brdf`. Its point, shadow origin, shading
    /// normal and rule are set for all lanes at once, from the packet's records
    /// ([`facing_lanes`]).
    #[inline(always)]
    pub(super) fn set(&mut self, i: usize, brdf: Vec3) {
        (self.brdf[0][i], self.brdf[1][i], self.brdf[2][i]) = (brdf.x, brdf.y, brdf.z);
        self.used |= 1 << i;
    }
}

/// Point light `l` seen from the shading points of `lit`, in lanes: their shadow rays are
/// queued and their gains wait with them, as [`whitted_point_lights`] queues them point
/// by point, with the same arithmetic (sums in [`Vec3::dot`]'s order, no fused
/// operations), so the same bits. Lanes not in use are computed too, and dropped.
#[inline(always)]
pub(super) fn point_light_lanes(
    scene: &Scene,
    l: &crate::light::PointLight,
    lit: &LitLanes,
    first: u32,
    ctx: &mut Context,
) {
    let mut wi = [[0.0f32; LANES]; 3];
    let mut dist = [0.0f32; LANES];
    let mut gains = [Gain {
        value: Vec3::ZERO,
        target: 0,
    }; LANES];
    let mut keep = lit.used;
    let (q, nv, f) = (&lit.point, &lit.normal, &lit.brdf);
    for i in 0..LANES {
        let to = [
            l.position.x - q[0][i],
            l.position.y - q[1][i],
            l.position.z - q[2][i],
        ];
        let d2 = to[0] * to[0] + to[1] * to[1] + to[2] * to[2];
        let d = d2.sqrt();
        let w = [to[0] / d, to[1] / d, to[2] / d];
        let c = nv[0][i] * w[0] + nv[1][i] * w[1] + nv[2][i] * w[2];
        let cos = c.max(0.0);
        let fr = Vec3::new(f[0][i] * cos, f[1][i] * cos, f[2][i] * cos);
        if c <= 0.0 || fr == Vec3::ZERO {
            keep &= !(1 << i);
        }
        (wi[0][i], wi[1][i], wi[2][i], dist[i]) = (w[0], w[1], w[2], d);
        gains[i] = Gain {
            value: (l.intensity / d2) * fr,
            target: first + i as u32,
        };
    }
    ctx.make_room(scene, keep.count_ones() as usize);
    ctx.pending_rays
        .push_lanes_each(&lit.origin, &lit.rules, &wi, &dist, keep);
    if keep == 0xff {
        ctx.pending.extend_from_slice(&gains);
    } else {
        for_lanes(keep, |i| ctx.pending.push(gains[i]));
    }
}
