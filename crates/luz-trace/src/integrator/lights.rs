//! Light sampling of a shading point: the light sinks (traced at once, or queued for
//! packets), the shadow segment of a sample, and the local and whitted direct-light loops.

use super::*;

/// Where the direct-lighting loops ([`local_direct`], [`whitted_direct`]) send each light
/// sample: traced at once ([`Immediate`]) or collected for packets ([`Deferred`]).
pub(super) trait LightSink {
    /// A light sample of a shading point: `weight` (BRDF × cosine, over the sample count)
    /// times the intensity of the light's `value`, if the shadow segment `seg` is
    /// unblocked.
    fn add<R: Radiance>(
        &mut self,
        scene: &Scene,
        seg: ShadowSegment,
        value: impl FnOnce() -> R,
        weight: Vec3,
        ctx: &mut Context,
    );

    /// The samples of a pass of area light `a.light` ([`AreaLight::for_each_pass`]) seen
    /// from a shading point with shadow origin `a.p` and near-origin rule `a.rule`: each
    /// kept sample that the shading normal faces and whose BRDF × cosine is not zero goes
    /// to [`LightSink::add`] with that weight over `a.samples`, in lane order.
    #[inline(always)]
    fn add_pass<R: Radiance>(
        &mut self,
        scene: &Scene,
        a: &AreaPass,
        pass: &SampleLanes,
        brdf: &BrdfCos,
        ctx: &mut Context,
    ) {
        let AreaPass {
            light: a,
            rule,
            p,
            samples,
        } = *a;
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
            let seg = ShadowSegment {
                rule,
                p,
                wi: ls.wi,
                dist: ls.distance,
                occlusion: true,
            };
            self.add(scene, seg, value, fr * per_sample, ctx);
        });
    }
}

/// The shadow segment of a light sample: from `p` along unit `wi` over `dist`, leaving
/// the surface with the near-origin rule `rule`; with `occlusion` false (the local
/// integrator without shadows) only the filters on it are looked for.
#[derive(Debug, Clone, Copy)]
pub(super) struct ShadowSegment {
    pub(super) rule: SelfShadow,
    pub(super) p: Vec3,
    pub(super) wi: Vec3,
    pub(super) dist: f32,
    pub(super) occlusion: bool,
}

/// A pass of area light samples as [`LightSink::add_pass`] takes it: the light, the
/// shading point's near-origin rule towards it and shadow origin, and the sample count.
#[derive(Debug, Clone, Copy)]
pub(super) struct AreaPass<'a> {
    pub(super) light: &'a AreaLight,
    pub(super) rule: SelfShadow,
    pub(super) p: Vec3,
    pub(super) samples: u32,
}

/// A shading point as the direct-lighting loops see it: the scene, the material and hit,
/// the shadow origin `p`, the shading normal `n` on the viewer's side and the direction
/// `wo` to the viewer.
#[derive(Clone, Copy)]
pub(super) struct ShadingPoint<'a> {
    pub(super) scene: &'a Scene,
    pub(super) m: &'a Material,
    pub(super) hit: &'a Interaction,
    pub(super) p: Vec3,
    pub(super) n: Vec3,
    pub(super) wo: Vec3,
}

/// Light samples traced one by one as they come, their sum.
pub(super) struct Immediate(pub(super) Vec3);

impl LightSink for Immediate {
    #[inline]
    fn add<R: Radiance>(
        &mut self,
        scene: &Scene,
        seg: ShadowSegment,
        value: impl FnOnce() -> R,
        weight: Vec3,
        ctx: &mut Context,
    ) {
        if let Some(e) = shadow(scene, seg, value, ctx) {
            self.0 += e * weight;
        }
    }
}

/// Light samples of camera ray `target` in a scene without filters: shadow rays wait in
/// [`Context::pending_rays`] for the packet tracer (at most [`MAX_PENDING`]), and the light
/// of the unblocked ones, like that of samples without shadow rays, is summed in
/// [`Context::direct`]. Without filters a sample brings its light's intensity, whatever
/// its polarization.
pub(super) struct Deferred {
    pub(super) target: u32,
}

impl LightSink for Deferred {
    #[inline]
    fn add<R: Radiance>(
        &mut self,
        scene: &Scene,
        seg: ShadowSegment,
        value: impl FnOnce() -> R,
        weight: Vec3,
        ctx: &mut Context,
    ) {
        let ShadowSegment {
            rule,
            p,
            wi,
            dist,
            occlusion,
        } = seg;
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
        a: &AreaPass,
        pass: &SampleLanes,
        brdf: &BrdfCos,
        ctx: &mut Context,
    ) {
        let AreaPass {
            light: a,
            rule,
            p,
            samples,
        } = *a;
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

/// Direct light leaving a matte, plastic or diffraction surface at `hit` towards `wo`
/// with the scene's integrator: each light sample goes to `sink`. Shadow rays start at the
/// hit's shadow origin, offset along `ng`.
#[inline]
pub(super) fn direct_light<R: Radiance, S: LightSink>(
    at: &ShadingPoint,
    sampler: &mut Sampler,
    ctx: &mut Context,
    sink: &mut S,
) {
    match at.scene.settings.integrator {
        IntegratorKind::Local => local_direct::<R, S>(at, ctx, sink),
        IntegratorKind::Whitted => whitted_direct::<R, S>(at, sampler, ctx, sink),
    }
}

/// Casts the shadow ray of `seg` towards a light (one traversal) and returns the
/// intensity per channel of `value` arriving after the filters in between, or `None` if
/// something opaque blocks it. With `seg.occlusion` false (the local integrator without
/// shadows) only the filters are looked for.
pub(super) fn shadow<R: Radiance>(
    scene: &Scene,
    seg: ShadowSegment,
    value: impl FnOnce() -> R,
    ctx: &mut Context,
) -> Option<Vec3> {
    let ShadowSegment {
        rule,
        p,
        wi,
        dist,
        occlusion,
    } = seg;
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
pub(super) fn point_value<R: Radiance>(l: &crate::light::PointLight, wi: Vec3, d2: f32) -> R {
    let e = l.intensity / d2;
    match &l.polarization {
        Some(pol) if R::POLARIZED => R::linear(e, -wi, pol.field_axis(-wi)),
        _ => R::unpolarized(e, -wi),
    }
}

/// Where a diffraction pattern is looked up: the hit and its distances to the light and
/// to the viewer (the ray's length, the ray direction being unit).
#[inline]
pub(super) fn pattern_point(hit: &Interaction, light_distance: f32) -> PatternPoint {
    PatternPoint {
        point: hit.point,
        light_distance,
        view_distance: hit.t,
    }
}

/// The point lights' samples of shading point `at` under the local integrator (the
/// thesis's Phong model, theory §4), each to `sink`.
pub(super) fn local_direct<R: Radiance, S: LightSink>(
    at: &ShadingPoint,
    ctx: &mut Context,
    sink: &mut S,
) {
    let ShadingPoint {
        scene,
        m,
        hit,
        p,
        n,
        wo,
    } = *at;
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
        let seg = ShadowSegment {
            rule: hit.self_shadow,
            p,
            wi,
            dist,
            occlusion,
        };
        sink.add(scene, seg, value, phong + pattern, ctx);
    }
}

/// BRDF plus diffraction pattern, times `cos`, of light from `wi` (at distance `dist`)
/// leaving towards `wo` (theory §8). Kept out of line so that the light-sample loops, which
/// call it only for direction-dependent BRDFs, stay small enough to inline.
#[inline(never)]
pub(super) fn brdf_cos(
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
pub(super) fn constant_gains(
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
pub(super) unsafe fn constant_gains_avx2(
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
pub(super) fn constant_gains_lanes(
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
pub(super) struct BrdfCos<'a> {
    pub(super) m: &'a Material,
    pub(super) hit: &'a Interaction,
    pub(super) n: Vec3,
    pub(super) wo: Vec3,
    /// The BRDF if it is constant (matte), taken once outside the per-sample calls; the
    /// same product either way ((f + 0) · cos = f · cos).
    pub(super) constant: Option<Vec3>,
}

impl<'a> BrdfCos<'a> {
    /// The product for material `m` at `hit`, shading normal `n`, viewer direction `wo`.
    #[inline(always)]
    pub(super) fn new(m: &'a Material, hit: &'a Interaction, n: Vec3, wo: Vec3) -> Self {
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
    pub(super) fn eval(&self, wi: Vec3, dist: f32) -> Vec3 {
        let cos = self.n.dot(wi).max(0.0);
        match self.constant {
            Some(fr) => fr * cos,
            None => brdf_cos(self.m, self.hit, self.n, wi, self.wo, dist, cos),
        }
    }
}

/// The light samples of shading point `at` under the whitted integrator, each to `sink`.
pub(super) fn whitted_direct<R: Radiance, S: LightSink>(
    at: &ShadingPoint,
    sampler: &mut Sampler,
    ctx: &mut Context,
    sink: &mut S,
) {
    let ShadingPoint {
        scene,
        m,
        hit,
        p,
        n,
        wo,
    } = *at;
    let f = BrdfCos::new(m, hit, n, wo);
    // Area lights first: their samples draw random numbers, and the packet path takes
    // the point lights last (`radiance_packet`), so both sum in one order.
    whitted_area_lights::<R, S>(scene, &f, hit, p, sampler, ctx, sink);
    whitted_point_lights::<R, S>(scene, &f, hit, p, ctx, sink);
}

/// The point lights' samples of [`whitted_direct`] (no random numbers).
#[inline(always)]
pub(super) fn whitted_point_lights<R: Radiance, S: LightSink>(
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
        let seg = ShadowSegment {
            rule: hit.self_shadow,
            p,
            wi,
            dist,
            occlusion: true,
        };
        sink.add(scene, seg, value, fr, ctx);
    }
}

/// The area lights' samples of [`whitted_direct`], drawn from `sampler`.
#[inline(always)]
pub(super) fn whitted_area_lights<R: Radiance, S: LightSink>(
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
            let at = AreaPass {
                light: a,
                rule: hit.self_shadow.towards(a.object),
                p,
                samples: n_samples,
            };
            sink.add_pass::<R>(scene, &at, pass, f, ctx);
        });
    }
}
