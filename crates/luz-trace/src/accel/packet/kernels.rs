//! The packet walks' kernels: closest-hit and shadow packets through the CWBVH
//! ([`crate::accel::walk::walk`]), and the leaf tests that take their hits lane by lane.

use super::*;

impl Scene {
    /// Closest hits of a packet of octant `oct`: per lane the primitive (`ids`, `u32::MAX`
    /// for none) and the ray parameter (returned).
    ///
    /// # Safety
    /// The CPU must support AVX2, FMA, POPCNT, LZCNT and BMI1 ([`crate::accel::simd::avx2`]).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma,popcnt,lzcnt,bmi1")]
    pub(super) unsafe fn closest_packet_avx2(
        &self,
        q: &mut RayQuery,
        lanes: &Lanes,
        oct: u32,
        ids: &mut [u32; LANES],
    ) -> [f32; LANES] {
        use std::arch::x86_64::*;
        // SAFETY: AVX2 is enabled; loads and stores of 8 floats from and to
        // 32-byte aligned or local arrays.
        // SAFETY: AVX2 is enabled; loads and stores of 8 floats from and to 32-byte aligned or local arrays.
        let mut tmax = unsafe { _mm256_load_ps(lanes.tmax.as_ptr()) };
        // The lanes' primitives as the bits of eight floats, blended like their `tmax`.
        // SAFETY: AVX2 is enabled; loads and stores of 8 floats from and to 32-byte aligned or local arrays.
        let mut found = unsafe { _mm256_loadu_ps(ids.as_ptr().cast()) };
        // SAFETY: AVX2 is enabled; loads and stores of 8 floats from and to 32-byte aligned or local arrays.
        let leaf = |base, bits, node, tmax: &mut __m256| unsafe {
            let mut state = [(*tmax, found)];
            self.leaf_closest(base, bits, node, [lanes], &mut state);
            (*tmax, found) = state[0];
            false
        };
        // SAFETY: AVX2 is enabled; loads and stores of 8 floats from and to 32-byte aligned or local arrays.
        unsafe { self.walk_packet::<false, false>(q, lanes, oct, &mut tmax, leaf) };
        let mut out = [0.0f32; LANES];
        // SAFETY: AVX2 is enabled; loads and stores of 8 floats from and to 32-byte aligned or local arrays.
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
    /// The CPU must support AVX2, FMA, POPCNT, LZCNT and BMI1 ([`crate::accel::simd::avx2`]).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma,popcnt,lzcnt,bmi1")]
    pub(super) unsafe fn closest_pair_avx2(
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
        // SAFETY: AVX2 is enabled; loads and stores of 8 floats from and to
        // 32-byte aligned or local arrays.
        // SAFETY: AVX2 is enabled; loads and stores of 8 floats from and to 32-byte aligned or local arrays.
        let mut state: [(__m256, __m256); 2] = unsafe {
            [0, 1].map(|j| {
                let tmax = _mm256_load_ps(pair[j].tmax.as_ptr());
                (tmax, _mm256_loadu_ps(ids[j].as_ptr().cast()))
            })
        };
        // SAFETY: AVX2 is enabled; loads and stores of 8 floats from and to 32-byte aligned or local arrays.
        let hits = |node: &CwBvhNode, s: &[(__m256, __m256); 2]| unsafe {
            let both = _mm256_max_ps(s[0].0, s[1].0);
            let kept = children_interval::<false>(node, &bounds, oct, both);
            crate::accel::node::child_mask(node, kept, oct)
        };
        // SAFETY: AVX2 is enabled; loads and stores of 8 floats from and to 32-byte aligned or local arrays.
        let leaf = |base, bits, node, s: &mut [(__m256, __m256); 2]| unsafe {
            self.leaf_closest(base, bits, node, pair, s);
            false
        };
        // SAFETY: AVX2 is enabled; loads and stores of 8 floats from and to 32-byte aligned or local arrays.
        unsafe { self.walk_with(q, oct, &mut state, hits, leaf) };
        let mut out = [[0.0f32; LANES]; 2];
        for ((t, id), (tmax, found)) in out.iter_mut().zip(ids.iter_mut()).zip(state) {
            // SAFETY: AVX2 is enabled; loads and stores of 8 floats from and to 32-byte aligned or local arrays.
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
    pub(super) unsafe fn leaf_closest<const N: usize>(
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
    /// The CPU must support AVX2, FMA, POPCNT, LZCNT and BMI1 ([`crate::accel::simd::avx2`]).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma,popcnt,lzcnt,bmi1")]
    pub(super) unsafe fn unblocked_packet_avx2<const MIXED: bool>(
        &self,
        q: &mut RayQuery,
        batch: &ShadowBatch,
        oct: u32,
    ) -> u32 {
        use std::arch::x86_64::*;
        let lanes = &batch.lanes;
        let used = lanes.used;
        let mut blocked = 0u32;
        // SAFETY: AVX2 is enabled; loads and stores of 8 floats from and to
        // 32-byte aligned or local arrays.
        // SAFETY: AVX2 is enabled; loads and stores of 8 floats from and to 32-byte aligned or local arrays.
        let mut tmax = unsafe { _mm256_load_ps(lanes.tmax.as_ptr()) };
        // SAFETY: AVX2 is enabled; loads and stores of 8 floats from and to 32-byte aligned or local arrays.
        let leaf = |base, bits, node, tmax: &mut __m256| unsafe {
            let mut hits = ShadowHits {
                group: [batch],
                used: [used],
                tmax: std::array::from_mut(tmax),
                blocked: std::array::from_mut(&mut blocked),
            };
            self.leaf_packets(base, bits, node, [(lanes, batch.exempt)], &mut hits)
        };
        // SAFETY: AVX2 is enabled; loads and stores of 8 floats from and to 32-byte aligned or local arrays.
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
    /// The CPU must support AVX2, FMA, POPCNT, LZCNT and BMI1 ([`crate::accel::simd::avx2`]).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma,popcnt,lzcnt,bmi1")]
    pub(super) unsafe fn unblocked_group_avx2<const K: usize, const CALLER: u8>(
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
        // SAFETY: AVX2 is enabled; aligned loads of the lanes' arrays.
        let tmax = group.map(|b| unsafe { _mm256_load_ps(b.lanes.tmax.as_ptr()) });
        // Per packet: the segment ends (−∞ once blocked) and the blocked lanes.
        let mut state = (tmax, [0u32; K]);
        // SAFETY: AVX2 is enabled; aligned loads of the lanes' arrays.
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
            crate::accel::node::child_mask(node, lane_mask(met), oct)
        };
        let packets = group.map(|b| (&b.lanes, b.exempt));
        // SAFETY: AVX2 is enabled; aligned loads of the lanes' arrays.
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
        // SAFETY: AVX2 is enabled; aligned loads of the lanes' arrays.
        unsafe { self.walk_with(q, oct, &mut state, hits, leaf) };
        std::array::from_fn(|j| used[j] & !state.1[j])
    }

    /// Blocks the lanes `hit` (all-ones) of a shadow packet whose segments primitive `id`
    /// meets at `t`: when the batch is ruled, each through its rule ([`Scene::apply_rule`]).
    /// The blocked lanes join `blocked` and their `tmax` becomes −∞. True when every lane in
    /// use is blocked.
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    pub(super) unsafe fn block_lanes(
        &self,
        batch: &ShadowBatch,
        id: usize,
        hit: std::arch::x86_64::__m256,
        t: std::arch::x86_64::__m256,
        tmax: &mut std::arch::x86_64::__m256,
        blocked: &mut u32,
    ) -> bool {
        use std::arch::x86_64::*;
        let lanes = &batch.lanes;
        // SAFETY: the caller's AVX2; an 8-float store into a local array.
        let mut m = unsafe { _mm256_movemask_ps(hit) } as u32;
        if m == 0 {
            return false;
        }
        if batch.ruled {
            let mut ts = [0.0f32; LANES];
            // SAFETY: the caller's AVX2; an 8-float store into a local array.
            unsafe { _mm256_storeu_ps(ts.as_mut_ptr(), t) };
            for_lanes(m, |i| {
                let (o, d) = lanes.ray(i);
                if self.apply_rule(batch.rule(i), id, o, d, ts[i]) >= lanes.tmax[i] {
                    m &= !(1 << i);
                }
            });
        }
        *blocked |= m;
        // SAFETY: the caller's AVX2; an 8-float store into a local array.
        let ends = unsafe { lane_mask(*blocked) };
        // SAFETY: the caller's AVX2; an 8-float store into a local array.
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
    pub(super) unsafe fn walk_packet<const MIXED: bool, const REFINE: bool>(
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
    pub(super) unsafe fn walk_with<S>(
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
    pub(super) unsafe fn leaf_packets<const N: usize>(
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
                // SAFETY: the caller's AVX2.
                let tri = unsafe {
                    self.lanes
                        .triangle((block + k / 8) as usize, (k % 8) as usize)
                };
                for (j, (lanes, _)) in packets.iter().enumerate() {
                    let Some(tmax) = hits.end(j) else {
                        continue;
                    };
                    let (m, t) =
                        // SAFETY: the caller's AVX2.
                        unsafe { crate::triangles::hit_rays(&tri, &lanes.o, &lanes.d, tmax) };
                    // SAFETY: the caller's AVX2.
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
                let (met, t) = if let Leaf::Quad { quad, .. } = self.prims[id] {
                    let geometry = &self.quads[quad as usize].geometry;
                    // SAFETY: the caller's AVX2.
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
                    // SAFETY: 8-float stores and loads of local arrays.
                    let t = unsafe { _mm256_loadu_ps(ts.as_ptr()) };
                    // SAFETY: 8-float stores and loads of local arrays.
                    (unsafe { _mm256_cmp_ps::<_CMP_LT_OQ>(t, tmax) }, t)
                };
                // SAFETY: 8-float stores and loads of local arrays.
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
pub(super) trait LeafHits {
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
pub(super) struct ClosestHits<'a, const N: usize>(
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
pub(super) struct ShadowHits<'a, const K: usize> {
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
        let (tmax, blocked) = (&mut self.tmax[j], &mut self.blocked[j]);
        // SAFETY: the caller's AVX2.
        let all = unsafe { scene.block_lanes(batch, id, hit, t, tmax, blocked) };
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
pub(super) unsafe fn quad_packet(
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
