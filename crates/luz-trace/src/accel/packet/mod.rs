//! Eight coherent rays through the BVH at once (theory §8 timings): the samples of one pixel,
//! and the shadow rays of neighbouring shading points, visit nearly the same nodes, so one
//! traversal serves all of them. A node's eight child boxes are first tested once against
//! interval bounds of the packet's rays, which keep every box that some ray meets (Boulos
//! et al. 2006); a shadow packet then tests the kept boxes against the eight rays in the
//! lanes of one AVX2 register, with the single-ray arithmetic ([`crate::accel::node::node_hits_avx2`]).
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

use crate::accel::node::{CHILD_BOUNDS, octant_code};
use crate::ray::Ray;
use crate::scene::{RayQuery, Scene, SelfShadow, shadow_end};
use crate::shape::Leaf;
use crate::shape::{QuadGeometry, T_MIN};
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
    /// The near-origin rule of the surface the ray leaves ([`crate::scene::Interaction::self_shadow`]).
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
        out: &mut [Option<crate::scene::Interaction>],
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
    /// The CPU must support AVX2, FMA, POPCNT, LZCNT and BMI1 ([`crate::accel::simd::avx2`]).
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
        // SAFETY: the caller's guarantees.
        match *run {
            [] => {}
            [k] => {
                let octant = Octant {
                    code: oct,
                    common: true,
                    finite: true,
                };
                // SAFETY: the caller's guarantees.
                free(k, unsafe { self.unblocked_lanes(q, &batches[k], octant) });
            }
            [a, b] => {
                let group = [&batches[a], &batches[b]];
                // SAFETY: the caller's guarantees.
                let answers = unsafe { self.unblocked_group_avx2::<2, 2>(q, group, oct) };
                free(a, answers[0]);
                free(b, answers[1]);
            }
            _ => {
                let empty = ShadowBatch::empty();
                let group: [&ShadowBatch; GROUP] =
                    std::array::from_fn(|j| run.get(j).map_or(&empty, |&k| &batches[k]));
                // SAFETY: the caller's guarantees.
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
    /// The CPU must support AVX2, FMA, POPCNT, LZCNT and BMI1 ([`crate::accel::simd::avx2`]).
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
}

mod kernels;
mod nodes;

use nodes::*;

#[cfg(test)]
mod tests;
