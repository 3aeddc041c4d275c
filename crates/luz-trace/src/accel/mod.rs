//! The accelerator: the BVH walk, its packets, and [`simd`], the crate's one vector-level
//! detection.

pub(crate) mod node;
pub(crate) mod packet;
pub mod simd;
pub(crate) mod walk;
