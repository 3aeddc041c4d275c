//! The one CWBVH stack walk, generic over what a node test and a leaf test do: the single
//! ray walk and the packet walks differ only in the state they carry, how a node's
//! children are met, and what a leaf does with its primitives.

use obvhs::cwbvh::node::CwBvhNode;

/// Depth of the traversal stack (obvhs's: a CWBVH is validated to be shallower).
pub(crate) const STACK: usize = 32;

/// obvhs's lower bound on box entry (its `EPSILON`): every node test of the crate clamps a
/// child's entry parameter to it.
pub(crate) const BOX_T_MIN: f32 = 1e-4;

/// The walk's stack: `(first child index, child hit bits in the top byte)` per entry.
pub(crate) type Stack = [(u32, u32); STACK];

/// CWBVH traversal of `nodes` in obvhs's child order for the octant code `oct` (as
/// obvhs's `traverse` for one ray), of whatever rays the state `s` holds: `hits(node, s)`
/// is the hit mask of a node's children (obvhs's layout: inner children in the top byte,
/// leaf primitives in the low 24 bits), and for each node whose leaf children are met,
/// `leaf(base, bits, node, s)` tests primitives `base + k` (set bits `k` of `bits`) of
/// node `node`, updating `s`, and returns true to stop the walk.
///
/// Inlined into its callers, so it runs with their target features (the AVX2 walks).
#[inline(always)]
pub(crate) fn walk<S>(
    nodes: &[CwBvhNode],
    stack: &mut Stack,
    oct: u32,
    s: &mut S,
    hits: impl Fn(&CwBvhNode, &S) -> u32,
    mut leaf: impl FnMut(u32, u32, u32, &mut S) -> bool,
) {
    let mut sp = 0usize;
    // (first child index, child hit bits in the top byte); the root first.
    let mut current = (0u32, 0x8000_0000u32);
    let mut group = (0u32, 0u32, 0u32);
    loop {
        if group.1 != 0 {
            if leaf(group.0, group.1, group.2, s) {
                return;
            }
            group.1 = 0;
        }
        if current.1 & 0xff00_0000 != 0 {
            let bits = current.1;
            let offset = 31 - bits.leading_zeros();
            current.1 &= !(1u32 << offset);
            if current.1 & 0xff00_0000 != 0 {
                stack[sp] = current;
                sp = (sp + 1).min(STACK - 1);
            }
            let slot = (offset - 24) ^ (oct & 0xff);
            let relative = (bits & !(u32::MAX << slot)).count_ones();
            let index = (current.0 + relative) as usize;
            let node = &nodes[index];
            let mask = hits(node, s);
            current = (
                node.child_base_idx,
                (mask & 0xff00_0000) | node.imask as u32,
            );
            group = (node.primitive_base_idx, mask & 0x00ff_ffff, index as u32);
        } else {
            current = (0, 0);
        }
        if group.1 == 0 && current.1 & 0xff00_0000 == 0 {
            if sp == 0 {
                return;
            }
            sp -= 1;
            current = stack[sp];
        }
    }
}
