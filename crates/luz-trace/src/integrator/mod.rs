//! The integrators: `local` (the thesis's Phong model, theory §4) and `whitted` (recursive
//! reflection and refraction, shadow rays, Monte Carlo area lights, theory §8), generic over
//! the [`Radiance`] type.
//!
//! Conventions: `wo` points from the surface to the viewer, `wi` to the light; a radiance
//! value's direction is the direction the light travels.

use crate::light::{AreaLight, SampleLanes};
use crate::material::{Material, MaterialFlags, PatternPoint, wire_grid_split};
use crate::radiance::{Radiance, Specular};
use crate::ray::{Ray, reflect, refract};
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

/// The light leaving the surface hit by `ray` towards its origin (the background when it
/// hits nothing). The material answers for itself ([`Material::flags`]): an emitter
/// gives its emission, a material lit by light samples its direct light, a pass-through
/// filter the light behind it transformed ([`Material::filtered`]); a wire grid, glass or
/// a specular reflector send secondary rays.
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
    let flags = m.flags();
    if flags.contains(MaterialFlags::EMISSION) {
        return m.emitted(hit.geometric_normal.dot(wo) > 0.0, wo, hit.axis);
    }
    // Geometric and shading normals on the viewer's side.
    let (ng, ns) = facing(&hit, wo);
    if flags.contains(MaterialFlags::DIRECT) {
        let mut sink = Immediate(Vec3::ZERO);
        let at = ShadingPoint {
            scene,
            m,
            hit: &hit,
            p: offset(hit.shadow_point, ng),
            n: ns,
            wo,
        };
        direct_light::<R, _>(&at, sampler, ctx, &mut sink);
        return R::unpolarized(sink.0, wo);
    }
    // Settings changed after the scene was built are held to the limit here too.
    let max_depth = scene.settings.max_depth.min(MAX_DEPTH);
    let through = flags.contains(MaterialFlags::FILTER);
    if depth
        >= if through {
            max_depth + FILTER_DEPTH
        } else {
            max_depth
        }
    {
        return R::zero();
    }
    let b = Bounce {
        scene,
        hit: &hit,
        dir: ray.dir,
        ng,
        ns,
        depth,
    };
    if through {
        let l: R = b.trace(-ng, ray.dir, sampler, ctx);
        return m.filtered(l, hit.axis, wo);
    }
    if let Some(wires) = m.wire_direction(hit.axis, ng) {
        return wire_grid(&b, wires, sampler, ctx);
    }
    match m.dielectric() {
        Some((ior, colour)) => glass(&b, ior, colour, sampler, ctx),
        None => specular_reflection(&b, m, sampler, ctx),
    }
}

/// A hit that sends secondary rays: the ray's direction `dir`, the geometric and shading
/// normals on the viewer's side and the recursion depth.
struct Bounce<'a> {
    scene: &'a Scene,
    hit: &'a Interaction,
    dir: Vec3,
    ng: Vec3,
    ns: Vec3,
    depth: u32,
}

impl Bounce<'_> {
    /// The light arriving at the hit from `dir`, traced from the hit point offset to the
    /// side `side` (`ng` or `-ng`), one level deeper.
    fn trace<R: Radiance>(
        &self,
        side: Vec3,
        dir: Vec3,
        sampler: &mut Sampler,
        ctx: &mut Context,
    ) -> R {
        let ray = Ray::new(offset(self.hit.point, side), dir);
        li(self.scene, &ray, self.depth + 1, sampler, ctx)
    }
}

/// A wire grid with wires along `wires`: the field across them transmitted from behind,
/// the one along them reflected as by a mirror.
fn wire_grid<R: Radiance>(b: &Bounce, wires: Vec3, sampler: &mut Sampler, ctx: &mut Context) -> R {
    let (ng, ns, wo) = (b.ng, b.ns, -b.dir);
    let lt: R = b.trace(-ng, b.dir, sampler, ctx);
    let (_, transmitted) = wire_grid_split(lt, wires, wo);
    let wr = reflect(wo, ns);
    let lr: R = b.trace(ng, wr, sampler, ctx);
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

/// A mirror or conductor ([`Material::specular_reflector`]).
fn specular_reflection<R: Radiance>(
    b: &Bounce,
    m: &Material,
    sampler: &mut Sampler,
    ctx: &mut Context,
) -> R {
    let (ng, ns, wo) = (b.ng, b.ns, -b.dir);
    let (eta, tint) = m.specular_reflector();
    let wr = reflect(wo, ns);
    let l: R = b.trace(ng, wr, sampler, ctx);
    l.specular(&Specular {
        normal: ns,
        dir_in: -wr,
        dir_out: wo,
        eta,
        transmit: false,
        tint,
    })
}

/// Glass of index `ior` and colour `colour`: Fresnel reflection and refraction.
fn glass<R: Radiance>(
    b: &Bounce,
    ior: f32,
    colour: Vec3,
    sampler: &mut Sampler,
    ctx: &mut Context,
) -> R {
    let (ng, wo) = (b.ng, -b.dir);
    // Outward normal (the side of index 1) and whether the viewer is outside.
    let outward = b.hit.geometric_normal;
    let outside = outward.dot(wo) >= 0.0;
    let eta = [Complex64::new(ior as f64, 0.0); 3];
    let wr = reflect(wo, ng);
    let lr: R = b.trace(ng, wr, sampler, ctx);
    let reflected = lr.specular(&Specular {
        normal: outward,
        dir_in: -wr,
        dir_out: wo,
        eta: Some(eta),
        transmit: false,
        tint: Vec3::ONE,
    });
    // Ray-traced direction through the surface (viewer side → other side).
    let rel = if outside { 1.0 / ior } else { ior };
    match refract(b.dir, ng, rel) {
        None => reflected,
        Some(wt) => {
            let lt: R = b.trace(-ng, wt, sampler, ctx);
            // Light travels from the far side into the viewer's side: radiance scales by
            // (n_viewer / n_far)²; the colour tints light inside glass.
            let k = rel * rel;
            let tint = if outside { colour * k } else { Vec3::ONE * k };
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

mod lights;
mod packets;

use lights::*;
pub(crate) use packets::*;

#[cfg(test)]
mod stack;
#[cfg(test)]
mod tests;
