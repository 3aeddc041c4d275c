//! The packet node tests: one interval test of a node's eight child boxes against the
//! bounds of a packet's rays, refined lane by lane.

use super::*;
use crate::accel::walk::BOX_T_MIN;

/// The lanes of the set bits of `bits` as an all-ones mask per lane.
///
/// # Safety
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
#[inline]
#[target_feature(enable = "avx2")]
pub(super) unsafe fn lane_mask(bits: u32) -> std::arch::x86_64::__m256 {
    use std::arch::x86_64::*;
    let lane_bits = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
    let set = _mm256_and_si256(_mm256_set1_epi32(bits as i32), lane_bits);
    _mm256_castsi256_ps(_mm256_cmpeq_epi32(set, lane_bits))
}

/// The hit mask of a CWBVH node's children for a packet (obvhs's layout, as
/// [`crate::accel::node::node_hits_avx2`] for one ray): the children that one interval test finds may
/// meet some lane ([`children_interval`]), and with `REFINE` of those the ones that do
/// ([`children_lanes`]), so every lane's own mask is contained in the packet's, and with
/// `REFINE` their union is it.
///
/// # Safety
/// The CPU must support AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[inline]
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn node_hits_packet<const MIXED: bool, const REFINE: bool>(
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
            return crate::accel::node::child_mask(node, hit, oct_inv4);
        }
        let candidates = _mm256_movemask_ps(hit) as u32 & occupied(node);
        if candidates == 0 {
            return 0;
        }
        let met = children_lanes::<MIXED, 1>(node, lanes, oct_inv4, tmax, candidates);
        crate::accel::node::child_mask(node, lane_mask(met), oct_inv4)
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
pub(super) unsafe fn children_interval<const MIXED: bool>(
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
/// against the eight lanes with the single-ray arithmetic of [`crate::accel::node::node_hits_avx2`] in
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
pub(super) unsafe fn children_lanes<const MIXED: bool, const CALLER: u8>(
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
pub(super) unsafe fn occupied(node: &CwBvhNode) -> u32 {
    use std::arch::x86_64::*;
    // SAFETY: an 8-byte load of the node's child metadata.
    let meta = unsafe { _mm_loadl_epi64(node.child_meta.as_ptr().cast()) };
    !(_mm_movemask_epi8(_mm_cmpeq_epi8(meta, _mm_setzero_si128())) as u32) & 0xff
}

/// Byte offsets of a node's near (entry) bounds per axis for the octant code `oct_inv4`
/// (a bit per axis set for non-negative directions); the far ones are the other 8.
#[inline(always)]
pub(super) fn near_offsets(oct_inv4: u32) -> [usize; 3] {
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
pub(super) unsafe fn widen(node: &CwBvhNode, offset: usize) -> std::arch::x86_64::__m256 {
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
pub(super) unsafe fn reduce(
    v: std::arch::x86_64::__m256,
    op: impl Fn(std::arch::x86_64::__m128, std::arch::x86_64::__m128) -> std::arch::x86_64::__m128,
) -> f32 {
    use std::arch::x86_64::*;
    let x = op(_mm256_castps256_ps128(v), _mm256_extractf128_ps::<1>(v));
    let x = op(x, _mm_movehl_ps(x, x));
    _mm_cvtss_f32(op(x, _mm_shuffle_ps::<0b01>(x, x)))
}
