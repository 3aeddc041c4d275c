//! The single-ray CWBVH node tests: obvhs's 4-wide SSE test, or all eight children in
//! AVX2 lanes, and the octant codes that order a node's children.

use crate::accel::walk::BOX_T_MIN;
use glam::Vec3A;
use obvhs::cwbvh::node::CwBvhNode;

/// The traversal-order octant code of a direction (obvhs's CWBVH child ordering).
#[inline(always)]
pub(crate) fn octant_inv4(d: Vec3A) -> u32 {
    octant_code([d.x < 0.0, d.y < 0.0, d.z < 0.0])
}

/// The octant code of a direction whose x, y, z components are `negative` or not.
#[inline(always)]
pub(crate) fn octant_code(negative: [bool; 3]) -> u32 {
    (if negative[0] { 0 } else { 0x0404_0404 })
        | (if negative[1] { 0 } else { 0x0202_0202 })
        | (if negative[2] { 0 } else { 0x0101_0101 })
}

/// True if the BVH walk runs the eight-wide node and triangle tests ([`node_hits_avx2`],
/// [`TriangleLanes::hits8`]): the crate's vector level ([`crate::accel::simd`]) is AVX2
/// or wider (AVX2 and FMA, and the bit-count instructions of the same CPU generations for
/// the traversal's masks). At the scalar level (`LUZ_SIMD=scalar`, or `LUZ_TRACE_NARROW`)
/// the walk uses obvhs's 4-wide node test and one triangle at a time.
pub(crate) fn wide_node_test() -> bool {
    crate::accel::simd::avx2()
}

/// The hit mask of a CWBVH node's children for `ray` (obvhs's layout): the 4-wide SSE
/// test of obvhs, or (`WIDE`, inside functions compiled for AVX2 and FMA) all eight
/// children at once with the same slab parameters, each a fused multiply-add where obvhs
/// rounds the product first: the masks can differ only for a ray that grazes a child's
/// box within a rounding of its planes, and a box bounds its primitives with its
/// quantization's margin, so the hits do not.
#[inline(always)]
pub(crate) fn node_hits<const WIDE: bool>(
    node: &CwBvhNode,
    ray: &obvhs::ray::Ray,
    oct_inv4: u32,
) -> u32 {
    #[cfg(target_arch = "x86_64")]
    if WIDE {
        // SAFETY: `WIDE` is only instantiated inside functions compiled for AVX2.
        return unsafe { node_hits_avx2(node, ray, oct_inv4) };
    }
    node.intersect_ray(ray, oct_inv4)
}

/// Byte offset of a node's child bounds (x min, x max, y min, …: 8 bytes each).
pub(crate) const CHILD_BOUNDS: usize = std::mem::offset_of!(CwBvhNode, child_min_x);
const _: () = assert!(
    std::mem::offset_of!(CwBvhNode, child_max_x) == CHILD_BOUNDS + 8
        && std::mem::offset_of!(CwBvhNode, child_min_y) == CHILD_BOUNDS + 16
        && std::mem::offset_of!(CwBvhNode, child_max_y) == CHILD_BOUNDS + 24
        && std::mem::offset_of!(CwBvhNode, child_min_z) == CHILD_BOUNDS + 32
        && std::mem::offset_of!(CwBvhNode, child_max_z) == CHILD_BOUNDS + 40
        && std::mem::size_of::<CwBvhNode>() == CHILD_BOUNDS + 48
);

/// Eight-wide CWBVH node test (Ylitie et al. 2017 layout): children's quantized bounds
/// widened from bytes with one instruction per axis and side (the near and far side of
/// each axis picked by the ray's direction signs, without branches), slabs in 8 lanes,
/// and the hit mask (obvhs's `get_child_and_index_bits` and per-child shifts) built in
/// the same 8 lanes and OR-reduced. The slab parameters `q·(e·inv) + (p − o)·inv` of
/// obvhs's 4-wide test, each one fused multiply-add (one rounding instead of two, half
/// the instructions on the slabs).
///
/// # Safety
/// The CPU must support AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[inline]
#[target_feature(enable = "avx2,fma")]
pub(crate) unsafe fn node_hits_avx2(node: &CwBvhNode, ray: &obvhs::ray::Ray, oct_inv4: u32) -> u32 {
    use std::arch::x86_64::*;
    let inv = node.compute_extent() * ray.inv_direction;
    let org = (Vec3A::from(node.p) - ray.origin) * ray.inv_direction;
    let d = ray.direction;
    // Byte offsets of the near (entry) bounds per axis; the far ones are the other 8.
    let near = [d.x, d.y, d.z].map(|c| 8 * usize::from(c < 0.0));
    let bytes: *const u8 = (node as *const CwBvhNode).cast();
    // SAFETY: 8-byte loads inside the node (offsets from `CHILD_BOUNDS`, checked against
    // the layout above; `near` is 0 or 8); AVX2 is enabled.
    unsafe {
        let widen = |offset: usize| {
            let b = _mm_loadl_epi64(bytes.add(CHILD_BOUNDS + offset).cast());
            _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(b))
        };
        let slab = |axis: usize, inv: f32, org: f32| {
            let (i, o) = (_mm256_set1_ps(inv), _mm256_set1_ps(org));
            let n = 16 * axis + near[axis];
            let f = 16 * axis + 8 - near[axis];
            (
                _mm256_fmadd_ps(widen(n), i, o),
                _mm256_fmadd_ps(widen(f), i, o),
            )
        };
        let (tx0, tx1) = slab(0, inv.x, org.x);
        let (ty0, ty1) = slab(1, inv.y, org.y);
        let (tz0, tz1) = slab(2, inv.z, org.z);
        let tmin = _mm256_max_ps(tx0, _mm256_max_ps(ty0, tz0));
        let tmax = _mm256_min_ps(tx1, _mm256_min_ps(ty1, tz1));
        let tmin = _mm256_max_ps(tmin, _mm256_set1_ps(BOX_T_MIN));
        let tmax = _mm256_min_ps(tmax, _mm256_set1_ps(ray.tmax));
        child_mask(node, _mm256_cmp_ps::<_CMP_LE_OQ>(tmin, tmax), oct_inv4)
    }
}

/// A CWBVH node's hit mask from the children met (`hit`, all-ones in child `c`'s lane),
/// in obvhs's layout: inner children (offset 24..32) shift 1 to their slot (turned by the
/// octant code `oct_inv4`), leaves their unary primitive count to their primitive offset,
/// OR-reduced over the eight children.
///
/// # Safety
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
#[inline]
#[target_feature(enable = "avx2")]
pub(crate) unsafe fn child_mask(
    node: &CwBvhNode,
    hit: std::arch::x86_64::__m256,
    oct_inv4: u32,
) -> u32 {
    use std::arch::x86_64::*;
    let hit = _mm256_castps_si256(hit);
    // SAFETY: an 8-byte load of the node's child metadata; AVX2 is enabled.
    unsafe {
        let meta = _mm256_cvtepu8_epi32(_mm_loadl_epi64(node.child_meta.as_ptr().cast()));
        let bit4 = _mm256_set1_epi32(0x10);
        let inner = _mm256_and_si256(_mm256_and_si256(meta, _mm256_slli_epi32::<1>(meta)), bit4);
        let inner = _mm256_cmpeq_epi32(inner, bit4);
        let oct = _mm256_and_si256(_mm256_set1_epi32((oct_inv4 & 0xff) as i32), inner);
        let bit_index = _mm256_and_si256(_mm256_xor_si256(meta, oct), _mm256_set1_epi32(0x1f));
        let child_bits = _mm256_and_si256(_mm256_srli_epi32::<5>(meta), _mm256_set1_epi32(7));
        let bits = _mm256_and_si256(_mm256_sllv_epi32(child_bits, bit_index), hit);
        let x = _mm_or_si128(
            _mm256_castsi256_si128(bits),
            _mm256_extracti128_si256::<1>(bits),
        );
        let x = _mm_or_si128(x, _mm_shuffle_epi32::<0b01_00_11_10>(x));
        let x = _mm_or_si128(x, _mm_shuffle_epi32::<0b10_11_00_01>(x));
        _mm_cvtsi128_si32(x) as u32
    }
}
