//! The integrators: `local` (the thesis's Phong model, theory §4) and `whitted` (recursive
//! reflection and refraction, shadow rays, Monte Carlo area lights, theory §8), generic over
//! the [`Radiance`] type.
//!
//! Conventions: `wo` points from the surface to the viewer, `wi` to the light; a radiance
//! value's direction is the direction the light travels.

use crate::light::{AreaLight, SampleLanes, rotate_about};
use crate::material::{Material, PatternPoint, wire_grid_split};
use crate::radiance::{Radiance, Specular};
use crate::ray::{Ray, perpendicular, reflect, refract};
use crate::sampler::Sampler;
use crate::scene::{
    FILTER_DEPTH, FilterHit, HitLanes, IntegratorKind, Interaction, LANES, Lanes, MAX_DEPTH,
    PacketHits, RayQuery, RecordLanes, Scene, SelfShadow, ShadowQueue, ShadowRay, V8, for_lanes,
};
use glam::Vec3;
use num_complex::Complex64;

/// Per-thread scratch space and counters.
#[derive(Debug, Default)]
pub struct Context {
    /// Rays traced (camera, secondary and shadow; one BVH traversal each).
    pub rays: u64,
    /// Reused BVH traversal state.
    pub query: RayQuery,
    /// Filters on the current shadow ray.
    shadow_filters: Vec<FilterHit>,
    /// Filters crossed by the camera/secondary rays of the current path, a stack with
    /// one segment per recursion level.
    path_filters: Vec<FilterHit>,
    /// Shadow rays of a packet's hits waiting to be traced ([`Deferred`]).
    pending_rays: ShadowQueue,
    /// Per waiting shadow ray: what it adds to the direct light of its camera ray when
    /// unblocked.
    pending: Vec<Gain>,
    /// The direct light of each camera ray of the current packet (or two, the second's
    /// from index 8), summed so far.
    direct: [Vec3; 2 * LANES],
    /// The current packet's shading points whose point lights are taken in lanes.
    lit: Option<Box<LitLanes>>,
    /// The current packet's hit records.
    hits: Option<Box<HitLanes>>,
    /// The lowest stack address a recursion level reached (tests measure the stack one
    /// bounce takes with it).
    #[cfg(test)]
    stack_low: usize,
}

/// What a waiting shadow ray adds, when unblocked, to the direct light of camera ray
/// `target` of the packet (laid out as four 32-bit words, for [`constant_gains_avx2`]).
#[derive(Debug, Clone, Copy)]
#[repr(C)]
struct Gain {
    value: Vec3,
    target: u32,
}

/// A [`Gain`] is four 32-bit words with the alignment of one (for
/// [`constant_gains_avx2`]'s stores).
const _GAIN_WORDS: () = assert!(
    std::mem::size_of::<Gain>() == 16
        && std::mem::align_of::<Gain>() == 4
        && std::mem::offset_of!(Gain, target) == 12
);

/// Shadow rays waiting for packets at most: more are traced first, so the memory a
/// packet's light samples need does not grow with the number of lights or samples.
const MAX_PENDING: usize = 1024;

impl Context {
    /// Readies the queue and the direct-light sums for the shading of one or two packets
    /// ([`shade_packets`]).
    #[inline(always)]
    fn start_packet(&mut self) {
        self.pending.clear();
        self.pending_rays.clear();
        self.direct = [Vec3::ZERO; 2 * LANES];
    }

    /// Traces the waiting shadow rays first if `k` more would pass [`MAX_PENDING`].
    #[inline(always)]
    fn make_room(&mut self, scene: &Scene, k: usize) {
        if self.pending.len() + k > MAX_PENDING {
            self.flush_pending(scene);
        }
    }

    /// Traces the waiting shadow rays in packets of eight and adds the light of the
    /// unblocked ones to their camera rays' direct light, in the order they were queued.
    fn flush_pending(&mut self, scene: &Scene) {
        self.rays += self.pending.len() as u64;
        let (pending, direct) = (&self.pending, &mut self.direct);
        let batches = self.pending_rays.batches_mut();
        scene.unblocked_batches(&mut self.query, batches, |b, free| {
            let gains = &pending[b * LANES..((b + 1) * LANES).min(pending.len())];
            let free = free & ((1u32 << gains.len()) - 1);
            if let Ok(full) = <&[Gain; LANES]>::try_from(gains) {
                add_gains(full, free, direct);
                return;
            }
            let Some(target) = gains.first().map(|g| g.target) else {
                return;
            };
            if gains.iter().all(|g| g.target == target) {
                // One camera ray's samples (a pass of an area light): summed in a
                // register, in the same order.
                let mut sum = direct[target as usize];
                for_lanes(free, |k| sum += gains[k].value);
                direct[target as usize] = sum;
            } else {
                for_lanes(free, |k| direct[gains[k].target as usize] += gains[k].value);
            }
        });
        self.pending_rays.clear();
        self.pending.clear();
    }
}

/// Adds the gains of a full batch's unblocked segments (bit `k` of `free` for `gains[k]`) to
/// their camera rays' direct light, in lane order, as one `+=` per set bit would, but
/// without a branch on the bits (whose pattern the branch predictor cannot learn): each
/// sum is taken and kept where the bit is set. A batch whose gains all go to one camera
/// ray (a pass of an area light) is summed in a register.
#[inline(always)]
fn add_gains(gains: &[Gain; LANES], free: u32, direct: &mut [Vec3; 2 * LANES]) {
    let keep = |k: usize| glam::BVec3::splat(free >> k & 1 == 1);
    let target = gains[0].target;
    if gains
        .iter()
        .fold(true, |same, g| same & (g.target == target))
    {
        let mut sum = direct[target as usize];
        for (k, g) in gains.iter().enumerate() {
            sum = Vec3::select(keep(k), sum + g.value, sum);
        }
        direct[target as usize] = sum;
    } else {
        for (k, g) in gains.iter().enumerate() {
            let d = &mut direct[g.target as usize];
            *d = Vec3::select(keep(k), *d + g.value, *d);
        }
    }
}

/// Where the direct-lighting loops ([`local_direct`], [`whitted_direct`]) send each light
/// sample: traced at once ([`Immediate`]) or collected for packets ([`Deferred`]).
trait LightSink {
    /// A light sample of a shading point: `weight` (BRDF × cosine, over the sample count)
    /// times the intensity of the light's `value`, if the shadow segment from `p` along
    /// `wi` over `dist` is unblocked (with `occlusion` false only filters are looked for).
    #[allow(clippy::too_many_arguments)]
    fn add<R: Radiance>(
        &mut self,
        scene: &Scene,
        rule: SelfShadow,
        p: Vec3,
        wi: Vec3,
        dist: f32,
        occlusion: bool,
        value: impl FnOnce() -> R,
        weight: Vec3,
        ctx: &mut Context,
    );

    /// The samples of a pass of area light `a` ([`AreaLight::for_each_pass`]) seen from a
    /// shading point with shadow origin `p` and near-origin rule `rule`: each kept sample
    /// that the shading normal faces and whose BRDF × cosine is not zero goes to
    /// [`LightSink::add`] with that weight over `samples`, in lane order.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn add_pass<R: Radiance>(
        &mut self,
        scene: &Scene,
        a: &AreaLight,
        rule: SelfShadow,
        p: Vec3,
        pass: &SampleLanes,
        brdf: &BrdfCos,
        samples: u32,
        ctx: &mut Context,
    ) {
        let per_sample = 1.0 / samples as f32;
        for_lanes(pass.kept, |i| {
            let ls = pass.get(i, a.radiance);
            if brdf.n.dot(ls.wi) <= 0.0 {
                return;
            }
            let fr = brdf.eval(ls.wi, ls.distance);
            if fr == Vec3::ZERO {
                return;
            }
            let value = || match &a.polarization {
                Some(pol) if R::POLARIZED => R::linear(ls.weight, -ls.wi, pol.field_axis(-ls.wi)),
                _ => R::unpolarized(ls.weight, -ls.wi),
            };
            self.add(
                scene,
                rule,
                p,
                ls.wi,
                ls.distance,
                true,
                value,
                fr * per_sample,
                ctx,
            );
        });
    }
}

/// Light samples traced one by one as they come, their sum.
struct Immediate(Vec3);

impl LightSink for Immediate {
    #[inline]
    fn add<R: Radiance>(
        &mut self,
        scene: &Scene,
        rule: SelfShadow,
        p: Vec3,
        wi: Vec3,
        dist: f32,
        occlusion: bool,
        value: impl FnOnce() -> R,
        weight: Vec3,
        ctx: &mut Context,
    ) {
        if let Some(e) = shadow(scene, rule, p, wi, dist, occlusion, value, ctx) {
            self.0 += e * weight;
        }
    }
}

/// Light samples of camera ray `target` in a scene without filters: shadow rays wait in
/// [`Context::pending_rays`] for the packet tracer (at most [`MAX_PENDING`]), and the light
/// of the unblocked ones, like that of samples without shadow rays, is summed in
/// [`Context::direct`]. Without filters a sample brings its light's intensity, whatever
/// its polarization.
struct Deferred {
    target: u32,
}

impl LightSink for Deferred {
    #[inline]
    fn add<R: Radiance>(
        &mut self,
        scene: &Scene,
        rule: SelfShadow,
        p: Vec3,
        wi: Vec3,
        dist: f32,
        occlusion: bool,
        value: impl FnOnce() -> R,
        weight: Vec3,
        ctx: &mut Context,
    ) {
        let value = value().intensity() * weight;
        if occlusion {
            ctx.make_room(scene, 1);
            ctx.pending_rays.push(ShadowRay {
                origin: p,
                dir: wi,
                dist,
                rule,
            });
            ctx.pending.push(Gain {
                value,
                target: self.target,
            });
        } else {
            ctx.direct[self.target as usize] += value;
        }
    }

    /// [`LightSink::add`] for the pass's samples, computed in lanes, with their shadow
    /// rays written to the queue together ([`ShadowQueue::push_lanes`]): the same rays
    /// and values as one by one, in the same order.
    #[inline(always)]
    fn add_pass<R: Radiance>(
        &mut self,
        scene: &Scene,
        a: &AreaLight,
        rule: SelfShadow,
        p: Vec3,
        pass: &SampleLanes,
        brdf: &BrdfCos,
        samples: u32,
        ctx: &mut Context,
    ) {
        let per_sample = 1.0 / samples as f32;
        let mut gains = [Gain {
            value: Vec3::ZERO,
            target: self.target,
        }; LANES];
        let keep = match brdf.constant {
            Some(f) => {
                pass.kept
                    & !constant_gains(
                        brdf.n,
                        f,
                        pass,
                        a.radiance,
                        per_sample,
                        self.target,
                        &mut gains,
                    )
            }
            None => {
                let mut keep = pass.kept;
                for_lanes(pass.kept, |i| {
                    let wi = pass.dir(i);
                    let fr = if brdf.n.dot(wi) <= 0.0 {
                        Vec3::ZERO
                    } else {
                        brdf.eval(wi, pass.distance[i])
                    };
                    if fr == Vec3::ZERO {
                        keep &= !(1 << i);
                    }
                    gains[i].value = a.radiance * pass.scale[i] * (fr * per_sample);
                });
                keep
            }
        };
        ctx.make_room(scene, keep.count_ones() as usize);
        ctx.pending_rays
            .push_lanes(p, rule, &pass.wi, &pass.distance, keep);
        if keep == 0xff {
            ctx.pending.extend_from_slice(&gains);
        } else {
            for_lanes(keep, |i| ctx.pending.push(gains[i]));
        }
    }
}

/// `value` after the filters `filters` (ordered nearest to the receiver first), for light
/// propagating along `prop`: the light meets the farthest filter first.
#[inline]
fn apply_filters<R: Radiance>(filters: &[FilterHit], prop: Vec3, value: R) -> R {
    let mut v = value;
    for f in filters.iter().rev() {
        let axis = if R::POLARIZED {
            f.filter.axis_across(prop)
        } else {
            Vec3::ZERO
        };
        v = match &f.filter.element {
            None => v.polarizer(axis, f.filter.mask, f.filter.transmittance),
            Some(m) => v.element(axis, m),
        };
    }
    v
}

/// Offset of secondary ray origins along the normal, relative to the point's magnitude.
fn offset(p: Vec3, n: Vec3) -> Vec3 {
    p + n * (1e-4 * p.abs().max_element().max(1.0))
}

/// Radiance arriving at the origin of `ray` from its direction (travelling along
/// `-ray.dir`), with the scene's integrator.
pub fn radiance<R: Radiance>(
    scene: &Scene,
    ray: &Ray,
    sampler: &mut Sampler,
    ctx: &mut Context,
) -> R {
    li(scene, ray, 0, sampler, ctx)
}

/// Radiance arriving at the origins of up to eight rays (`out[i]` for `rays[i]`), as
/// [`radiance`] gives it for each, ray `i` drawing its random numbers from
/// `samplers[owner[i]]`: in scenes without filters the rays are traced as one packet, and
/// the shadow rays of the hits lit directly (matte, plastic and diffraction surfaces) are
/// collected and traced in packets of eight too (theory §8 timings); the point lights of
/// matte points are evaluated for all rays at once, in lanes. Random numbers
/// are drawn in ray order, so the result does not depend on whether the CPU runs packets.
///
/// # Panics
/// If there are more than eight rays, fewer owners or places in `out` than rays, or an
/// owner past the end of `samplers`.
pub fn radiance_packet<R: Radiance>(
    scene: &Scene,
    rays: &[Ray],
    samplers: &mut [Sampler],
    owner: &[usize],
    ctx: &mut Context,
    out: &mut [R],
) {
    let n = rays.len();
    assert!(
        n <= LANES && out.len() >= n && owner.len() >= n,
        "at most eight rays, an owner and a place for each"
    );
    radiance_lanes(scene, Lanes::of_rays(rays), n, samplers, owner, ctx, out);
}

/// [`radiance_packet`] of camera rays: from `origin` along the unit directions of lanes
/// `0..n` of `dirs[0]` and then of `dirs[1]` (`n ≤ 16`, eight in the first;
/// [`crate::Camera::directions`]), without making [`Ray`]s first. The two packets are shaded
/// one after the other, as [`radiance_packet`] would shade them, but their closest hits
/// are found in one walk of the BVH when they share an octant
/// ([`Scene::closest_hits_in_pair`]: a pixel's sixteen samples meet nearly the same boxes).
///
/// # Panics
/// If `n` is above sixteen, there are fewer owners or places in `out`, or an owner is past
/// the end of `samplers`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn radiance_from<R: Radiance>(
    scene: &Scene,
    origin: Vec3,
    dirs: &[[[f32; LANES]; 3]; 2],
    n: usize,
    samplers: &mut [Sampler],
    owner: &[usize],
    ctx: &mut Context,
    out: &mut [R],
) {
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
fn radiance_lanes<R: Radiance>(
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
fn shade_packets<R: Radiance>(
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
        shade_lanes(scene, la, ha, na, samplers, owner, ctx, out, 0),
        0,
    ];
    if nb > 0 {
        let (owner, out) = (&owner[LANES..], &mut out[LANES..]);
        lit[1] = shade_lanes(scene, lb, hb, nb, samplers, owner, ctx, out, LANES);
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
/// without filters), whose closest hits are `hits`: the radiance of the lanes that need no
/// shadow rays goes to `out`, and the others' shadow rays are queued, their gains going to
/// camera rays `first + i` of [`Context::direct`]. Returns those lanes (bit `i`: lane `i`),
/// whose radiance [`shade_packets`] writes once the queue is flushed.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn shade_lanes<R: Radiance>(
    scene: &Scene,
    lanes: &Lanes,
    hits: &PacketHits,
    n: usize,
    samplers: &mut [Sampler],
    owner: &[usize],
    ctx: &mut Context,
    out: &mut [R],
    first: usize,
) -> u32 {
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
                let ((wo, ns, p), hit) = (frame(i), scene.record_of(records, i));
                let sampler = &mut samplers[owner[i]];
                area_lights_deferred::<R>(scene, m, &hit, p, ns, wo, sampler, first + i, ctx);
            }
            if let (Some(brdf), true) = (m.constant_brdf(), lanes_for_points) {
                lit.set(i, brdf);
                deferred |= 1 << i;
                continue;
            }
        }
        if !scene.point_lights.is_empty() {
            let ((wo, ns, p), hit) = (frame(i), scene.record_of(records, i));
            point_lights_deferred::<R>(scene, m, &hit, p, ns, wo, first + i, ctx);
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
#[allow(clippy::too_many_arguments)]
#[inline(never)]
fn area_lights_deferred<R: Radiance>(
    scene: &Scene,
    m: &Material,
    hit: &Interaction,
    p: Vec3,
    ns: Vec3,
    wo: Vec3,
    sampler: &mut Sampler,
    target: usize,
    ctx: &mut Context,
) {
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
#[allow(clippy::too_many_arguments)]
#[inline(never)]
fn point_lights_deferred<R: Radiance>(
    scene: &Scene,
    m: &Material,
    hit: &Interaction,
    p: Vec3,
    ns: Vec3,
    wo: Vec3,
    target: usize,
    ctx: &mut Context,
) {
    let mut sink = Deferred {
        target: target as u32,
    };
    match scene.settings.integrator {
        IntegratorKind::Local => local_direct::<R, _>(scene, m, hit, p, ns, wo, ctx, &mut sink),
        IntegratorKind::Whitted => {
            let f = BrdfCos::new(m, hit, ns, wo);
            whitted_point_lights::<R, _>(scene, &f, hit, p, ctx, &mut sink)
        }
    }
}

/// The shading points of a packet with a constant BRDF under the whitted integrator, in
/// lanes (structure of arrays) for their point lights ([`point_light_lanes`]).
#[derive(Debug)]
struct LitLanes {
    /// Hit points.
    point: [[f32; LANES]; 3],
    /// Shadow origins.
    origin: [[f32; LANES]; 3],
    /// Shading normals on the viewer's side.
    normal: [[f32; LANES]; 3],
    /// The constant BRDFs ([`Material::constant_brdf`]).
    brdf: [[f32; LANES]; 3],
    /// Near-origin rules.
    rules: [SelfShadow; LANES],
    /// Lanes in use (bit `i`: lane `i`).
    used: u32,
}

impl LitLanes {
    /// No lanes.
    #[inline(always)]
    fn empty() -> LitLanes {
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
    fn set(&mut self, i: usize, brdf: Vec3) {
        (self.brdf[0][i], self.brdf[1][i], self.brdf[2][i]) = (brdf.x, brdf.y, brdf.z);
        self.used |= 1 << i;
    }
}

/// Point light `l` seen from the shading points of `lit`, in lanes: their shadow rays are
/// queued and their gains wait with them, as [`whitted_point_lights`] queues them point
/// by point, with the same arithmetic (sums in [`Vec3::dot`]'s order, no fused
/// operations), so the same bits. Lanes not in use are computed too, and dropped.
#[inline(always)]
fn point_light_lanes(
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

/// [`facing`] and [`offset`] of the hits of a packet whose records are `g`, seen along
/// the directions `d`, in lanes: the shading normals turned to the viewer's side and the
/// shadow origins, offset along the turned geometric normals.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // lane `i` of several arrays
fn facing_lanes(g: &RecordLanes, d: &[[f32; LANES]; 3]) -> (V8, V8) {
    let (mut normals, mut origins) = (V8::default(), V8::default());
    for i in 0..LANES {
        let wo = -Vec3::new(d[0][i], d[1][i], d[2][i]);
        let (ng, ns) = turned(g.ng.get(i), g.ns.get(i), wo);
        normals.put(i, ns);
        origins.put(i, offset(g.shadow.get(i), ng));
    }
    (normals, origins)
}

/// The geometric and shading normals of `hit` turned to the side of `wo` (the viewer's).
#[inline]
fn facing(hit: &Interaction, wo: Vec3) -> (Vec3, Vec3) {
    turned(hit.geometric_normal, hit.shading_normal, wo)
}

/// The geometric and shading normals `ng` and `ns` turned to the side of `wo`.
#[inline(always)]
fn turned(ng: Vec3, ns: Vec3, wo: Vec3) -> (Vec3, Vec3) {
    if ng.dot(wo) >= 0.0 {
        (ng, ns)
    } else {
        (-ng, -ns)
    }
}

/// Direct light leaving a matte, plastic or diffraction surface at `hit` towards `wo`
/// with the scene's integrator: each light sample goes to `sink`. Shadow rays start at the
/// hit's shadow origin, offset along `ng`.
#[allow(clippy::too_many_arguments)]
#[inline]
fn direct_light<R: Radiance, S: LightSink>(
    scene: &Scene,
    m: &Material,
    hit: &Interaction,
    ng: Vec3,
    ns: Vec3,
    wo: Vec3,
    sampler: &mut Sampler,
    ctx: &mut Context,
    sink: &mut S,
) {
    let p = offset(hit.shadow_point, ng);
    match scene.settings.integrator {
        IntegratorKind::Local => local_direct::<R, S>(scene, m, hit, p, ns, wo, ctx, sink),
        IntegratorKind::Whitted => {
            whitted_direct::<R, S>(scene, m, hit, p, ns, wo, sampler, ctx, sink)
        }
    }
}

fn li<R: Radiance>(
    scene: &Scene,
    ray: &Ray,
    depth: u32,
    sampler: &mut Sampler,
    ctx: &mut Context,
) -> R {
    ctx.rays += 1;
    #[cfg(test)]
    {
        let here = 0u8;
        let addr = std::hint::black_box(std::ptr::addr_of!(here)) as usize;
        if ctx.stack_low == 0 || addr < ctx.stack_low {
            ctx.stack_low = addr;
        }
    }
    if !scene.has_filters() {
        return shade(
            scene,
            ray,
            scene.intersect_with(&mut ctx.query, ray),
            depth,
            sampler,
            ctx,
        );
    }
    // One traversal finds the closest opaque hit and the filters in front of it.
    let start = ctx.path_filters.len();
    let hit = scene.intersect_through_filters(&mut ctx.query, ray, &mut ctx.path_filters);
    let end = ctx.path_filters.len();
    let l: R = shade(scene, ray, hit, depth, sampler, ctx);
    if end == start {
        return l;
    }
    let l = apply_filters(&ctx.path_filters[start..end], -ray.dir, l);
    ctx.path_filters.truncate(start);
    l
}

/// Radiance leaving `hit` (or the background) towards the origin of `ray`.
fn shade<R: Radiance>(
    scene: &Scene,
    ray: &Ray,
    hit: Option<Interaction>,
    depth: u32,
    sampler: &mut Sampler,
    ctx: &mut Context,
) -> R {
    let wo = -ray.dir;
    let Some(hit) = hit else {
        return R::unpolarized(scene.settings.background, wo);
    };
    let materials = scene.materials();
    let m = &materials[hit.material as usize];
    // Settings changed after the scene was built are held to the limit here too.
    let max_depth = scene.settings.max_depth.min(MAX_DEPTH);
    // Geometric and shading normals on the viewer's side.
    let (ng, ns) = facing(&hit, wo);
    match m {
        Material::Polarizer {
            angle_deg,
            mask,
            transmittance,
        } => {
            if depth >= max_depth + FILTER_DEPTH {
                return R::zero();
            }
            let behind = Ray::new(offset(hit.point, -ng), ray.dir);
            let l: R = li(scene, &behind, depth + 1, sampler, ctx);
            let axis = rotate_about(perpendicular(hit.axis, wo), wo, angle_deg.to_radians());
            l.polarizer(axis, *mask, *transmittance)
        }
        Material::Retarder { angle_deg, .. } | Material::Diattenuator { angle_deg, .. } => {
            if depth >= max_depth + FILTER_DEPTH {
                return R::zero();
            }
            let behind = Ray::new(offset(hit.point, -ng), ray.dir);
            let l: R = li(scene, &behind, depth + 1, sampler, ctx);
            let axis = rotate_about(perpendicular(hit.axis, wo), wo, angle_deg.to_radians());
            match m.element_matrix() {
                Some(e) => l.element(axis, &e),
                None => l,
            }
        }
        Material::WireGrid { angle_deg } => {
            if depth >= max_depth {
                return R::zero();
            }
            // Wires in the surface at the angle from the reference axis about the normal.
            let wires = rotate_about(perpendicular(hit.axis, ng), ng, angle_deg.to_radians());
            let behind = Ray::new(offset(hit.point, -ng), ray.dir);
            let lt: R = li(scene, &behind, depth + 1, sampler, ctx);
            let (_, transmitted) = wire_grid_split(lt, wires, wo);
            let wr = reflect(wo, ns);
            let lr: R = li(
                scene,
                &Ray::new(offset(hit.point, ng), wr),
                depth + 1,
                sampler,
                ctx,
            );
            let (along, _) = wire_grid_split(lr, wires, -wr);
            let reflected = along.specular(&Specular {
                normal: ns,
                dir_in: -wr,
                dir_out: wo,
                eta: None,
                transmit: false,
                tint: Vec3::ONE,
            });
            reflected.plus(transmitted)
        }
        Material::Emissive { radiance } => {
            if hit.geometric_normal.dot(wo) > 0.0 {
                R::unpolarized(*radiance, wo)
            } else {
                R::zero()
            }
        }
        Material::PolarizedEmissive {
            radiance,
            angle_deg,
        } => {
            if hit.geometric_normal.dot(wo) > 0.0 {
                let field = rotate_about(perpendicular(hit.axis, wo), wo, angle_deg.to_radians());
                R::linear(*radiance, wo, field)
            } else {
                R::zero()
            }
        }
        Material::Matte { .. } | Material::Plastic { .. } | Material::Diffraction(_) => {
            let mut sink = Immediate(Vec3::ZERO);
            direct_light::<R, _>(scene, m, &hit, ng, ns, wo, sampler, ctx, &mut sink);
            R::unpolarized(sink.0, wo)
        }
        Material::Mirror { .. } | Material::Conductor { .. } => {
            if depth >= max_depth {
                return R::zero();
            }
            let (eta, tint) = m.specular_reflector();
            let wr = reflect(wo, ns);
            let l: R = li(
                scene,
                &Ray::new(offset(hit.point, ng), wr),
                depth + 1,
                sampler,
                ctx,
            );
            l.specular(&Specular {
                normal: ns,
                dir_in: -wr,
                dir_out: wo,
                eta,
                transmit: false,
                tint,
            })
        }
        Material::Glass { ior, color } => {
            if depth >= max_depth {
                return R::zero();
            }
            // Outward normal (the side of index 1) and whether the viewer is outside.
            let outward = hit.geometric_normal;
            let outside = outward.dot(wo) >= 0.0;
            let eta = [Complex64::new(*ior as f64, 0.0); 3];
            let wr = reflect(wo, ng);
            let lr: R = li(
                scene,
                &Ray::new(offset(hit.point, ng), wr),
                depth + 1,
                sampler,
                ctx,
            );
            let reflected = lr.specular(&Specular {
                normal: outward,
                dir_in: -wr,
                dir_out: wo,
                eta: Some(eta),
                transmit: false,
                tint: Vec3::ONE,
            });
            // Ray-traced direction through the surface (viewer side → other side).
            let rel = if outside { 1.0 / ior } else { *ior };
            match refract(ray.dir, ng, rel) {
                None => reflected,
                Some(wt) => {
                    let lt: R = li(
                        scene,
                        &Ray::new(offset(hit.point, -ng), wt),
                        depth + 1,
                        sampler,
                        ctx,
                    );
                    // Light travels from the far side into the viewer's side: radiance
                    // scales by (n_viewer / n_far)²; the colour tints light inside glass.
                    let k = rel * rel;
                    let tint = if outside { *color * k } else { Vec3::ONE * k };
                    let transmitted = lt.specular(&Specular {
                        normal: outward,
                        dir_in: wt,
                        dir_out: wo,
                        eta: Some(eta),
                        transmit: true,
                        tint,
                    });
                    reflected.plus(transmitted)
                }
            }
        }
    }
}

/// Casts the shadow ray from `p` towards a light along `wi` over `dist` (one traversal)
/// and returns the intensity per channel of `value` arriving after the filters in
/// between, or `None` if something opaque blocks it. With `occlusion` false (the local
/// integrator without shadows) only the filters are looked for.
#[allow(clippy::too_many_arguments)]
fn shadow<R: Radiance>(
    scene: &Scene,
    rule: SelfShadow,
    p: Vec3,
    wi: Vec3,
    dist: f32,
    occlusion: bool,
    value: impl FnOnce() -> R,
    ctx: &mut Context,
) -> Option<Vec3> {
    if occlusion {
        ctx.rays += 1;
        if !scene.shadow_ray_from(&mut ctx.query, rule, p, wi, dist, &mut ctx.shadow_filters) {
            return None;
        }
    } else if scene.has_filters() {
        ctx.rays += 1;
        scene.filters_on(&mut ctx.query, p, wi, dist, &mut ctx.shadow_filters);
    } else {
        ctx.shadow_filters.clear();
    }
    if ctx.shadow_filters.is_empty() {
        return Some(value().intensity());
    }
    Some(apply_filters(&ctx.shadow_filters, -wi, value()).intensity())
}

/// The light arriving from point light `l` (intensity/d², its polarization).
fn point_value<R: Radiance>(l: &crate::light::PointLight, wi: Vec3, d2: f32) -> R {
    let e = l.intensity / d2;
    match &l.polarization {
        Some(pol) if R::POLARIZED => R::linear(e, -wi, pol.field_axis(-wi)),
        _ => R::unpolarized(e, -wi),
    }
}

/// Where a diffraction pattern is looked up: the hit and its distances to the light and
/// to the viewer (the ray's length, the ray direction being unit).
#[inline]
fn pattern_point(hit: &Interaction, light_distance: f32) -> PatternPoint {
    PatternPoint {
        point: hit.point,
        light_distance,
        view_distance: hit.t,
    }
}

#[allow(clippy::too_many_arguments)]
fn local_direct<R: Radiance, S: LightSink>(
    scene: &Scene,
    m: &Material,
    hit: &Interaction,
    p: Vec3,
    n: Vec3,
    wo: Vec3,
    ctx: &mut Context,
    sink: &mut S,
) {
    for l in &scene.point_lights {
        let to = l.position - hit.point;
        let d2 = to.length_squared();
        let dist = d2.sqrt();
        let wi = to / dist;
        if n.dot(wi) <= 0.0 {
            continue;
        }
        let phong = m.phong(n, wi, wo);
        let pattern = match m {
            Material::Diffraction(d) => {
                d.term(n, wi, wo, hit.axis, &pattern_point(hit, dist)) * n.dot(wi).max(0.0)
            }
            _ => Vec3::ZERO,
        };
        if phong == Vec3::ZERO && pattern == Vec3::ZERO {
            continue;
        }
        // The local model has no distance fall-off: unit "distance" for the light value.
        let occlusion = scene.settings.shadows;
        let value = || point_value::<R>(l, wi, 1.0);
        let rule = hit.self_shadow;
        sink.add(
            scene,
            rule,
            p,
            wi,
            dist,
            occlusion,
            value,
            phong + pattern,
            ctx,
        );
    }
}

/// BRDF plus diffraction pattern, times `cos`, of light from `wi` (at distance `dist`)
/// leaving towards `wo` (theory §8). Kept out of line so that the light-sample loops, which
/// call it only for direction-dependent BRDFs, stay small enough to inline.
#[inline(never)]
fn brdf_cos(
    m: &Material,
    hit: &Interaction,
    n: Vec3,
    wi: Vec3,
    wo: Vec3,
    dist: f32,
    cos: f32,
) -> Vec3 {
    let pattern = match m {
        Material::Diffraction(d) => d.term(n, wi, wo, hit.axis, &pattern_point(hit, dist)),
        _ => Vec3::ZERO,
    };
    (m.brdf(n, wi, wo) + pattern) * cos
}

/// The gains of the eight lanes of `pass` (whatever [`SampleLanes::kept`] says) for a
/// constant BRDF `f` at shading normal `n`, for camera ray `target`, into `gains`, each
/// the light's intensity `radiance × scale` times `f · max(n · wi, 0) ×
/// per_sample`, and the lanes to drop (bit `i`): those the normal does not face
/// (`n · wi ≤ 0`) and those whose product is zero. The same arithmetic as
/// [`LightSink::add`] one by one (`n · wi` summed as `Vec3::dot` sums it); with AVX2 in
/// eight-wide vector code ([`constant_gains_avx2`]).
#[inline(always)]
fn constant_gains(
    n: Vec3,
    f: Vec3,
    pass: &SampleLanes,
    radiance: Vec3,
    per_sample: f32,
    target: u32,
    gains: &mut [Gain; LANES],
) -> u32 {
    #[cfg(target_arch = "x86_64")]
    if crate::accel::simd::avx2() {
        // SAFETY: the CPU has AVX2.
        return unsafe { constant_gains_avx2(n, f, pass, radiance, per_sample, target, gains) };
    }
    constant_gains_lanes(n, f, pass, radiance, per_sample, target, gains)
}

/// [`constant_gains_lanes`] in AVX2: the same operations in the same order, so the same
/// values; the gains are transposed into the [`Gain`]s four words at a time.
///
/// # Safety
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn constant_gains_avx2(
    n: Vec3,
    f: Vec3,
    pass: &SampleLanes,
    radiance: Vec3,
    per_sample: f32,
    target: u32,
    gains: &mut [Gain; LANES],
) -> u32 {
    use crate::accel::simd::F32x8;
    let ld = F32x8::load;
    let (w0, w1, w2) = (ld(&pass.wi[0]), ld(&pass.wi[1]), ld(&pass.wi[2]));
    let mul = |a: f32, b: F32x8| F32x8::splat(a) * b;
    let c = mul(n.x, w0) + mul(n.y, w1) + mul(n.z, w2);
    let zero = F32x8::zero();
    // f32::max(c, 0): 0 for a NaN c, as maxps gives its second operand then.
    let cos = c.max(zero);
    let (fx, fy, fz) = (mul(f.x, cos), mul(f.y, cos), mul(f.z, cos));
    let all_zero = fx.eq(zero) & fy.eq(zero) & fz.eq(zero);
    let dropped = c.le(zero) | all_zero;
    let scale = ld(&pass.scale);
    let ps = F32x8::splat(per_sample);
    let gain = |r: f32, fr: F32x8| mul(r, scale) * (fr * ps);
    let rows = [
        gain(radiance.x, fx),
        gain(radiance.y, fy),
        gain(radiance.z, fz),
        F32x8::splat_bits(target),
    ];
    // SAFETY: a `Gain` is four 32-bit words (`repr(C)`: value x, y, z, then the target;
    // checked by `_GAIN_WORDS`), so the eight of them are 8 × 4 words.
    let words = unsafe { &mut *(gains as *mut [Gain; LANES]).cast::<[[f32; 4]; LANES]>() };
    F32x8::store_columns(rows, words);
    dropped.bitmask()
}

/// The loop of [`constant_gains`] without AVX2.
#[inline(always)]
fn constant_gains_lanes(
    n: Vec3,
    f: Vec3,
    pass: &SampleLanes,
    radiance: Vec3,
    per_sample: f32,
    target: u32,
    gains: &mut [Gain; LANES],
) -> u32 {
    let mut dropped = 0u32;
    for (i, g) in gains.iter_mut().enumerate() {
        let c = n.x * pass.wi[0][i] + n.y * pass.wi[1][i] + n.z * pass.wi[2][i];
        let cos = c.max(0.0);
        let fr = Vec3::new(f.x * cos, f.y * cos, f.z * cos);
        if c <= 0.0 || (fr.x == 0.0 && fr.y == 0.0 && fr.z == 0.0) {
            dropped |= 1 << i;
        }
        g.value = radiance * pass.scale[i] * (fr * per_sample);
        g.target = target;
    }
    dropped
}

/// BRDF × cosine of the light samples of a shading point: `n` its shading normal, `wo` the
/// direction to the viewer.
#[derive(Clone, Copy)]
struct BrdfCos<'a> {
    m: &'a Material,
    hit: &'a Interaction,
    n: Vec3,
    wo: Vec3,
    /// The BRDF if it is constant (matte), taken once outside the per-sample calls; the
    /// same product either way ((f + 0) · cos = f · cos).
    constant: Option<Vec3>,
}

impl<'a> BrdfCos<'a> {
    /// The product for material `m` at `hit`, shading normal `n`, viewer direction `wo`.
    #[inline(always)]
    fn new(m: &'a Material, hit: &'a Interaction, n: Vec3, wo: Vec3) -> Self {
        BrdfCos {
            m,
            hit,
            n,
            wo,
            constant: m.constant_brdf(),
        }
    }

    /// The product for light from `wi` at distance `dist`.
    #[inline(always)]
    fn eval(&self, wi: Vec3, dist: f32) -> Vec3 {
        let cos = self.n.dot(wi).max(0.0);
        match self.constant {
            Some(fr) => fr * cos,
            None => brdf_cos(self.m, self.hit, self.n, wi, self.wo, dist, cos),
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn whitted_direct<R: Radiance, S: LightSink>(
    scene: &Scene,
    m: &Material,
    hit: &Interaction,
    p: Vec3,
    n: Vec3,
    wo: Vec3,
    sampler: &mut Sampler,
    ctx: &mut Context,
    sink: &mut S,
) {
    let f = BrdfCos::new(m, hit, n, wo);
    // Area lights first: their samples draw random numbers, and the packet path takes
    // the point lights last (`radiance_packet`), so both sum in one order.
    whitted_area_lights::<R, S>(scene, &f, hit, p, sampler, ctx, sink);
    whitted_point_lights::<R, S>(scene, &f, hit, p, ctx, sink);
}

/// The point lights' samples of [`whitted_direct`] (no random numbers).
#[inline(always)]
fn whitted_point_lights<R: Radiance, S: LightSink>(
    scene: &Scene,
    f: &BrdfCos,
    hit: &Interaction,
    p: Vec3,
    ctx: &mut Context,
    sink: &mut S,
) {
    for l in &scene.point_lights {
        let to = l.position - hit.point;
        let d2 = to.length_squared();
        let dist = d2.sqrt();
        let wi = to / dist;
        if f.n.dot(wi) <= 0.0 {
            continue;
        }
        let fr = f.eval(wi, dist);
        if fr == Vec3::ZERO {
            continue;
        }
        let value = || point_value::<R>(l, wi, d2);
        sink.add(scene, hit.self_shadow, p, wi, dist, true, value, fr, ctx);
    }
}

/// The area lights' samples of [`whitted_direct`], drawn from `sampler`.
#[inline(always)]
fn whitted_area_lights<R: Radiance, S: LightSink>(
    scene: &Scene,
    f: &BrdfCos,
    hit: &Interaction,
    p: Vec3,
    sampler: &mut Sampler,
    ctx: &mut Context,
    sink: &mut S,
) {
    let n_samples = scene.settings.area_samples.max(1);
    for a in &scene.area_lights {
        a.for_each_pass(p, sampler, n_samples, |pass| {
            let rule = hit.self_shadow.towards(a.object);
            sink.add_pass::<R>(scene, a, rule, p, pass, f, n_samples, ctx);
        });
    }
}

#[cfg(test)]
mod tests {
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
center = [0.0, 0.6, 0.0]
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
center = [-1.5, 2.0, -0.5]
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
center = [-0.9, 0.35, 0.6]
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
                radiance_from(
                    scene,
                    pos,
                    &dirs,
                    2 * LANES,
                    lanes,
                    &owner,
                    &mut ctx,
                    &mut camera,
                );
                let mut from_one = [Sampler::new(7, seed)];
                let mut one = [Rgb::zero(); LANES];
                let lanes = &mut from_one;
                radiance_from(scene, pos, &dirs, LANES, lanes, &owner, &mut ctx, &mut one);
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
}

#[cfg(test)]
mod stack {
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
center = [0.0, 0.0, 0.0]
radius = 1.0
material = "glass"
[[shapes]]
type = "sphere"
center = [0.0, 0.0, 0.0]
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
}
