//! Eight coherent rays through the BVH at once (theory §8 timings): the samples of one pixel,
//! and the shadow rays of neighbouring shading points, visit nearly the same nodes, so one
//! traversal serves all of them. A node's eight child boxes are first tested once against
//! interval bounds of the packet's rays, which keep every box that some ray meets (Boulos
//! et al. 2006); a shadow packet then tests the kept boxes against the eight rays in the
//! lanes of one AVX2 register, with the single-ray arithmetic ([`super::node_hits_avx2`]).
//! Each leaf triangle is tested against the eight rays likewise
//! ([`crate::triangles::TriangleLanes::hits8`]), so every ray finds the same hit as it
//! would alone (Wald et al. 2001, "Interactive
//! rendering with coherent ray tracing"; Embree's packet kernels).
//!
//! The per-ray box tests pay for themselves on shadow rays towards an area light, whose
//! bounds are wide; the samples of one pixel are close enough that the interval test
//! alone visits few extra nodes. On the bunny at 16 samples per pixel the interval test
//! took 13 % off the instructions with a point light and with a 16-sample area light
//! (docs/BENCHMARKS.md).
//!
//! A closest-hit packet needs rays of one direction octant (the child order of the CWBVH
//! depends on it, and with it which of two equally close primitives is found first); the
//! callers trace other groups one ray at a time. A shadow packet's answer does not depend
//! on the order, so shadow rays of mixed octants go as one packet whose box tests pick each
//! lane's entry and exit planes by the lane's own direction.

use super::{CHILD_BOUNDS, Prim, RayQuery, Scene, SelfShadow, octant_code, shadow_end};
use crate::primitive::{QuadGeometry, T_MIN};
use crate::ray::Ray;
use glam::{Vec3, Vec3A};
use obvhs::cwbvh::node::CwBvhNode;
use obvhs::ray::safe_inverse;

/// Rays per packet.
pub const LANES: usize = 8;

/// Shadow packets that walk the BVH together at most ([`Scene::unblocked_batches`]): the
/// area-light samples of four shading points. Groups of four packets took the 16-sample
/// area light 3 % longer, of sixteen no shorter (docs/BENCHMARKS.md).
const GROUP: usize = 8;

/// A shadow segment: from `origin` along unit `dir`, blocked by opaque surfaces closer than
/// `dist` (pass-through filters never block), leaving its surface with the near-origin
/// rule `rule`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShadowRay {
    /// Start point (a shading point's shadow origin).
    pub origin: Vec3,
    /// Unit direction towards the light.
    pub dir: Vec3,
    /// Distance to the light.
    pub dist: f32,
    /// The near-origin rule of the surface the ray leaves ([`super::Interaction::self_shadow`]).
    pub rule: SelfShadow,
}

/// Up to eight shadow segments in lanes, written as they are queued: the lanes of a
/// packet, with each segment's length and near-origin rule.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ShadowBatch {
    lanes: Lanes,
    dist: [f32; LANES],
    /// The segments' near-origin rules ([`ShadowBatch::rule`]: all of them `rules[0]` when
    /// `one_rule`).
    rules: [SelfShadow; LANES],
    /// Every segment has the rule `rules[0]` (a batch of one shading point's samples).
    one_rule: bool,
    /// Some segment's hits must go through its rule ([`Scene::apply_rule`]): it has a
    /// near-origin rule, or the segments' exempt objects differ (those exempt for all are
    /// skipped instead, `exempt`).
    ruled: bool,
    /// The objects exempt for every segment ([`SelfShadow::exempt`], member by
    /// member), whose primitives are not tested.
    exempt: [u32; 2],
    /// Segments in the batch (lanes `0..len`).
    len: usize,
}

impl ShadowBatch {
    /// No segments.
    #[inline(always)]
    fn empty() -> ShadowBatch {
        ShadowBatch {
            lanes: Lanes::empty(),
            dist: [0.0; LANES],
            rules: [SelfShadow::OFF; LANES],
            one_rule: false,
            ruled: false,
            exempt: [u32::MAX; 2],
            len: 0,
        }
    }

    /// Adds segment `r` in the next lane (there must be one); it ends where
    /// [`Scene::shadow_ray_from`] ends it ([`shadow_end`]).
    #[inline(always)]
    fn push(&mut self, r: &ShadowRay) {
        let i = self.len;
        debug_assert!(i < LANES);
        self.lanes.set(i, r.origin, r.dir, shadow_end(r.dist));
        self.dist[i] = r.dist;
        self.rules[i] = r.rule;
        self.take_rule(i, &r.rule);
        self.len = i + 1;
    }

    /// The near-origin rule of the segment in lane `i`.
    #[inline(always)]
    fn rule(&self, i: usize) -> SelfShadow {
        self.rules[if self.one_rule { 0 } else { i }]
    }

    /// Takes the rule `rule` of the segment in lane `i` into [`ShadowBatch::exempt`] (the
    /// objects exempt for every segment so far, member by member; lane 0 starts them) and
    /// [`ShadowBatch::ruled`] (a near-origin rule, or exemptions that differ).
    #[inline(always)]
    fn take_rule(&mut self, i: usize, rule: &SelfShadow) {
        if i == 0 {
            self.exempt = rule.exempt;
        }
        let mixed = rule.exempt != self.exempt;
        if mixed {
            for (common, &e) in self.exempt.iter_mut().zip(&rule.exempt) {
                if *common != e {
                    *common = u32::MAX;
                }
            }
        }
        self.ruled |= rule.distance > 0.0 || mixed;
    }

    /// Empties the batch. Lanes past `len` keep old (finite) rays, which end at `-∞`.
    #[inline(always)]
    fn clear(&mut self) {
        self.lanes.tmax = [f32::NEG_INFINITY; LANES];
        self.lanes.used = 0;
        self.one_rule = false;
        self.ruled = false;
        self.len = 0;
    }
}

/// Shadow segments waiting for the packet tracer, eight to a batch in the order queued
/// (segment `k` is lane `k % 8` of batch `k / 8`). Reused: no allocation once it has
/// grown to a packet's needs.
#[derive(Debug, Default)]
pub(crate) struct ShadowQueue {
    batches: Vec<ShadowBatch>,
    len: usize,
}

impl ShadowQueue {
    /// Empties the queue.
    pub(crate) fn clear(&mut self) {
        self.len = 0;
    }

    /// Queues segment `r`.
    #[inline(always)]
    pub(crate) fn push(&mut self, r: ShadowRay) {
        let (b, i) = (self.len / LANES, self.len % LANES);
        if i == 0 {
            if b == self.batches.len() {
                self.batches.push(ShadowBatch::empty());
            } else {
                self.batches[b].clear();
            }
        }
        self.batches[b].push(&r);
        self.len += 1;
    }

    /// Queues the segments from `origin` along lane `i` of `dir` over `dist[i]`, for the
    /// set bits `i` of `keep` (lowest first), all with the near-origin rule `rule`: as
    /// many [`ShadowQueue::push`]es, eight of them written as one batch when they fill
    /// the next one.
    #[inline(always)]
    pub(crate) fn push_lanes(
        &mut self,
        origin: Vec3,
        rule: SelfShadow,
        dir: &[[f32; LANES]; 3],
        dist: &[f32; LANES],
        keep: u32,
    ) {
        if let Some(batch) = self.full_batch(dir, dist, keep) {
            // Element by element: `[_; N].map` is not always inlined.
            batch.lanes.o = [[origin.x; LANES], [origin.y; LANES], [origin.z; LANES]];
            (batch.rules[0], batch.one_rule) = (rule, true);
            batch.ruled = rule.distance > 0.0;
            batch.exempt = rule.exempt;
            return;
        }
        for_lanes(keep, |i| {
            self.push(ShadowRay {
                origin,
                dir: Vec3::new(dir[0][i], dir[1][i], dir[2][i]),
                dist: dist[i],
                rule,
            })
        });
    }

    /// Queues the segments of lanes `i` (the set bits of `keep`, lowest first): from lane
    /// `i` of `origins` along lane `i` of `dir` over `dist[i]`, with the near-origin rule
    /// `rules[i]`. As many [`ShadowQueue::push`]es, eight of them written as one batch
    /// when they fill the next one.
    #[inline(always)]
    pub(crate) fn push_lanes_each(
        &mut self,
        origins: &[[f32; LANES]; 3],
        rules: &[SelfShadow; LANES],
        dir: &[[f32; LANES]; 3],
        dist: &[f32; LANES],
        keep: u32,
    ) {
        if let Some(batch) = self.full_batch(dir, dist, keep) {
            batch.lanes.o = *origins;
            (batch.rules, batch.one_rule) = (*rules, false);
            batch.ruled = false;
            for (i, r) in rules.iter().enumerate() {
                batch.take_rule(i, r);
            }
            return;
        }
        for_lanes(keep, |i| {
            self.push(ShadowRay {
                origin: Vec3::new(origins[0][i], origins[1][i], origins[2][i]),
                dir: Vec3::new(dir[0][i], dir[1][i], dir[2][i]),
                dist: dist[i],
                rule: rules[i],
            })
        });
    }

    /// The next batch, queued with the eight segments along `dir` over `dist`, if `keep`
    /// keeps all eight and the queue ends on a batch boundary; the caller writes their
    /// origins and rules. `None` otherwise (the segments go one by one).
    #[inline(always)]
    fn full_batch(
        &mut self,
        dir: &[[f32; LANES]; 3],
        dist: &[f32; LANES],
        keep: u32,
    ) -> Option<&mut ShadowBatch> {
        if keep != 0xff || !self.len.is_multiple_of(LANES) {
            return None;
        }
        let b = self.len / LANES;
        if b == self.batches.len() {
            self.batches.push(ShadowBatch::empty());
        }
        self.len += LANES;
        let batch = &mut self.batches[b];
        batch.lanes.d = *dir;
        for (end, &d) in batch.lanes.tmax.iter_mut().zip(dist) {
            *end = shadow_end(d);
        }
        batch.lanes.used = 0xff;
        batch.dist = *dist;
        batch.len = LANES;
        Some(batch)
    }

    /// The batches in use, the last one possibly partly filled.
    pub(crate) fn batches_mut(&mut self) -> &mut [ShadowBatch] {
        let n = self.len.div_ceil(LANES);
        &mut self.batches[..n]
    }
}

/// Up to eight rays in lanes (structure of arrays): origins, directions, their safe inverses
/// (obvhs's [`safe_inverse`], as in its single-ray test) and the segment ends; unused lanes
/// end at `-∞`, so no box or primitive ever takes them.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(32))]
pub(crate) struct Lanes {
    /// Origins, one array per axis.
    pub(crate) o: [[f32; LANES]; 3],
    /// Unit directions, one array per axis.
    pub(crate) d: [[f32; LANES]; 3],
    inv: [[f32; LANES]; 3],
    tmax: [f32; LANES],
    /// Lanes in use (bit `i`: lane `i`).
    used: u32,
    /// Bounds of the lanes in use, for the packet's box test ([`children_interval`]).
    bounds: LaneBounds,
}

/// Per-axis bounds of a packet's origins and inverse directions over its lanes in use.
#[derive(Debug, Clone, Copy)]
struct LaneBounds {
    o_lo: Vec3A,
    o_hi: Vec3A,
    inv_lo: Vec3A,
    inv_hi: Vec3A,
}

impl Lanes {
    /// No rays: every lane ends at `-∞`.
    #[inline(always)]
    fn empty() -> Lanes {
        Lanes {
            o: [[0.0; LANES]; 3],
            d: [[1.0; LANES]; 3],
            inv: [[1.0; LANES]; 3],
            tmax: [f32::NEG_INFINITY; LANES],
            used: 0,
            bounds: LaneBounds {
                o_lo: Vec3A::ZERO,
                o_hi: Vec3A::ZERO,
                inv_lo: Vec3A::ONE,
                inv_hi: Vec3A::ONE,
            },
        }
    }

    /// The rays `ray(i) = (origin, direction, tmax)` in lanes `0..n` (`n ≤ 8`), not yet
    /// ready ([`Lanes::finish`]).
    #[inline(always)]
    fn of(n: usize, ray: impl Fn(usize) -> (Vec3, Vec3, f32)) -> Self {
        let mut l = Lanes::empty();
        for i in 0..n {
            let (o, d, tmax) = ray(i);
            l.set(i, o, d, tmax);
        }
        l
    }

    /// Unbounded rays from `origin` along the unit directions of lanes `0..n` of `dirs`
    /// (`n ≤ 8`), not yet ready ([`Lanes::finish`]).
    #[inline(always)]
    pub(crate) fn from_origin(origin: Vec3, dirs: &[[f32; LANES]; 3], n: usize) -> Self {
        debug_assert!(n <= LANES);
        // Lane by lane rather than a fill of the first `n`: the compiler makes that a
        // masked store, which a load of the whole array then waits for.
        let tmax = std::array::from_fn(|i| {
            if i < n {
                f32::INFINITY
            } else {
                f32::NEG_INFINITY
            }
        });
        Lanes {
            o: [[origin.x; LANES], [origin.y; LANES], [origin.z; LANES]],
            d: *dirs,
            tmax,
            used: (1u32 << n) - 1,
            ..Lanes::empty()
        }
    }

    /// The rays `rays` (at most eight) in lanes `0..rays.len()`, not yet ready
    /// ([`Lanes::finish`]).
    #[inline(always)]
    pub(crate) fn of_rays(rays: &[Ray]) -> Self {
        Lanes::of(rays.len(), |i| (rays[i].origin, rays[i].dir, rays[i].tmax))
    }

    /// The ray in lane `i`, as it was set.
    #[inline(always)]
    pub(crate) fn ray_of(&self, i: usize) -> Ray {
        Ray {
            origin: Vec3::new(self.o[0][i], self.o[1][i], self.o[2][i]),
            dir: Vec3::new(self.d[0][i], self.d[1][i], self.d[2][i]),
            tmax: self.tmax[i],
        }
    }

    /// Puts the ray from `o` along `d` up to `tmax` in lane `i`; the lanes in use must
    /// stay `0..n`.
    #[inline(always)]
    fn set(&mut self, i: usize, o: Vec3, d: Vec3, tmax: f32) {
        (self.o[0][i], self.o[1][i], self.o[2][i]) = (o.x, o.y, o.z);
        (self.d[0][i], self.d[1][i], self.d[2][i]) = (d.x, d.y, d.z);
        self.tmax[i] = tmax;
        self.used |= 1 << i;
    }

    /// Readies the lanes set for traversal, and returns their octant: the inverse
    /// directions and the lanes' bounds ([`children_interval`]).
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[cfg(target_arch = "x86_64")]
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn finish(&mut self) -> Octant {
        // SAFETY: AVX2 is enabled.
        unsafe { self.finish_with::<true>() }
    }

    /// [`Lanes::finish`] without the lanes' own inverse directions, for packets whose
    /// boxes are tested with the interval bounds alone (closest hits): when the lanes share
    /// an octant, the bounds of the inverse directions are the inverses of the directions'
    /// bounds (the safe inverse is non-increasing on each side of zero, and so is its
    /// rounding), the same bits as the bounds of the lanes' inverses, for three divisions
    /// instead of 24. Otherwise the bounds of the inverse directions are not set, and the
    /// octant says the lanes are mixed.
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[cfg(target_arch = "x86_64")]
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn finish_bounds(&mut self) -> Octant {
        // SAFETY: AVX2 is enabled.
        unsafe { self.finish_with::<false>() }
    }

    /// [`Lanes::finish`], with the lanes' inverse directions if `LANE_INV`.
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[cfg(target_arch = "x86_64")]
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn finish_with<const LANE_INV: bool>(&mut self) -> Octant {
        use std::arch::x86_64::*;
        let n = self.used.count_ones() as usize;
        debug_assert_eq!(self.used, (1u32 << n) - 1);
        // obvhs's `safe_inverse` in lanes: ±1/ε for |d| ≤ ε (the sign of d), 1/d
        // elsewhere, of d + 0, whose zeros are +0.0, as the octant counts them (see
        // `Scene::walk`). The sign bits of d + 0 give the octant.
        let eps = _mm256_set1_ps(f32::EPSILON);
        let sign = _mm256_set1_ps(-0.0);
        let inverse = |d: __m256| {
            let abs = _mm256_andnot_ps(sign, d);
            // ±1/ε is exact (2²³), so the sign of d on 1/ε is the quotient without a
            // division.
            let steep = _mm256_or_ps(_mm256_and_ps(d, sign), _mm256_set1_ps(1.0 / f32::EPSILON));
            let small = _mm256_cmp_ps::<_CMP_LE_OQ>(abs, eps);
            _mm256_blendv_ps(_mm256_div_ps(_mm256_set1_ps(1.0), d), steep, small)
        };
        let mut negative = [0u32; 3];
        let mut dirs = [[0.0f32; LANES]; 3];
        for (a, neg) in negative.iter_mut().enumerate() {
            // SAFETY: aligned 8-float loads and stores of the lanes' arrays.
            unsafe {
                let d = _mm256_add_ps(_mm256_load_ps(self.d[a].as_ptr()), _mm256_setzero_ps());
                if LANE_INV {
                    _mm256_store_ps(self.inv[a].as_mut_ptr(), inverse(d));
                } else {
                    _mm256_storeu_ps(dirs[a].as_mut_ptr(), d);
                }
                *neg = _mm256_movemask_ps(d) as u32 & self.used;
            }
        }
        debug_assert!(
            !LANE_INV
                || (0..n).all(|i| (0..3).all(|a| {
                    let (lane, single) = (self.inv[a][i], safe_inverse(self.d[a][i] + 0.0));
                    lane == single || (lane.is_nan() && single.is_nan())
                }))
        );
        // The bounds over the lanes in use: the others take lane 0's values.
        // SAFETY: aligned 8-float loads of the lanes' arrays; AVX2 is enabled.
        let unused = unsafe { lane_mask(!self.used & 0xff) };
        let bounds = |v: &[[f32; LANES]; 3]| {
            let (mut lo, mut hi) = ([0.0f32; 3], [0.0f32; 3]);
            for a in 0..3 {
                // SAFETY: as above.
                unsafe {
                    let x = _mm256_loadu_ps(v[a].as_ptr());
                    let x = _mm256_blendv_ps(x, _mm256_set1_ps(v[a][0]), unused);
                    (lo[a], hi[a]) = (
                        reduce(x, |a, b| _mm_min_ps(a, b)),
                        reduce(x, |a, b| _mm_max_ps(a, b)),
                    );
                }
            }
            (Vec3A::from(lo), Vec3A::from(hi))
        };
        let common = negative.iter().all(|&m| m == 0 || m == self.used);
        // Lanes that share one origin (a camera packet, an area light's pass) have it as
        // their bounds, without the reductions.
        // SAFETY: aligned 8-float loads of the lanes' arrays; AVX2 is enabled.
        let one_origin = unsafe {
            let same = |a: usize| {
                let x = _mm256_loadu_ps(self.o[a].as_ptr());
                _mm256_cmp_ps::<_CMP_EQ_OQ>(x, _mm256_set1_ps(self.o[a][0]))
            };
            let all = _mm256_and_ps(_mm256_and_ps(same(0), same(1)), same(2));
            _mm256_movemask_ps(_mm256_or_ps(all, unused)) == 0xff
        };
        let (o_lo, o_hi) = if one_origin {
            let o = Vec3A::new(self.o[0][0], self.o[1][0], self.o[2][0]);
            (o, o)
        } else {
            bounds(&self.o)
        };
        let (inv_lo, inv_hi) = if LANE_INV {
            bounds(&self.inv)
        } else if common {
            // One division for both ends: the inverse of the largest direction is the
            // smallest inverse.
            let (d_lo, d_hi) = bounds(&dirs);
            let ends = _mm256_setr_ps(d_hi.x, d_hi.y, d_hi.z, 1.0, d_lo.x, d_lo.y, d_lo.z, 1.0);
            let mut inv = [0.0f32; LANES];
            // SAFETY: an 8-float store into an array.
            unsafe { _mm256_storeu_ps(inv.as_mut_ptr(), inverse(ends)) };
            (
                Vec3A::new(inv[0], inv[1], inv[2]),
                Vec3A::new(inv[4], inv[5], inv[6]),
            )
        } else {
            (Vec3A::ZERO, Vec3A::ZERO)
        };
        debug_assert!(
            LANE_INV || !common || {
                let lanes = || (0..n).map(|i| [0, 1, 2].map(|a| safe_inverse(self.d[a][i] + 0.0)));
                let lo = lanes().fold([f32::INFINITY; 3], |m, v| [0, 1, 2].map(|a| m[a].min(v[a])));
                let hi = lanes().fold([f32::NEG_INFINITY; 3], |m, v| {
                    [0, 1, 2].map(|a| m[a].max(v[a]))
                });
                let finite = lo.iter().chain(&hi).all(|v| v.is_finite());
                !finite || (Vec3A::from(lo) == inv_lo && Vec3A::from(hi) == inv_hi)
            }
        );
        self.bounds = LaneBounds {
            o_lo,
            o_hi,
            inv_lo,
            inv_hi,
        };
        // Lane 0's octant, common if every axis has one sign in the lanes in use.
        Octant {
            code: octant_code([0, 1, 2].map(|a| negative[a] & 1 == 1)),
            common,
            // Finite bounds have a finite sum (scene extents and inverse directions are
            // far below overflow).
            finite: (o_lo + o_hi + inv_lo + inv_hi).is_finite_mask().all(),
        }
    }

    /// Origin and direction of lane `i`.
    #[inline(always)]
    fn ray(&self, i: usize) -> (Vec3A, Vec3A) {
        (
            Vec3A::new(self.o[0][i], self.o[1][i], self.o[2][i]),
            Vec3A::new(self.d[0][i], self.d[1][i], self.d[2][i]),
        )
    }
}

/// The direction octant of a packet.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Octant {
    /// The octant code (`octant_inv4`) of lane 0.
    code: u32,
    /// True if every lane in use has that octant.
    common: bool,
    /// True if the packet's bounds are finite. A lane with an infinite or NaN origin or
    /// direction makes them infinite or NaN (or drops out of them: the lane's own tests
    /// then find nothing, as the ray alone finds nothing); such packets go ray by ray.
    finite: bool,
}

/// Calls `f(i)` for the set bits `i` of `bits`, lowest first.
#[inline(always)]
pub(crate) fn for_lanes(mut bits: u32, mut f: impl FnMut(usize)) {
    while bits != 0 {
        f(bits.trailing_zeros() as usize);
        bits &= bits - 1;
    }
}

/// The closest hits of a packet's lanes: lane `i` meets primitive `id[i]` (`u32::MAX`:
/// none) at ray parameter `t[i]`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PacketHits {
    /// Primitives hit (`u32::MAX`: none).
    pub(crate) id: [u32; LANES],
    /// Ray parameters of the hits.
    pub(crate) t: [f32; LANES],
}

impl PacketHits {
    /// Lane `i`'s hit: its primitive and ray parameter.
    #[inline(always)]
    pub(crate) fn get(&self, i: usize) -> Option<(usize, f32)> {
        (self.id[i] != u32::MAX).then_some((self.id[i] as usize, self.t[i]))
    }
}

impl Scene {
    /// The closest hits of up to eight rays, as [`Scene::intersect_with`] would find them
    /// one by one in a scene without filters: `out[i]` is ray `i`'s primitive and ray
    /// parameter. Rays of one direction octant are traced as one packet.
    pub(crate) fn closest_hits(
        &self,
        q: &mut RayQuery,
        rays: &[Ray],
        out: &mut [Option<(usize, f32)>],
    ) {
        debug_assert!(rays.len() <= LANES && out.len() >= rays.len());
        self.closest_hits_of(q, &mut Lanes::of_rays(rays), rays.len(), out);
    }

    /// [`Scene::closest_hits`] of the rays in lanes `0..n` of `lanes` (not yet ready;
    /// [`Lanes::finish`] readies them).
    pub(crate) fn closest_hits_of(
        &self,
        q: &mut RayQuery,
        lanes: &mut Lanes,
        n: usize,
        out: &mut [Option<(usize, f32)>],
    ) {
        debug_assert!(n <= LANES && out.len() >= n);
        let hits = self.closest_hits_in_lanes(q, lanes, n);
        for (i, o) in out.iter_mut().enumerate().take(n) {
            *o = hits.get(i);
        }
    }

    /// [`Scene::closest_hits_of`] as lanes: the hits of the rays in lanes `0..n`, none in
    /// the lanes past them.
    pub(crate) fn closest_hits_in_lanes(
        &self,
        q: &mut RayQuery,
        lanes: &mut Lanes,
        n: usize,
    ) -> PacketHits {
        debug_assert!(n <= LANES);
        let mut hits = PacketHits {
            id: [u32::MAX; LANES],
            t: [f32::INFINITY; LANES],
        };
        #[cfg(target_arch = "x86_64")]
        if self.packets_for(n) {
            // SAFETY: `wide` (checked by `packets_for`) is set only when the CPU has AVX2,
            // POPCNT, LZCNT and BMI1.
            let oct = unsafe { lanes.finish_bounds() };
            return self.hits_of_ready(q, lanes, oct, n);
        }
        for i in 0..n {
            if let Some((id, t)) = self.closest_hit_any(q, &lanes.ray_of(i)) {
                (hits.id[i], hits.t[i]) = (id as u32, t);
            }
        }
        hits
    }

    /// [`Scene::closest_hits_in_lanes`] of lanes readied by [`Lanes::finish_bounds`] (on
    /// a CPU with the wide tests, [`Scene::packets_for`]) with octant `oct`: as one packet
    /// if their octant is common and their bounds finite, else ray by ray.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn hits_of_ready(&self, q: &mut RayQuery, lanes: &Lanes, oct: Octant, n: usize) -> PacketHits {
        let mut hits = PacketHits {
            id: [u32::MAX; LANES],
            t: [f32::INFINITY; LANES],
        };
        if oct.common && oct.finite {
            // SAFETY: `wide` is set (the caller's `packets_for`) only when the CPU has
            // AVX2, FMA, POPCNT, LZCNT and BMI1.
            hits.t = unsafe { self.closest_packet_avx2(q, lanes, oct.code, &mut hits.id) };
            hits.id[n..].fill(u32::MAX);
            return hits;
        }
        for i in 0..n {
            if let Some((id, t)) = self.closest_hit_any(q, &lanes.ray_of(i)) {
                (hits.id[i], hits.t[i]) = (id as u32, t);
            }
        }
        hits
    }

    /// [`Scene::closest_hits_in_lanes`] of two packets, `pair[j]` with its rays in lanes
    /// `0..n[j]`: when both are packets of one direction octant (the sixteen camera rays of
    /// a pixel), they walk the BVH once ([`Scene::closest_pair_avx2`]), with the same
    /// hits.
    pub(crate) fn closest_hits_in_pair(
        &self,
        q: &mut RayQuery,
        pair: [&mut Lanes; 2],
        n: [usize; 2],
    ) -> [PacketHits; 2] {
        let [a, b] = pair;
        #[cfg(target_arch = "x86_64")]
        if self.packets_for(n[0]) && self.packets_for(n[1]) {
            // SAFETY: `wide` (checked by `packets_for`) is set only when the CPU has AVX2,
            // POPCNT, LZCNT and BMI1.
            let (oa, ob) = unsafe { (a.finish_bounds(), b.finish_bounds()) };
            let ready = |o: Octant| o.common && o.finite;
            if ready(oa) && ready(ob) && oa.code == ob.code {
                let mut ids = [[u32::MAX; LANES]; 2];
                // SAFETY: as above; both packets are ready, of octant `oa.code`.
                let t = unsafe { self.closest_pair_avx2(q, [a, b], oa.code, &mut ids) };
                let mut hits = [0, 1].map(|j| PacketHits {
                    id: ids[j],
                    t: t[j],
                });
                for j in 0..2 {
                    hits[j].id[n[j]..].fill(u32::MAX);
                }
                return hits;
            }
            return [
                self.hits_of_ready(q, a, oa, n[0]),
                self.hits_of_ready(q, b, ob, n[1]),
            ];
        }
        [
            self.closest_hits_in_lanes(q, a, n[0]),
            self.closest_hits_in_lanes(q, b, n[1]),
        ]
    }

    /// The closest surface hits of up to eight rays, as [`Scene::intersect_with`] for each
    /// ray: in a scene without pass-through filters, rays of one direction octant are
    /// traced as one packet, with the same results.
    ///
    /// # Panics
    /// If there are more than eight rays or fewer places in `out` than rays.
    pub fn intersect_packet(
        &self,
        q: &mut RayQuery,
        rays: &[Ray],
        out: &mut [Option<super::Interaction>],
    ) {
        assert!(
            rays.len() <= LANES && out.len() >= rays.len(),
            "at most eight rays, and room for their hits"
        );
        if self.has_filters {
            for (ray, o) in rays.iter().zip(out.iter_mut()) {
                *o = self.intersect_with(q, ray);
            }
            return;
        }
        let mut hits = [None; LANES];
        self.closest_hits(q, rays, &mut hits);
        for i in 0..rays.len() {
            out[i] = hits[i].map(|(id, t)| self.surface(&rays[i], id, t));
        }
    }

    /// Which of up to eight shadow segments nothing opaque blocks (bit `i` for `rays[i]`),
    /// as [`Scene::shadow_ray_from`] for each: segments of one direction octant are traced
    /// as one packet, which stops once every segment is blocked.
    ///
    /// # Panics
    /// If there are more than eight rays.
    pub fn unblocked_packet(&self, q: &mut RayQuery, rays: &[ShadowRay]) -> u32 {
        assert!(rays.len() <= LANES, "at most eight shadow rays");
        let mut batch = ShadowBatch::empty();
        for r in rays {
            batch.push(r);
        }
        self.unblocked_batch(q, &mut batch)
    }

    /// Which segments of `batch` nothing opaque blocks (bit `i` for segment `i`), as
    /// [`Scene::unblocked_packet`] for its segments.
    pub(crate) fn unblocked_batch(&self, q: &mut RayQuery, batch: &mut ShadowBatch) -> u32 {
        let mut free = 0;
        self.unblocked_batches(q, std::slice::from_mut(batch), |_, bits| free = bits);
        free
    }

    /// [`Scene::unblocked_batch`] of each of `batches`, given to `free(k, bits)` for batch
    /// `k`: runs of up to [`GROUP`] consecutive batches of one octant (the sixteen samples
    /// of an area light from one shading point, two batches, and those of the next shading
    /// points of the pixel, whose origins are close) walk the BVH once, each child box
    /// taking the interval test of their union and then the lane tests of each
    /// ([`Scene::unblocked_group_avx2`]), with the same answers.
    pub(crate) fn unblocked_batches(
        &self,
        q: &mut RayQuery,
        batches: &mut [ShadowBatch],
        mut free: impl FnMut(usize, u32),
    ) {
        // Batches ready for the packet tracer, of one common octant, waiting for the rest
        // of their run.
        #[cfg(target_arch = "x86_64")]
        let (mut held, mut n_held) = ([0usize; GROUP], 0usize);
        #[cfg(target_arch = "x86_64")]
        let mut held_oct = 0u32;
        for k in 0..batches.len() {
            #[cfg(target_arch = "x86_64")]
            if self.packets_for_shadows(&batches[k]) {
                // SAFETY: `wide` (checked by `packets_for`) is set only when the CPU has
                // AVX2, FMA, POPCNT, LZCNT and BMI1.
                let oct = unsafe { batches[k].lanes.finish() };
                let joins = oct.finite && oct.common && (n_held == 0 || held_oct == oct.code);
                if !joins || n_held == GROUP {
                    // SAFETY: as above; the held batches are ready, of octant `held_oct`.
                    unsafe { self.unblocked_run(q, batches, &held[..n_held], held_oct, &mut free) };
                    n_held = 0;
                }
                if oct.finite && oct.common {
                    (held[n_held], held_oct) = (k, oct.code);
                    n_held += 1;
                } else if oct.finite {
                    // SAFETY: as above; batch `k` is ready, of mixed octants.
                    free(k, unsafe { self.unblocked_lanes(q, &batches[k], oct) });
                } else {
                    free(k, self.unblocked_one_by_one(q, &batches[k]));
                }
                continue;
            }
            #[cfg(target_arch = "x86_64")]
            if n_held > 0 {
                // SAFETY: batches are held only where `packets_for_shadows` found `wide`
                // set, which it is only when the CPU has AVX2, FMA, POPCNT, LZCNT and BMI1.
                unsafe { self.unblocked_run(q, batches, &held[..n_held], held_oct, &mut free) };
                n_held = 0;
            }
            free(k, self.unblocked_one_by_one(q, &batches[k]));
        }
        #[cfg(target_arch = "x86_64")]
        if n_held > 0 {
            // SAFETY: as above.
            unsafe { self.unblocked_run(q, batches, &held[..n_held], held_oct, &mut free) };
        }
    }

    /// The batches `run` of `batches` (ready, of the common octant `oct`, at most
    /// [`GROUP`]), each answer given to `free(k, bits)` for batch `k`: one alone, more in
    /// one walk ([`Scene::unblocked_group_avx2`]; two as two, more padded with empty
    /// batches to [`GROUP`]).
    ///
    /// # Safety
    /// The CPU must support AVX2, FMA, POPCNT, LZCNT and BMI1 ([`super::wide_node_test`]).
    #[cfg(target_arch = "x86_64")]
    #[inline]
    unsafe fn unblocked_run(
        &self,
        q: &mut RayQuery,
        batches: &[ShadowBatch],
        run: &[usize],
        oct: u32,
        free: &mut impl FnMut(usize, u32),
    ) {
        // SAFETY (all blocks): the caller's guarantees.
        match *run {
            [] => {}
            [k] => {
                let octant = Octant {
                    code: oct,
                    common: true,
                    finite: true,
                };
                free(k, unsafe { self.unblocked_lanes(q, &batches[k], octant) });
            }
            [a, b] => {
                let group = [&batches[a], &batches[b]];
                let answers = unsafe { self.unblocked_group_avx2::<2, 2>(q, group, oct) };
                free(a, answers[0]);
                free(b, answers[1]);
            }
            _ => {
                let empty = ShadowBatch::empty();
                let group: [&ShadowBatch; GROUP] =
                    std::array::from_fn(|j| run.get(j).map_or(&empty, |&k| &batches[k]));
                let answers = unsafe { self.unblocked_group_avx2::<GROUP, 3>(q, group, oct) };
                for (&k, &bits) in run.iter().zip(&answers) {
                    free(k, bits);
                }
            }
        }
    }

    /// True if the segments of `batch` are worth a packet: no filters to record, and
    /// [`Scene::packets_for`].
    #[inline]
    fn packets_for_shadows(&self, batch: &ShadowBatch) -> bool {
        !self.has_filters && self.packets_for(batch.len)
    }

    /// [`Scene::unblocked_batch`] ray by ray.
    fn unblocked_one_by_one(&self, q: &mut RayQuery, batch: &ShadowBatch) -> u32 {
        let mut filters = Vec::new();
        let mut free = 0;
        for i in 0..batch.len {
            let (o, d) = batch.lanes.ray(i);
            let (rule, dist) = (batch.rule(i), batch.dist[i]);
            if self.shadow_ray_from(q, rule, o.into(), d.into(), dist, &mut filters) {
                free |= 1 << i;
            }
        }
        free
    }

    /// [`Scene::unblocked_batch`] for a batch ready in lanes ([`Lanes::finish`]), of
    /// octant `oct`.
    ///
    /// # Safety
    /// The CPU must support AVX2, FMA, POPCNT, LZCNT and BMI1 ([`super::wide_node_test`]).
    #[cfg(target_arch = "x86_64")]
    #[inline]
    unsafe fn unblocked_lanes(&self, q: &mut RayQuery, batch: &ShadowBatch, oct: Octant) -> u32 {
        // SAFETY: the caller's guarantee.
        unsafe {
            if oct.common {
                self.unblocked_packet_avx2::<false>(q, batch, oct.code)
            } else {
                // Mixed octants (an area light straight above the point): the child order
                // of the first ray's octant, each lane's own slab planes.
                self.unblocked_packet_avx2::<true>(q, batch, oct.code)
            }
        }
    }

    /// True if `n` rays are worth a packet here: more than one ray, the AVX2 tests, and a
    /// BVH to walk.
    #[inline]
    fn packets_for(&self, n: usize) -> bool {
        self.wide && n > 1 && !self.prims.is_empty() && !self.bvh.nodes.is_empty()
    }

    /// The closest hit of one ray (primitive, ray parameter), pass-through filters
    /// included.
    fn closest_hit_any(&self, q: &mut RayQuery, ray: &Ray) -> Option<(usize, f32)> {
        #[cfg(target_arch = "x86_64")]
        if self.wide {
            // SAFETY: `wide` is set only when the CPU has AVX2, FMA, POPCNT, LZCNT and BMI1.
            return unsafe { self.closest_hit_avx2(q, ray) };
        }
        self.closest_hit::<false>(q, ray)
    }

    /// Closest hits of a packet of octant `oct`: per lane the primitive (`ids`, `u32::MAX`
    /// for none) and the ray parameter (returned).
    ///
    /// # Safety
    /// The CPU must support AVX2, FMA, POPCNT, LZCNT and BMI1 ([`super::wide_node_test`]).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma,popcnt,lzcnt,bmi1")]
    unsafe fn closest_packet_avx2(
        &self,
        q: &mut RayQuery,
        lanes: &Lanes,
        oct: u32,
        ids: &mut [u32; LANES],
    ) -> [f32; LANES] {
        use std::arch::x86_64::*;
        // SAFETY (all blocks): AVX2 is enabled; loads and stores of 8 floats from and to
        // 32-byte aligned or local arrays.
        let mut tmax = unsafe { _mm256_load_ps(lanes.tmax.as_ptr()) };
        // The lanes' primitives as the bits of eight floats, blended like their `tmax`.
        let mut found = unsafe { _mm256_loadu_ps(ids.as_ptr().cast()) };
        let leaf = |base, bits, node, tmax: &mut __m256| unsafe {
            let mut state = [(*tmax, found)];
            self.leaf_closest(base, bits, node, [lanes], &mut state);
            (*tmax, found) = state[0];
            false
        };
        unsafe { self.walk_packet::<false, false>(q, lanes, oct, &mut tmax, leaf) };
        let mut out = [0.0f32; LANES];
        unsafe {
            _mm256_storeu_ps(out.as_mut_ptr(), tmax);
            _mm256_storeu_ps(ids.as_mut_ptr().cast(), found);
        }
        out
    }

    /// Closest hits of two packets of octant `oct` in one walk (as
    /// [`Scene::closest_packet_avx2`] for each, and with the same hits): a child box is
    /// visited if the interval test of the union of both packets' bounds keeps it, and its
    /// leaves are tested against both packets, each lowering its own `tmax`. Two packets
    /// from one origin whose rays are close (a pixel's sixteen camera rays) visit nearly
    /// the same boxes, which one walk then visits once.
    ///
    /// # Safety
    /// The CPU must support AVX2, FMA, POPCNT, LZCNT and BMI1 ([`super::wide_node_test`]).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma,popcnt,lzcnt,bmi1")]
    unsafe fn closest_pair_avx2(
        &self,
        q: &mut RayQuery,
        pair: [&Lanes; 2],
        oct: u32,
        ids: &mut [[u32; LANES]; 2],
    ) -> [[f32; LANES]; 2] {
        use std::arch::x86_64::*;
        let (ba, bb) = (&pair[0].bounds, &pair[1].bounds);
        let bounds = LaneBounds {
            o_lo: ba.o_lo.min(bb.o_lo),
            o_hi: ba.o_hi.max(bb.o_hi),
            inv_lo: ba.inv_lo.min(bb.inv_lo),
            inv_hi: ba.inv_hi.max(bb.inv_hi),
        };
        // Per packet: the segment ends and the primitives found (as the bits of floats,
        // blended like the ends).
        // SAFETY (all blocks): AVX2 is enabled; loads and stores of 8 floats from and to
        // 32-byte aligned or local arrays.
        let mut state: [(__m256, __m256); 2] = unsafe {
            [0, 1].map(|j| {
                let tmax = _mm256_load_ps(pair[j].tmax.as_ptr());
                (tmax, _mm256_loadu_ps(ids[j].as_ptr().cast()))
            })
        };
        let hits = |node: &CwBvhNode, s: &[(__m256, __m256); 2]| unsafe {
            let both = _mm256_max_ps(s[0].0, s[1].0);
            let kept = children_interval::<false>(node, &bounds, oct, both);
            super::child_mask(node, kept, oct)
        };
        let leaf = |base, bits, node, s: &mut [(__m256, __m256); 2]| unsafe {
            self.leaf_closest(base, bits, node, pair, s);
            false
        };
        unsafe { self.walk_with(q, oct, &mut state, hits, leaf) };
        let mut out = [[0.0f32; LANES]; 2];
        for ((t, id), (tmax, found)) in out.iter_mut().zip(ids.iter_mut()).zip(state) {
            unsafe {
                _mm256_storeu_ps(t.as_mut_ptr(), tmax);
                _mm256_storeu_ps(id.as_mut_ptr().cast(), found);
            }
        }
        out
    }

    /// A node's leaf primitives `base + k` (set bits `k` of `bits`) against `N` closest-hit
    /// packets ([`Scene::leaf_packets`]): each primitive's hits lower their lanes' `tmax` to
    /// the hits' ray parameters and put the primitive in their lanes of `found` (as the
    /// bits of floats); `state[j]` is packet `j`'s `(tmax, found)`.
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    unsafe fn leaf_closest<const N: usize>(
        &self,
        base: u32,
        bits: u32,
        node: u32,
        packets: [&Lanes; N],
        state: &mut [(std::arch::x86_64::__m256, std::arch::x86_64::__m256); N],
    ) {
        let packets = packets.map(|lanes| (lanes, [u32::MAX; 2]));
        // SAFETY: the caller's AVX2.
        unsafe { self.leaf_packets(base, bits, node, packets, &mut ClosestHits(state)) };
    }

    /// The unblocked lanes of a shadow batch's packet (a bit per lane in use), with each
    /// lane's rule ([`ShadowBatch::rule`]) applied to its hits when the batch is `ruled`
    /// (some lane has a near-origin rule, or the lanes' exempt objects differ), the
    /// primitives of the objects exempt for every lane not tested: of octant `oct`, or
    /// with `MIXED` of any octants, visited in the child order of `oct`.
    ///
    /// # Safety
    /// The CPU must support AVX2, FMA, POPCNT, LZCNT and BMI1 ([`super::wide_node_test`]).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma,popcnt,lzcnt,bmi1")]
    unsafe fn unblocked_packet_avx2<const MIXED: bool>(
        &self,
        q: &mut RayQuery,
        batch: &ShadowBatch,
        oct: u32,
    ) -> u32 {
        use std::arch::x86_64::*;
        let lanes = &batch.lanes;
        let used = lanes.used;
        let mut blocked = 0u32;
        // SAFETY (all blocks): AVX2 is enabled; loads and stores of 8 floats from and to
        // 32-byte aligned or local arrays.
        let mut tmax = unsafe { _mm256_load_ps(lanes.tmax.as_ptr()) };
        let leaf = |base, bits, node, tmax: &mut __m256| unsafe {
            let mut hits = ShadowHits {
                group: [batch],
                used: [used],
                tmax: std::array::from_mut(tmax),
                blocked: std::array::from_mut(&mut blocked),
            };
            self.leaf_packets(base, bits, node, [(lanes, batch.exempt)], &mut hits)
        };
        unsafe { self.walk_packet::<MIXED, true>(q, lanes, oct, &mut tmax, leaf) };
        used & !blocked
    }

    /// The unblocked lanes of `K` shadow packets of octant `oct` (ready, each lane with its
    /// own rule; a packet with no lanes in use is skipped), in one walk: a child box is
    /// visited if the interval test of the union of the packets' bounds keeps it and some
    /// lane of one of them meets it (lane by lane, as [`node_hits_packet`] with `REFINE`,
    /// each packet testing only the boxes no earlier packet's lanes meet), leaves are
    /// tested against the packets not yet blocked, and the walk stops when all are. Each lane gets the answer it gets in its own packet
    /// ([`Scene::unblocked_packet_avx2`]): a hit in its segment blocks it whichever walk
    /// finds it.
    ///
    /// # Safety
    /// The CPU must support AVX2, FMA, POPCNT, LZCNT and BMI1 ([`super::wide_node_test`]).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma,popcnt,lzcnt,bmi1")]
    unsafe fn unblocked_group_avx2<const K: usize, const CALLER: u8>(
        &self,
        q: &mut RayQuery,
        group: [&ShadowBatch; K],
        oct: u32,
    ) -> [u32; K] {
        use std::arch::x86_64::*;
        let used = group.map(|b| b.lanes.used);
        let bounds = group
            .iter()
            .filter(|b| b.lanes.used != 0)
            .map(|b| b.lanes.bounds)
            .reduce(|a, b| LaneBounds {
                o_lo: a.o_lo.min(b.o_lo),
                o_hi: a.o_hi.max(b.o_hi),
                inv_lo: a.inv_lo.min(b.inv_lo),
                inv_hi: a.inv_hi.max(b.inv_hi),
            })
            .unwrap_or(group[0].lanes.bounds);
        // SAFETY (all blocks): AVX2 is enabled; aligned loads of the lanes' arrays.
        let tmax = group.map(|b| unsafe { _mm256_load_ps(b.lanes.tmax.as_ptr()) });
        // Per packet: the segment ends (−∞ once blocked) and the blocked lanes.
        let mut state = (tmax, [0u32; K]);
        let hits = |node: &CwBvhNode, s: &([__m256; K], [u32; K])| unsafe {
            let all = s.0[1..].iter().fold(s.0[0], |m, &t| _mm256_max_ps(m, t));
            let kept = children_interval::<false>(node, &bounds, oct, all);
            let candidates = _mm256_movemask_ps(kept) as u32 & occupied(node);
            if candidates == 0 {
                return 0;
            }
            // A child that a lane of an earlier packet meets is visited whatever the later
            // packets' lanes do: each tests only the rest.
            let (mut met, mut left) = (0, candidates);
            for j in 0..K {
                if left != 0 && s.1[j] & used[j] != used[j] {
                    met |=
                        children_lanes::<false, CALLER>(node, &group[j].lanes, oct, s.0[j], left);
                    left = candidates & !met;
                }
            }
            super::child_mask(node, lane_mask(met), oct)
        };
        let packets = group.map(|b| (&b.lanes, b.exempt));
        let leaf = |base, bits, node, state: &mut ([__m256; K], [u32; K])| unsafe {
            let (tmax, blocked) = (&mut state.0, &mut state.1);
            let mut hits = ShadowHits {
                group,
                used,
                tmax,
                blocked,
            };
            self.leaf_packets(base, bits, node, packets, &mut hits)
        };
        unsafe { self.walk_with(q, oct, &mut state, hits, leaf) };
        std::array::from_fn(|j| used[j] & !state.1[j])
    }

    /// Blocks the lanes `hit` (all-ones) of a shadow packet whose segments primitive `id`
    /// meets at `t`: with `ruled`, each through its rule `rule(i)` ([`Scene::apply_rule`]).
    /// The blocked lanes join `blocked` and their `tmax` becomes −∞. True when every lane in
    /// use is blocked.
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    unsafe fn block_lanes(
        &self,
        lanes: &Lanes,
        ruled: bool,
        rule: &impl Fn(usize) -> SelfShadow,
        id: usize,
        hit: std::arch::x86_64::__m256,
        t: std::arch::x86_64::__m256,
        tmax: &mut std::arch::x86_64::__m256,
        blocked: &mut u32,
    ) -> bool {
        use std::arch::x86_64::*;
        // SAFETY (all blocks): the caller's AVX2; an 8-float store into a local array.
        let mut m = unsafe { _mm256_movemask_ps(hit) } as u32;
        if m == 0 {
            return false;
        }
        if ruled {
            let mut ts = [0.0f32; LANES];
            unsafe { _mm256_storeu_ps(ts.as_mut_ptr(), t) };
            for_lanes(m, |i| {
                let (o, d) = lanes.ray(i);
                if self.apply_rule(rule(i), id, o, d, ts[i]) >= lanes.tmax[i] {
                    m &= !(1 << i);
                }
            });
        }
        *blocked |= m;
        let ends = unsafe { lane_mask(*blocked) };
        *tmax = unsafe { _mm256_blendv_ps(*tmax, _mm256_set1_ps(f32::NEG_INFINITY), ends) };
        *blocked & lanes.used == lanes.used
    }

    /// CWBVH traversal of a packet in obvhs's child order for the packet's octant `oct`
    /// (as [`Scene::walk`] for one ray): a child is visited if some lane's segment, up to
    /// that lane's `tmax`, meets its box; for each node whose leaf children are met,
    /// `leaf(base, bits, node, tmax)` tests primitives `base + k` (set bits `k` of `bits`)
    /// against the lanes, lowering `tmax`, and returns true to stop. With `MIXED` the
    /// lanes may have any octants; with `REFINE` the boxes the interval test keeps are
    /// tested lane by lane ([`node_hits_packet`]).
    ///
    /// # Safety
    /// The CPU must support AVX2, FMA, POPCNT, LZCNT and BMI1.
    #[cfg(target_arch = "x86_64")]
    #[inline]
    #[target_feature(enable = "avx2,fma,popcnt,lzcnt,bmi1")]
    unsafe fn walk_packet<const MIXED: bool, const REFINE: bool>(
        &self,
        q: &mut RayQuery,
        lanes: &Lanes,
        oct: u32,
        tmax: &mut std::arch::x86_64::__m256,
        leaf: impl FnMut(u32, u32, u32, &mut std::arch::x86_64::__m256) -> bool,
    ) {
        // SAFETY: AVX2 is enabled.
        let hits = |node: &CwBvhNode, tmax: &std::arch::x86_64::__m256| unsafe {
            node_hits_packet::<MIXED, REFINE>(node, lanes, oct, *tmax)
        };
        // SAFETY: as above.
        unsafe { self.walk_with(q, oct, tmax, hits, leaf) }
    }

    /// CWBVH traversal in obvhs's child order for octant `oct`, of whatever rays the
    /// state `s` holds: `hits(node, s)` is the hit mask of a node's children
    /// ([`node_hits_packet`]'s layout), and for each node whose leaf children are met
    /// `leaf(base, bits, node, s)` tests primitives `base + k` (set bits `k` of `bits`),
    /// updating `s`, and returns true to stop.
    ///
    /// # Safety
    /// The CPU must support AVX2, FMA, POPCNT, LZCNT and BMI1.
    #[cfg(target_arch = "x86_64")]
    #[inline]
    #[target_feature(enable = "avx2,fma,popcnt,lzcnt,bmi1")]
    unsafe fn walk_with<S>(
        &self,
        q: &mut RayQuery,
        oct: u32,
        s: &mut S,
        hits: impl Fn(&CwBvhNode, &S) -> u32,
        leaf: impl FnMut(u32, u32, u32, &mut S) -> bool,
    ) {
        crate::accel::walk::walk(&self.bvh.nodes, &mut q.stack, oct, s, hits, leaf);
    }

    /// A node's leaf primitives `base + k` (set bits `k` of `bits`) against `N` packets,
    /// each in the single-ray order (highest `k` first): the triangles from the node's lane
    /// blocks one at a time, each spread over the lanes once and tested against every
    /// packet still open ([`crate::triangles::hit_rays`]), then the spheres and quads
    /// packet by packet, lane by lane, except those of the objects `packets[j].1`.
    /// `hits` holds the packets' segment ends and takes each primitive's hits in
    /// `(T_MIN, end)` ([`LeafHits`]); the leaf (and the walk) stops when it says so.
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    unsafe fn leaf_packets<const N: usize>(
        &self,
        base: u32,
        bits: u32,
        node: u32,
        packets: [(&Lanes, [u32; 2]); N],
        hits: &mut impl LeafHits,
    ) -> bool {
        use std::arch::x86_64::*;
        let others = self.lanes.others(base, bits);
        let mut tris = bits & !others;
        if tris != 0 {
            let block = self.lanes.node_block(node as usize);
            while tris != 0 {
                let k = 31 - tris.leading_zeros();
                tris &= !(1 << k);
                // SAFETY (all blocks): the caller's AVX2.
                let tri = unsafe {
                    self.lanes
                        .triangle((block + k / 8) as usize, (k % 8) as usize)
                };
                for (j, (lanes, _)) in packets.iter().enumerate() {
                    let Some(tmax) = hits.end(j) else {
                        continue;
                    };
                    let (m, t) =
                        unsafe { crate::triangles::hit_rays(&tri, &lanes.o, &lanes.d, tmax) };
                    if unsafe { hits.take(self, j, (base + k) as usize, m, t) } {
                        return true;
                    }
                }
            }
        }
        for (j, (lanes, skip)) in packets.iter().enumerate() {
            let mut rest = others;
            while rest != 0 {
                let k = 31 - rest.leading_zeros();
                rest &= !(1 << k);
                let id = (base + k) as usize;
                if skip.contains(&self.prims[id].object()) {
                    continue;
                }
                let Some(tmax) = hits.end(j) else {
                    break;
                };
                let (met, t) = if let Prim::Quad { quad, .. } = self.prims[id] {
                    let geometry = &self.quads[quad as usize].geometry;
                    unsafe { quad_packet(geometry, lanes, tmax) }
                } else {
                    let mut ends = [0.0f32; LANES];
                    // SAFETY: 8-float stores and loads of local arrays.
                    unsafe { _mm256_storeu_ps(ends.as_mut_ptr(), tmax) };
                    let mut ts = [f32::INFINITY; LANES];
                    for i in 0..LANES {
                        if ends[i] > f32::NEG_INFINITY {
                            let (o, d) = lanes.ray(i);
                            ts[i] = self.prims[id].intersect(&self.quads, o, d, ends[i]);
                        }
                    }
                    let t = unsafe { _mm256_loadu_ps(ts.as_ptr()) };
                    (unsafe { _mm256_cmp_ps::<_CMP_LT_OQ>(t, tmax) }, t)
                };
                if unsafe { hits.take(self, j, id, met, t) } {
                    return true;
                }
            }
        }
        false
    }
}

/// What the hits of a leaf's primitives do to the packets tested against them
/// ([`Scene::leaf_packets`]): closest hits lower their lanes' segment ends
/// ([`ClosestHits`]), shadow hits block their lanes ([`ShadowHits`]).
/// The methods are always inlined, at both of the leaf loop's call sites.
#[cfg(target_arch = "x86_64")]
trait LeafHits {
    /// Packet `j`'s segment ends, `None` once it is done (every lane blocked).
    fn end(&self, j: usize) -> Option<std::arch::x86_64::__m256>;

    /// Takes the hits of primitive `id` in the lanes `hit` (all-ones) of packet `j` at
    /// the ray parameters `t`; true stops the leaf and the walk.
    ///
    /// # Safety
    /// The CPU must support AVX2.
    unsafe fn take(
        &mut self,
        scene: &Scene,
        j: usize,
        id: usize,
        hit: std::arch::x86_64::__m256,
        t: std::arch::x86_64::__m256,
    ) -> bool;
}

/// Closest-hit packets: per packet its segment ends and the primitives found (as the bits
/// of floats), lowered and replaced where a primitive is hit.
#[cfg(target_arch = "x86_64")]
struct ClosestHits<'a, const N: usize>(
    &'a mut [(std::arch::x86_64::__m256, std::arch::x86_64::__m256); N],
);

#[cfg(target_arch = "x86_64")]
impl<const N: usize> LeafHits for ClosestHits<'_, N> {
    #[inline(always)]
    fn end(&self, j: usize) -> Option<std::arch::x86_64::__m256> {
        Some(self.0[j].0)
    }

    #[inline(always)]
    unsafe fn take(
        &mut self,
        _: &Scene,
        j: usize,
        id: usize,
        hit: std::arch::x86_64::__m256,
        t: std::arch::x86_64::__m256,
    ) -> bool {
        use std::arch::x86_64::*;
        let (tmax, found) = &mut self.0[j];
        // SAFETY: the caller's AVX2.
        unsafe {
            *tmax = _mm256_blendv_ps(*tmax, t, hit);
            let id = _mm256_castsi256_ps(_mm256_set1_epi32(id as i32));
            *found = _mm256_blendv_ps(*found, id, hit);
        }
        false
    }
}

/// `K` shadow batches' packets walking together (one, [`Scene::unblocked_packet_avx2`],
/// or a group, [`Scene::unblocked_group_avx2`]): per packet its lanes in use, segment
/// ends (−∞ once blocked) and blocked lanes. The leaf stops when every packet is blocked.
#[cfg(target_arch = "x86_64")]
struct ShadowHits<'a, const K: usize> {
    group: [&'a ShadowBatch; K],
    used: [u32; K],
    tmax: &'a mut [std::arch::x86_64::__m256; K],
    blocked: &'a mut [u32; K],
}

#[cfg(target_arch = "x86_64")]
impl<const K: usize> LeafHits for ShadowHits<'_, K> {
    #[inline(always)]
    fn end(&self, j: usize) -> Option<std::arch::x86_64::__m256> {
        (self.blocked[j] & self.used[j] != self.used[j]).then_some(self.tmax[j])
    }

    #[inline(always)]
    unsafe fn take(
        &mut self,
        scene: &Scene,
        j: usize,
        id: usize,
        hit: std::arch::x86_64::__m256,
        t: std::arch::x86_64::__m256,
    ) -> bool {
        let batch = self.group[j];
        let rule = |i: usize| batch.rule(i);
        let (tmax, blocked) = (&mut self.tmax[j], &mut self.blocked[j]);
        // SAFETY: the caller's AVX2.
        let all = unsafe {
            scene.block_lanes(&batch.lanes, batch.ruled, &rule, id, hit, t, tmax, blocked)
        };
        all && (0..K).all(|j| self.blocked[j] & self.used[j] == self.used[j])
    }
}

/// A quad ([`QuadGeometry::intersect`]) against the eight rays of `lanes`: the lanes hit
/// in `(T_MIN, tmax)` (all-ones) and their ray parameters, each lane computed with the
/// single-ray arithmetic in the same order (dot products summed x + y, then + z).
///
/// # Safety
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
#[inline]
#[target_feature(enable = "avx2")]
unsafe fn quad_packet(
    quad: &QuadGeometry,
    lanes: &Lanes,
    tmax: std::arch::x86_64::__m256,
) -> (std::arch::x86_64::__m256, std::arch::x86_64::__m256) {
    use std::arch::x86_64::*;
    let (mul, sub, add) = (_mm256_mul_ps, _mm256_sub_ps, _mm256_add_ps);
    let s1 = _mm256_set1_ps;
    let dot = |a: [__m256; 3], b: [__m256; 3]| {
        add(add(mul(a[0], b[0]), mul(a[1], b[1])), mul(a[2], b[2]))
    };
    let splat = |v: glam::Vec3A| [s1(v.x), s1(v.y), s1(v.z)];
    // SAFETY: aligned 8-float loads of the lanes' arrays.
    let (o, d) = unsafe {
        let ld = |a: &[f32; LANES]| _mm256_load_ps(a.as_ptr());
        (
            [ld(&lanes.o[0]), ld(&lanes.o[1]), ld(&lanes.o[2])],
            [ld(&lanes.d[0]), ld(&lanes.d[1]), ld(&lanes.d[2])],
        )
    };
    let (n, c) = (splat(quad.n), splat(quad.corner));
    let denom = dot(n, d);
    let to_corner = [sub(c[0], o[0]), sub(c[1], o[1]), sub(c[2], o[2])];
    let t = _mm256_div_ps(dot(n, to_corner), denom);
    let ok = _mm256_and_ps(
        _mm256_cmp_ps::<_CMP_NEQ_OQ>(denom, _mm256_setzero_ps()),
        _mm256_and_ps(
            _mm256_cmp_ps::<_CMP_GT_OQ>(t, s1(T_MIN)),
            _mm256_cmp_ps::<_CMP_LT_OQ>(t, tmax),
        ),
    );
    let p: [__m256; 3] = std::array::from_fn(|a| sub(add(o[a], mul(d[a], t)), c[a]));
    let (u, w) = (dot(p, splat(quad.du)), dot(p, splat(quad.dv)));
    let inside = |x: __m256| {
        _mm256_and_ps(
            _mm256_cmp_ps::<_CMP_GE_OQ>(x, _mm256_setzero_ps()),
            _mm256_cmp_ps::<_CMP_LE_OQ>(x, s1(1.0)),
        )
    };
    (_mm256_and_ps(ok, _mm256_and_ps(inside(u), inside(w))), t)
}

/// The lanes of the set bits of `bits` as an all-ones mask per lane.
///
/// # Safety
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
#[inline]
#[target_feature(enable = "avx2")]
unsafe fn lane_mask(bits: u32) -> std::arch::x86_64::__m256 {
    use std::arch::x86_64::*;
    let lane_bits = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
    let set = _mm256_and_si256(_mm256_set1_epi32(bits as i32), lane_bits);
    _mm256_castsi256_ps(_mm256_cmpeq_epi32(set, lane_bits))
}

use crate::accel::walk::BOX_T_MIN;

/// The hit mask of a CWBVH node's children for a packet (obvhs's layout, as
/// [`super::node_hits_avx2`] for one ray): the children that one interval test finds may
/// meet some lane ([`children_interval`]), and with `REFINE` of those the ones that do
/// ([`children_lanes`]), so every lane's own mask is contained in the packet's, and with
/// `REFINE` their union is it.
///
/// # Safety
/// The CPU must support AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[inline]
#[target_feature(enable = "avx2,fma")]
unsafe fn node_hits_packet<const MIXED: bool, const REFINE: bool>(
    node: &CwBvhNode,
    lanes: &Lanes,
    oct_inv4: u32,
    tmax: std::arch::x86_64::__m256,
) -> u32 {
    use std::arch::x86_64::_mm256_movemask_ps;
    // SAFETY: AVX2 is enabled.
    unsafe {
        let hit = children_interval::<MIXED>(node, &lanes.bounds, oct_inv4, tmax);
        if !REFINE {
            return super::child_mask(node, hit, oct_inv4);
        }
        let candidates = _mm256_movemask_ps(hit) as u32 & occupied(node);
        if candidates == 0 {
            return 0;
        }
        let met = children_lanes::<MIXED, 1>(node, lanes, oct_inv4, tmax, candidates);
        super::child_mask(node, lane_mask(met), oct_inv4)
    }
}

/// Child boxes of a CWBVH node (all-ones in child `c`'s lane) that may meet the segment of some
/// lane, from interval bounds of the lanes (Boulos et al. 2006, "Geometric and arithmetic
/// culling methods for entire ray packets"): one 8-child test for the packet.
///
/// Each slab parameter `t = q·(e·inv) + (p − o)·inv` of the single-ray test is bounded
/// below and above over the lanes by the same operations on the bounds of `o` and `inv`
/// (`q ≥ 0`; the product of two intervals by its four corners), each a fused
/// multiply-add as in the lanes' test. Rounding is monotone, so
/// the bounds hold for the lanes' rounded values too: every child a lane's own test
/// finds is found. With `MIXED` the inverse directions may change sign inside the packet;
/// entry and exit are then bounded by the nearer and farther of both planes' bounds.
///
/// # Safety
/// The CPU must support AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[inline]
#[target_feature(enable = "avx2,fma")]
unsafe fn children_interval<const MIXED: bool>(
    node: &CwBvhNode,
    b: &LaneBounds,
    oct_inv4: u32,
    tmax: std::arch::x86_64::__m256,
) -> std::arch::x86_64::__m256 {
    use std::arch::x86_64::*;
    let ext = node.compute_extent();
    let p = Vec3A::from(node.p);
    let (adj_lo, adj_hi) = (ext * b.inv_lo, ext * b.inv_hi);
    let (x_lo, x_hi) = (p - b.o_hi, p - b.o_lo);
    let (c0, c1, c2, c3) = (
        x_lo * b.inv_lo,
        x_lo * b.inv_hi,
        x_hi * b.inv_lo,
        x_hi * b.inv_hi,
    );
    let org_lo = c0.min(c1).min(c2.min(c3));
    let org_hi = c0.max(c1).max(c2.max(c3));
    let near = near_offsets(oct_inv4);
    // SAFETY: AVX2 is enabled; `widen` reads inside the node.
    unsafe {
        let slab = |axis: usize| {
            let (a_lo, a_hi) = (_mm256_set1_ps(adj_lo[axis]), _mm256_set1_ps(adj_hi[axis]));
            let (o_lo, o_hi) = (_mm256_set1_ps(org_lo[axis]), _mm256_set1_ps(org_hi[axis]));
            let lo = |q: __m256| _mm256_fmadd_ps(q, a_lo, o_lo);
            let hi = |q: __m256| _mm256_fmadd_ps(q, a_hi, o_hi);
            let qn = widen(node, 16 * axis + near[axis]);
            let qf = widen(node, 16 * axis + 8 - near[axis]);
            if MIXED {
                (_mm256_min_ps(lo(qn), lo(qf)), _mm256_max_ps(hi(qn), hi(qf)))
            } else {
                (lo(qn), hi(qf))
            }
        };
        let (tx0, tx1) = slab(0);
        let (ty0, ty1) = slab(1);
        let (tz0, tz1) = slab(2);
        let t0 = _mm256_max_ps(tx0, _mm256_max_ps(ty0, tz0));
        let t1 = _mm256_min_ps(tx1, _mm256_min_ps(ty1, tz1));
        let t0 = _mm256_max_ps(t0, _mm256_set1_ps(BOX_T_MIN));
        let t1 = _mm256_min_ps(t1, _mm256_set1_ps(reduce(tmax, |a, b| _mm_max_ps(a, b))));
        _mm256_cmp_ps::<_CMP_LE_OQ>(t0, t1)
    }
}

/// Of the children `candidates` of a CWBVH node (bit `c` for child `c`), those whose box
/// meets the segment of some lane, up to that lane's `tmax`: each child box is tested
/// against the eight lanes with the single-ray arithmetic of [`super::node_hits_avx2`] in
/// the same order, so a lane meets the boxes it would meet alone.
///
/// With `MIXED` the lanes may lie in other octants than `oct_inv4`, and each lane takes
/// per axis the nearer of the two planes' parameters as entry and the farther as exit:
/// with the same sign of the inverse direction on both sides of the comparison these are
/// the planes its octant picks.
///
/// `CALLER` only tells the copies of its callers apart (1: one packet's walk, 2 and 3: the
/// walks of two and of [`GROUP`] shadow packets, 0: tests): with one call site each, the
/// compiler inlines every walk's copy, which it does not do for one function called from
/// two walks (without it the
/// point-light bunny took 363.2 M instructions, with it 356.4 M; callgrind, docs/BENCHMARKS.md).
///
/// # Safety
/// The CPU must support AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[inline]
#[target_feature(enable = "avx2,fma")]
unsafe fn children_lanes<const MIXED: bool, const CALLER: u8>(
    node: &CwBvhNode,
    lanes: &Lanes,
    oct_inv4: u32,
    tmax: std::arch::x86_64::__m256,
    candidates: u32,
) -> u32 {
    use std::arch::x86_64::*;
    #[repr(C, align(32))]
    struct Widened([[f32; LANES]; 6]);
    let ext = node.compute_extent();
    let p = Vec3A::from(node.p);
    let near = near_offsets(oct_inv4);
    let mut q = Widened([[0.0; LANES]; 6]);
    // SAFETY: aligned stores into `q` and loads of the lanes' arrays; AVX2 is enabled.
    unsafe {
        for (axis, near) in near.into_iter().enumerate() {
            _mm256_store_ps(q.0[2 * axis].as_mut_ptr(), widen(node, 16 * axis + near));
            _mm256_store_ps(
                q.0[2 * axis + 1].as_mut_ptr(),
                widen(node, 16 * axis + 8 - near),
            );
        }
        // Per lane: the ray in the node's quantized frame.
        let ld = |a: &[f32; LANES]| _mm256_load_ps(a.as_ptr());
        let adj = |a: usize, e: f32| _mm256_mul_ps(_mm256_set1_ps(e), ld(&lanes.inv[a]));
        let org = |a: usize, p: f32| {
            _mm256_mul_ps(
                _mm256_sub_ps(_mm256_set1_ps(p), ld(&lanes.o[a])),
                ld(&lanes.inv[a]),
            )
        };
        let (ax, ay, az) = (adj(0, ext.x), adj(1, ext.y), adj(2, ext.z));
        let (ox, oy, oz) = (org(0, p.x), org(1, p.y), org(2, p.z));
        let lo = _mm256_set1_ps(BOX_T_MIN);
        let mut met = 0u32;
        for_lanes(candidates, |c| {
            let t =
                |k: usize, a: __m256, o: __m256| _mm256_fmadd_ps(_mm256_set1_ps(q.0[k][c]), a, o);
            let slab = |a: __m256, b: __m256| {
                if MIXED {
                    (_mm256_min_ps(a, b), _mm256_max_ps(a, b))
                } else {
                    (a, b)
                }
            };
            let (tx0, tx1) = slab(t(0, ax, ox), t(1, ax, ox));
            let (ty0, ty1) = slab(t(2, ay, oy), t(3, ay, oy));
            let (tz0, tz1) = slab(t(4, az, oz), t(5, az, oz));
            let t0 = _mm256_max_ps(tx0, _mm256_max_ps(ty0, tz0));
            let t1 = _mm256_min_ps(tx1, _mm256_min_ps(ty1, tz1));
            let t0 = _mm256_max_ps(t0, lo);
            let t1 = _mm256_min_ps(t1, tmax);
            if _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(t0, t1)) != 0 {
                met |= 1 << c;
            }
        });
        met
    }
}

/// The children of a CWBVH node that exist (bit `c` for child `c`: its metadata byte is
/// not zero).
///
/// # Safety
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
#[inline]
#[target_feature(enable = "avx2")]
unsafe fn occupied(node: &CwBvhNode) -> u32 {
    use std::arch::x86_64::*;
    // SAFETY: an 8-byte load of the node's child metadata.
    let meta = unsafe { _mm_loadl_epi64(node.child_meta.as_ptr().cast()) };
    !(_mm_movemask_epi8(_mm_cmpeq_epi8(meta, _mm_setzero_si128())) as u32) & 0xff
}

/// Byte offsets of a node's near (entry) bounds per axis for the octant code `oct_inv4`
/// (a bit per axis set for non-negative directions); the far ones are the other 8.
#[inline(always)]
fn near_offsets(oct_inv4: u32) -> [usize; 3] {
    [0x04, 0x02, 0x01].map(|b| if oct_inv4 & b != 0 { 0 } else { 8 })
}

/// The eight children's quantized bounds at byte `offset` of the node's bounds, widened to
/// floats.
///
/// # Safety
/// The CPU must support AVX2; `offset` ≤ 40.
#[cfg(target_arch = "x86_64")]
#[inline]
#[target_feature(enable = "avx2")]
unsafe fn widen(node: &CwBvhNode, offset: usize) -> std::arch::x86_64::__m256 {
    use std::arch::x86_64::*;
    debug_assert!(offset <= 40);
    let bytes: *const u8 = (node as *const CwBvhNode).cast();
    // SAFETY: an 8-byte load inside the node (the bounds' offset `CHILD_BOUNDS` is checked
    // against its layout in the parent module); AVX2 is enabled.
    unsafe {
        let b = _mm_loadl_epi64(bytes.add(CHILD_BOUNDS + offset).cast());
        _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(b))
    }
}

/// The eight lanes of `v` reduced by `op` (`_mm_min_ps`: the smallest, `_mm_max_ps`: the
/// largest).
///
/// # Safety
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
#[inline]
#[target_feature(enable = "avx2")]
unsafe fn reduce(
    v: std::arch::x86_64::__m256,
    op: impl Fn(std::arch::x86_64::__m128, std::arch::x86_64::__m128) -> std::arch::x86_64::__m128,
) -> f32 {
    use std::arch::x86_64::*;
    let x = op(_mm256_castps256_ps128(v), _mm256_extractf128_ps::<1>(v));
    let x = op(x, _mm_movehl_ps(x, x));
    _mm_cvtss_f32(op(x, _mm_shuffle_ps::<0b01>(x, x)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Sampler;
    use crate::scene::octant_inv4;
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
}
