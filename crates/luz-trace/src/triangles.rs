//! The BVH's triangles in 8-lane blocks (structure of arrays per block), so that the
//! triangles of a CWBVH node's leaves are tested against a ray eight at a time (theory §8
//! timings).
//!
//! A CWBVH node's leaf primitives are `base + k`, `k < 24`, of the BVH order (its leaf hit
//! mask has one bit per `k`). Each node with leaves owns up to three consecutive blocks:
//! block `k / 8`, lane `k % 8` holds primitive `base + k`, so the blocks are 32-byte
//! aligned and one pointer reaches every coordinate. The 8-wide test
//! ([`TriangleLanes::hits8`], AVX2) computes Möller–Trumbore
//! ([`crate::shape::intersect_triangle`]) with the same operations in the same order
//! as the scalar test ([`TriangleLanes::hit`]), so both give bit-identical ray parameters
//! and the same hits.

use crate::shape::T_MIN;
use glam::Vec3A;
use obvhs::cwbvh::CwBvh;

/// Eight triangles: `v0.x, v0.y, v0.z, e1.x, e1.y, e1.z, e2.x, e2.y, e2.z`, eight lanes
/// each; a lane that holds no triangle is zero (degenerate: no ray hits it).
#[derive(Debug, Clone, Copy, Default)]
#[repr(C, align(32))]
struct Block([[f32; 8]; 9]);

/// The triangle blocks of every CWBVH node with leaves, and which primitives are not
/// triangles.
#[derive(Debug, Clone, Default)]
pub(crate) struct TriangleLanes {
    blocks: Vec<Block>,
    /// Per node: its first block (`u32::MAX` for nodes without leaves).
    node_block: Vec<u32>,
    /// Bit `i % 64` of word `i / 64`: primitive `i` is not a triangle (a sphere or quad,
    /// tested by its own routine); one word of padding.
    others: Vec<u64>,
}

impl TriangleLanes {
    /// The blocks of the nodes of `bvh` over `n` primitives (BVH order); `tri(i)` gives
    /// primitive `i`'s `(v0, e1, e2)`, or `None` when it is not a triangle.
    pub(crate) fn new(
        bvh: &CwBvh,
        n: usize,
        tri: impl Fn(usize) -> Option<(Vec3A, Vec3A, Vec3A)>,
    ) -> Self {
        let mut others = vec![0u64; n.div_ceil(64) + 1];
        for i in 0..n {
            if tri(i).is_none() {
                others[i / 64] |= 1 << (i % 64);
            }
        }
        let mut blocks = Vec::new();
        let node_block = bvh
            .nodes
            .iter()
            .map(|node| {
                let count = leaf_extent(&node.child_meta);
                if count == 0 {
                    return u32::MAX;
                }
                let first = blocks.len() as u32;
                let base = node.primitive_base_idx as usize;
                for b in 0..count.div_ceil(8) {
                    let mut block = Block::default();
                    for lane in 0..8 {
                        let i = base + 8 * b + lane;
                        if 8 * b + lane >= count || i >= n {
                            continue;
                        }
                        if let Some((v0, e1, e2)) = tri(i) {
                            let v = [v0.x, v0.y, v0.z, e1.x, e1.y, e1.z, e2.x, e2.y, e2.z];
                            for (c, x) in block.0.iter_mut().zip(v) {
                                c[lane] = x;
                            }
                        }
                    }
                    blocks.push(block);
                }
                first
            })
            .collect();
        TriangleLanes {
            blocks,
            node_block,
            others,
        }
    }

    /// The first block of node `node` (meaningful for nodes with leaves).
    #[inline(always)]
    pub(crate) fn node_block(&self, node: usize) -> u32 {
        self.node_block[node]
    }

    /// The bits of `bits` (primitives `base + k`, `k < 24`) that are not triangles.
    #[inline(always)]
    pub(crate) fn others(&self, base: u32, bits: u32) -> u32 {
        let (w, s) = (base as usize / 64, base % 64);
        let lo = self.others[w] >> s;
        let hi = if s > 40 {
            self.others[w + 1] << (64 - s)
        } else {
            0
        };
        (lo | hi) as u32 & bits
    }

    /// Ray parameter of the hit of `o + t·d` in `(T_MIN, tmax)` with the triangle in lane
    /// `lane` of block `block`, or infinity: Möller–Trumbore as in
    /// [`crate::shape::intersect_triangle`].
    #[inline(always)]
    pub(crate) fn hit(&self, block: usize, lane: usize, o: Vec3A, d: Vec3A, tmax: f32) -> f32 {
        let c = &self.blocks[block].0;
        let v0 = Vec3A::new(c[0][lane], c[1][lane], c[2][lane]);
        let e1 = Vec3A::new(c[3][lane], c[4][lane], c[5][lane]);
        let e2 = Vec3A::new(c[6][lane], c[7][lane], c[8][lane]);
        crate::shape::intersect_triangle(v0, e1, e2, o, d, T_MIN, tmax)
            .map_or(f32::INFINITY, |h| h.0)
    }

    /// The eight triangles of block `block` against the ray `o + t·d`: the mask of the
    /// lanes hit in `(T_MIN, tmax)` and the lanes' ray parameters (meaningful where hit).
    /// The same arithmetic as [`TriangleLanes::hit`], lane by lane.
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[cfg(target_arch = "x86_64")]
    #[inline]
    #[target_feature(enable = "avx2")]
    pub(crate) unsafe fn hits8(
        &self,
        block: usize,
        o: Vec3A,
        d: Vec3A,
        tmax: f32,
    ) -> (u32, [f32; 8]) {
        use std::arch::x86_64::*;
        let c = &self.blocks[block].0;
        // SAFETY: aligned 8-lane loads of the block's arrays (32-byte aligned); AVX2 is
        // enabled.
        unsafe {
            let tri = std::array::from_fn(|k| _mm256_load_ps(c[k].as_ptr()));
            let s1 = _mm256_set1_ps;
            let ray = [s1(o.x), s1(o.y), s1(o.z), s1(d.x), s1(d.y), s1(d.z)];
            let (ok, t) = moller_trumbore8(&tri, &ray, s1(tmax));
            let mask = _mm256_movemask_ps(ok) as u32;
            let mut ts = [0.0f32; 8];
            if mask != 0 {
                _mm256_storeu_ps(ts.as_mut_ptr(), t);
            }
            (mask, ts)
        }
    }

    /// The triangle in lane `lane` of block `block` in every lane (`v0`, `e1`, `e2`, as
    /// [`moller_trumbore8`] takes it), to test against several packets ([`hit_rays`]).
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[cfg(target_arch = "x86_64")]
    #[inline]
    #[target_feature(enable = "avx2")]
    pub(crate) unsafe fn triangle(
        &self,
        block: usize,
        lane: usize,
    ) -> [std::arch::x86_64::__m256; 9] {
        let c = &self.blocks[block].0;
        std::array::from_fn(|k| std::arch::x86_64::_mm256_set1_ps(c[k][lane]))
    }
}

/// Triangle `tri` ([`TriangleLanes::triangle`]) against eight rays (origins `o` and
/// directions `d` in lanes, per-lane segment ends `tmax`): the lanes hit in
/// `(T_MIN, tmax)` (all-ones lanes) and their ray parameters, each lane computed as
/// [`TriangleLanes::hit`] computes it for its ray.
///
/// # Safety
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
#[inline]
#[target_feature(enable = "avx2")]
pub(crate) unsafe fn hit_rays(
    tri: &[std::arch::x86_64::__m256; 9],
    o: &[[f32; 8]; 3],
    d: &[[f32; 8]; 3],
    tmax: std::arch::x86_64::__m256,
) -> (std::arch::x86_64::__m256, std::arch::x86_64::__m256) {
    use std::arch::x86_64::*;
    // SAFETY: 8-lane loads of the rays' 32-byte aligned arrays; AVX2 is enabled.
    let ray = unsafe {
        let ld = |a: &[f32; 8]| _mm256_load_ps(a.as_ptr());
        [
            ld(&o[0]),
            ld(&o[1]),
            ld(&o[2]),
            ld(&d[0]),
            ld(&d[1]),
            ld(&d[2]),
        ]
    };
    moller_trumbore8(tri, &ray, tmax)
}

/// Möller–Trumbore in eight lanes ([`crate::shape::intersect_triangle`], the same
/// operations in the same order): triangles `tri = [v0.x, v0.y, v0.z, e1.x, …, e2.z]`
/// against rays `ray = [o.x, o.y, o.z, d.x, d.y, d.z]`, lane by lane (either side may be
/// one value in every lane). Returns the lanes hit in `(T_MIN, tmax)` (all-ones) and the
/// ray parameters.
#[cfg(target_arch = "x86_64")]
#[inline]
#[target_feature(enable = "avx2")]
fn moller_trumbore8(
    tri: &[std::arch::x86_64::__m256; 9],
    ray: &[std::arch::x86_64::__m256; 6],
    tmax: std::arch::x86_64::__m256,
) -> (std::arch::x86_64::__m256, std::arch::x86_64::__m256) {
    use std::arch::x86_64::*;
    let (mul, sub, add) = (_mm256_mul_ps, _mm256_sub_ps, _mm256_add_ps);
    let [ox, oy, oz, dx, dy, dz] = *ray;
    let [v0x, v0y, v0z, e1x, e1y, e1z, e2x, e2y, e2z] = *tri;
    // p = d × e2, det = e1 · p (dot products summed x + y, then + z, as glam does).
    let px = sub(mul(dy, e2z), mul(dz, e2y));
    let py = sub(mul(dz, e2x), mul(dx, e2z));
    let pz = sub(mul(dx, e2y), mul(dy, e2x));
    let det = add(add(mul(e1x, px), mul(e1y, py)), mul(e1z, pz));
    let abs = _mm256_andnot_ps(_mm256_set1_ps(-0.0), det);
    let zero = _mm256_setzero_ps();
    let one = _mm256_set1_ps(1.0);
    let ok = _mm256_and_ps(
        _mm256_cmp_ps::<_CMP_NEQ_OQ>(det, zero),
        _mm256_cmp_ps::<_CMP_LT_OQ>(abs, _mm256_set1_ps(f32::INFINITY)),
    );
    let inv = _mm256_div_ps(one, det);
    let (sx, sy, sz) = (sub(ox, v0x), sub(oy, v0y), sub(oz, v0z));
    let b1 = mul(add(add(mul(sx, px), mul(sy, py)), mul(sz, pz)), inv);
    let ok = _mm256_and_ps(ok, _mm256_cmp_ps::<_CMP_GE_OQ>(b1, zero));
    let ok = _mm256_and_ps(ok, _mm256_cmp_ps::<_CMP_LE_OQ>(b1, one));
    // q = s × e1
    let qx = sub(mul(sy, e1z), mul(sz, e1y));
    let qy = sub(mul(sz, e1x), mul(sx, e1z));
    let qz = sub(mul(sx, e1y), mul(sy, e1x));
    let b2 = mul(add(add(mul(dx, qx), mul(dy, qy)), mul(dz, qz)), inv);
    // Rejected iff b2 < 0 or b1 + b2 > 1 (as the scalar test: NaN is not rejected).
    let ok = _mm256_and_ps(ok, _mm256_cmp_ps::<_CMP_NLT_UQ>(b2, zero));
    let ok = _mm256_and_ps(ok, _mm256_cmp_ps::<_CMP_NGT_UQ>(add(b1, b2), one));
    let t = mul(add(add(mul(e2x, qx), mul(e2y, qy)), mul(e2z, qz)), inv);
    let ok = _mm256_and_ps(ok, _mm256_cmp_ps::<_CMP_GT_OQ>(t, _mm256_set1_ps(T_MIN)));
    let ok = _mm256_and_ps(ok, _mm256_cmp_ps::<_CMP_LT_OQ>(t, tmax));
    (ok, t)
}

/// How many primitive slots (from the node's first primitive) the node's leaf children
/// cover: the largest `offset + count` over its leaf children (CWBVH child metadata: an
/// inner child is `0b001_11xxx`, offset 24..32; a leaf `unary count << 5 | offset`, offset
/// below 24; an empty slot 0).
fn leaf_extent(meta: &[u8; 8]) -> usize {
    meta.iter()
        .filter(|&&m| m != 0 && (m & 0x1f) < 24)
        .map(|&m| (m & 0x1f) as usize + (m >> 5).count_ones() as usize)
        .max()
        .unwrap_or(0)
}
