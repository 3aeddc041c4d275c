//! Artzy–Frieder–Herman surface tracking (theory §1): every connected boundary surface of a
//! [`BinaryVolume`] as a [`QuadMesh`].
//!
//! A surfel `(v, n)` joins object voxel `v` to background voxel `v + n`. Its four edges lie
//! in the tangent directions `d ⟂ n`; across the edge in direction `d` the next surfel of the
//! same surface is one of
//!
//! * *concave*: `(v + d + n, −d)` when the diagonal voxel `v + d + n` is object,
//! * *flat*: `(v + d, n)` when the in-plane neighbour `v + d` is object,
//! * *convex*: `(v, d)` otherwise.
//!
//! The order of the two tests fixes the connectivity pair: testing `v + d + n` first joins
//! object voxels that share only an edge (object 18, background 6); testing `v + d` first
//! keeps them apart (object 6, background 18). Voxels sharing only a corner are never
//! joined. Each surfel has two *out-arcs*: the edges in direction `d` whose
//! counter-clockwise traversal direction `n × d` (seen from outside) points along a
//! positive axis. Every surface edge is then an out-arc of exactly one of its two surfels,
//! so every surfel has in- and out-degree 2, the graph of one surface is balanced and
//! connected, hence strongly connected, and a breadth-first search from any of its
//! surfels finds exactly that surface. Seeds are the `+x` surfels (1→0 transitions along
//! x rows), which every closed surface has.
//!
//! The volume is closed as if everything outside it were background.

use crate::error::{Result, SurfaceError};
use crate::mesh::{Component, Direction, QuadMesh, Surfel};
use crate::volume::BinaryVolume;
use glam::DVec3;
use rayon::prelude::*;

/// Object connectivity of the tracker (the background gets the complementary one).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Connectivity {
    /// Object voxels connect through faces only (background 18-connected). Two object
    /// voxels sharing only an edge or a corner bound two separate surfaces. The default.
    #[default]
    Six,
    /// Object voxels connect through faces and edges (background 6-connected): two object
    /// voxels sharing an edge bound one surface (it passes through the shared edge); two
    /// sharing only a corner still bound two. Thin diagonal structures of real data stay
    /// one surface, but where two object voxels share only an edge the surface is *pinched*:
    /// it passes through that edge twice (see [`QuadMesh::pinched_edges`]).
    Eighteen,
}

impl Connectivity {
    /// From the number 6 or 18.
    pub fn from_number(n: u32) -> Result<Self> {
        match n {
            6 => Ok(Connectivity::Six),
            18 => Ok(Connectivity::Eighteen),
            _ => Err(SurfaceError::BadParameter {
                name: "connectivity",
                value: n.to_string(),
                rule: "must be 6 or 18",
            }),
        }
    }

    /// The number 6 or 18.
    pub fn number(self) -> u32 {
        match self {
            Connectivity::Six => 6,
            Connectivity::Eighteen => 18,
        }
    }
}

/// Per-direction constants: tangent basis, out-arc directions and quad corner offsets.
struct DirTable {
    /// The two out-arc directions (tangent directions d with n × d positive).
    out: [Direction; 2],
    /// Corner-index offsets from the inside voxel, counter-clockwise seen from outside.
    corners: [[i32; 3]; 4],
}

fn cross(a: [i32; 3], b: [i32; 3]) -> [i32; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn dir_of(v: [i32; 3]) -> Direction {
    let i = (0..3).find(|&i| v[i] != 0).unwrap_or(0);
    Direction::ALL[2 * i + usize::from(v[i] < 0)]
}

fn dir_table() -> [DirTable; 6] {
    Direction::ALL.map(|n| {
        let no = n.offset();
        let a = n.axis();
        // (t1, t2, n) right-handed: t1 = e_{a+1}, t2 = n × t1.
        let mut t1 = [0; 3];
        t1[(a + 1) % 3] = 1;
        let t2 = cross(no, t1);
        let tangents = [t1, t2, [-t1[0], -t1[1], -t1[2]], [-t2[0], -t2[1], -t2[2]]];
        let mut out = Vec::with_capacity(2);
        for d in tangents {
            let c = cross(no, d);
            if c.iter().sum::<i32>() > 0 {
                out.push(dir_of(d));
            }
        }
        let corners = [(-1, -1), (1, -1), (1, 1), (-1, 1)].map(|(s1, s2)| {
            let mut k = [0; 3];
            for i in 0..3 {
                // lattice index = v + (n + s1 t1 + s2 t2 + 1) / 2, component-wise.
                k[i] = (no[i] + s1 * t1[i] + s2 * t2[i] + 1) / 2;
            }
            k
        });
        DirTable {
            out: [out[0], out[1]],
            corners,
        }
    })
}

/// Labels of the *umbrellas* (cycles of surfels around a corner, linked by the tracker's
/// successor rule) at a corner, for every configuration of the 2×2×2 voxels around it.
/// `labels[config][voxel * 6 + direction]`: `voxel = bx + 2 by + 4 bz` is the position of
/// the surfel's inside voxel in the block (the corner at block coordinates (1, 1, 1)), and
/// `config` has bit `voxel` set when that voxel is object. Surfels of one umbrella share a
/// vertex; different umbrellas at the same corner get different vertices, so a surface
/// that touches itself at a corner is not glued there.
fn umbrella_table(conn: Connectivity) -> Vec<[u8; 48]> {
    (0..256u32)
        .map(|config| {
            let bits: Vec<bool> = (0..64)
                .map(|i| {
                    let (x, y, z) = (i % 4, (i / 4) % 4, i / 16);
                    (1..3).contains(&x)
                        && (1..3).contains(&y)
                        && (1..3).contains(&z)
                        && config & (1 << ((x - 1) + 2 * (y - 1) + 4 * (z - 1))) != 0
                })
                .collect();
            // Block voxels at 1..=2 in a padded 4³ grid; the corner is at index (2, 2, 2).
            let g = Grid {
                bits: &bits,
                n: [4, 4, 4],
                sy: 4,
                sz: 16,
            };
            let local = |s: Surfel| -> usize {
                let b = [s.inside[0] - 1, s.inside[1] - 1, s.inside[2] - 1];
                (b[0] + 2 * b[1] + 4 * b[2]) as usize * 6 + s.direction as usize
            };
            let mut parent: Vec<usize> = (0..48).collect();
            fn find(p: &mut [usize], mut i: usize) -> usize {
                while p[i] != i {
                    p[i] = p[p[i]];
                    i = p[i];
                }
                i
            }
            let mut present = [false; 48];
            for voxel in 0..8i32 {
                let v = [
                    1 + (voxel & 1),
                    1 + ((voxel >> 1) & 1),
                    1 + ((voxel >> 2) & 1),
                ];
                if !g.obj(v) {
                    continue;
                }
                for n in Direction::ALL {
                    let o = n.offset();
                    // Only the three faces of the voxel that touch the corner (2, 2, 2).
                    let a = n.axis();
                    if v[a] + (o[a] + 1) / 2 != 2 || g.obj(add(v, o)) {
                        continue;
                    }
                    let s = Surfel {
                        inside: v,
                        direction: n,
                    };
                    present[local(s)] = true;
                    for d in Direction::ALL {
                        let da = d.axis();
                        if da == a || v[da] + (d.offset()[da] + 1) / 2 != 2 {
                            continue;
                        }
                        let t = successor(&g, conn, v, n, d);
                        let (i, j) = (local(s), local(t));
                        let (ri, rj) = (find(&mut parent, i), find(&mut parent, j));
                        parent[ri] = rj;
                    }
                }
            }
            let mut labels = [0u8; 48];
            let mut roots: Vec<usize> = Vec::new();
            for i in 0..48 {
                if present[i] {
                    let r = find(&mut parent, i);
                    let l = roots.iter().position(|&x| x == r).unwrap_or_else(|| {
                        roots.push(r);
                        roots.len() - 1
                    });
                    labels[i] = l as u8;
                }
            }
            labels
        })
        .collect()
}

/// Read-only view of the object set with the outside counted as background.
struct Grid<'a> {
    bits: &'a [bool],
    n: [i32; 3],
    sy: usize,
    sz: usize,
}

impl Grid<'_> {
    #[inline(always)]
    fn obj(&self, v: [i32; 3]) -> bool {
        if (v[0] as u32) < self.n[0] as u32
            && (v[1] as u32) < self.n[1] as u32
            && (v[2] as u32) < self.n[2] as u32
        {
            self.bits[v[0] as usize + self.sy * v[1] as usize + self.sz * v[2] as usize]
        } else {
            false
        }
    }
}

#[inline(always)]
fn add(a: [i32; 3], b: [i32; 3]) -> [i32; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// The successor of surfel `(v, n)` across its edge in direction `d` (module docs).
#[inline(always)]
fn successor(g: &Grid, conn: Connectivity, v: [i32; 3], n: Direction, d: Direction) -> Surfel {
    let a = add(v, d.offset());
    let b = add(a, n.offset());
    let (concave, flat) = match conn {
        Connectivity::Eighteen => {
            let c = g.obj(b);
            (c, !c && g.obj(a))
        }
        Connectivity::Six => {
            let f = g.obj(a);
            (f && g.obj(b), f)
        }
    };
    if concave {
        Surfel {
            inside: b,
            direction: d.opposite(),
        }
    } else if flat {
        Surfel {
            inside: a,
            direction: n,
        }
    } else {
        Surfel {
            inside: v,
            direction: d,
        }
    }
}

/// Object bit of the tracker's working grid; bits 0–5 mark visited surfels by direction.
const OBJ: u8 = 0x80;

/// The tracker's working copy of the volume: one byte per voxel with a one-voxel background
/// border (so neighbour tests need no bounds checks), holding the object bit and the six
/// surfel marks side by side (one cache line serves both).
struct Work {
    cells: Vec<u8>,
    /// Padded dimensions.
    w: usize,
    h: usize,
    /// Flat offsets of the six directions.
    off: [isize; 6],
}

impl Work {
    /// Copies `volume` into a padded grid and returns it with the `+x` surfels (padded
    /// flat index of the inside voxel), in scan order.
    fn new(volume: &BinaryVolume) -> (Work, Vec<usize>) {
        let [nx, ny, nz] = volume.dims();
        let (w, h, d) = (nx + 2, ny + 2, nz + 2);
        let mut cells = vec![0u8; w * h * d];
        let bits = volume.as_slice();
        let slab = w * h;
        let seeds: Vec<usize> = cells
            .par_chunks_mut(slab)
            .enumerate()
            .skip(1)
            .take(nz)
            .flat_map_iter(|(zp, slab_cells)| {
                let z = zp - 1;
                let mut seeds = Vec::new();
                for y in 0..ny {
                    let src = &bits[nx * (y + ny * z)..nx * (y + 1 + ny * z)];
                    let row = (y + 1) * w + 1;
                    let dst = &mut slab_cells[row..row + nx];
                    for (c, &b) in dst.iter_mut().zip(src) {
                        *c = if b { OBJ } else { 0 };
                    }
                    // +x surfels: object byte followed by a background byte, eight at a
                    // time (the padded row ends in a background byte).
                    let r = &slab_cells[row..row + nx + 1];
                    let mut x = 0;
                    while x + 9 <= r.len() {
                        let here = u64::from_le_bytes(r[x..x + 8].try_into().unwrap_or([0; 8]));
                        if here != 0 {
                            let next =
                                u64::from_le_bytes(r[x + 1..x + 9].try_into().unwrap_or([0; 8]));
                            let mut t = here & !next;
                            while t != 0 {
                                seeds.push(zp * slab + row + x + (t.trailing_zeros() / 8) as usize);
                                t &= t - 1;
                            }
                        }
                        x += 8;
                    }
                    for i in x..nx {
                        if r[i] != 0 && r[i + 1] == 0 {
                            seeds.push(zp * slab + row + i);
                        }
                    }
                }
                seeds
            })
            .collect();
        let (wi, si) = (w as isize, slab as isize);
        (
            Work {
                cells,
                w,
                h,
                off: [1, -1, wi, -wi, si, -si],
            },
            seeds,
        )
    }

    #[inline(always)]
    fn obj(&self, p: usize) -> bool {
        self.cells[p] & OBJ != 0
    }

    /// Voxel coordinates of padded index `p`.
    fn coords(&self, p: usize) -> [i32; 3] {
        let x = p % self.w;
        let y = (p / self.w) % self.h;
        let z = p / (self.w * self.h);
        [x as i32 - 1, y as i32 - 1, z as i32 - 1]
    }

    #[inline(always)]
    fn step(&self, p: usize, d: usize) -> usize {
        p.wrapping_add_signed(self.off[d])
    }

    /// Successor of surfel `(p, n)` across its edge in direction `d` (module docs), as
    /// (inside voxel, direction).
    #[inline(always)]
    fn successor(&self, conn: Connectivity, p: usize, n: usize, d: usize) -> (usize, usize) {
        let a = self.step(p, d);
        let b = self.step(a, n);
        match conn {
            Connectivity::Eighteen => {
                if self.obj(b) {
                    (b, d ^ 1)
                } else if self.obj(a) {
                    (a, n)
                } else {
                    (p, d)
                }
            }
            Connectivity::Six => {
                if self.obj(a) {
                    if self.obj(b) { (b, d ^ 1) } else { (a, n) }
                } else {
                    (p, d)
                }
            }
        }
    }

    /// Configuration byte of the 2×2×2 voxels whose lowest voxel is `base` (bit
    /// `bx + 2 by + 4 bz` set when that voxel is object).
    #[inline(always)]
    fn config(&self, base: usize) -> usize {
        let (w, s) = (self.w, self.w * self.h);
        let c = &self.cells;
        let bit = |i: usize, k: u32| ((c[i] >> 7) as usize) << k;
        bit(base, 0)
            | bit(base + 1, 1)
            | bit(base + w, 2)
            | bit(base + w + 1, 3)
            | bit(base + s, 4)
            | bit(base + s + 1, 5)
            | bit(base + s + w, 6)
            | bit(base + s + w + 1, 7)
    }
}

/// Tracks every connected boundary surface of `volume` (theory §1, module docs).
///
/// Vertices: quads of one component share a vertex where they share a corner *and* are
/// linked around it by the tracker (one umbrella); a surface touching itself at a corner
/// gets one vertex per umbrella there. Every component is then a closed, oriented surface
/// whose V − E + F is 2 − 2g; where two object voxels share only an edge the surface can
/// pass twice along it, with the same two end vertices ([`QuadMesh::pinched_edges`]).
///
/// Components appear in the order of their seed in a z-, then y-, then x-ascending scan;
/// within a component quads are in breadth-first order from the seed, vertices in
/// z-, y-, x-ascending order of their corner. Fails only for volumes with a dimension of
/// 2³¹ − 3 voxels or more.
pub fn track(volume: &BinaryVolume, connectivity: Connectivity) -> Result<QuadMesh> {
    let dims = volume.dims();
    if dims.iter().any(|&d| d >= i32::MAX as usize - 2) {
        return Err(SurfaceError::BadDims {
            dims,
            rule: "the tracker supports dimensions below 2^31 - 3".into(),
        });
    }
    crate::io::check_memory([dims[0] + 2, dims[1] + 2, dims[2] + 2], 1)?;
    let table = dir_table();
    let (mut work, seeds) = Work::new(volume);

    // Breadth-first search per component; the output list doubles as the FIFO queue.
    let mut codes: Vec<u64> = Vec::new();
    let mut components = Vec::new();
    let xpos = Direction::XPos as usize;
    for &seed in &seeds {
        if work.cells[seed] & (1 << xpos) != 0 {
            continue;
        }
        let start = codes.len();
        work.cells[seed] |= 1 << xpos;
        codes.push(((seed as u64) << 3) | xpos as u64);
        let mut head = start;
        while head < codes.len() {
            let code = codes[head];
            head += 1;
            let (p, n) = ((code >> 3) as usize, (code & 7) as usize);
            for d in table[n].out {
                let (t, m) = work.successor(connectivity, p, n, d as usize);
                let bit = 1u8 << m;
                if work.cells[t] & bit == 0 {
                    work.cells[t] |= bit;
                    codes.push(((t as u64) << 3) | m as u64);
                }
            }
        }
        components.push(start..codes.len());
    }

    // Vertex keys: (corner, umbrella label) for the four corners of every quad, in parallel.
    let umbrellas = umbrella_table(connectivity);
    let (w, slab) = (work.w, work.w * work.h);
    let mut slots: Vec<(u64, u32)> = vec![(0, 0); 4 * codes.len()];
    slots
        .par_chunks_mut(4)
        .zip(codes.par_iter())
        .enumerate()
        .for_each(|(q, (slot, &code))| {
            let (p, n) = ((code >> 3) as usize, (code & 7) as usize);
            for (i, o) in table[n].corners.iter().enumerate() {
                // Lowest voxel of the 2×2×2 block around corner p + o is p + o − (1, 1, 1).
                let base =
                    p + o[0] as usize + w * o[1] as usize + slab * o[2] as usize - 1 - w - slab;
                let b = [1 - o[0], 1 - o[1], 1 - o[2]];
                let local = (b[0] + 2 * b[1] + 4 * b[2]) as usize * 6 + n;
                let label = umbrellas[work.config(base)][local] as u64;
                slot[i] = (((base as u64) << 3) | label, (4 * q + i) as u32);
            }
        });

    // Shared vertices: sort each component's corner keys, one vertex per distinct key.
    let mut quads = vec![[0u32; 4]; codes.len()];
    let mut corners: Vec<[i32; 3]> = Vec::with_capacity(codes.len() + 2 * components.len());
    let mut comps = Vec::with_capacity(components.len());
    let mut scratch = Vec::new();
    for range in components {
        let vstart = corners.len();
        let part = &mut slots[4 * range.start..4 * range.end];
        radix_sort(part, &mut scratch);
        let mut last = u64::MAX;
        for &(key, slot) in part.iter() {
            if key != last {
                last = key;
                let c = work.coords((key >> 3) as usize);
                corners.push([c[0] + 1, c[1] + 1, c[2] + 1]);
            }
            quads[slot as usize / 4][slot as usize % 4] = (corners.len() - 1) as u32;
        }
        comps.push(Component {
            quads: range,
            vertices: vstart..corners.len(),
        });
    }
    drop(slots);
    let surfels = codes
        .par_iter()
        .map(|&code| Surfel {
            inside: work.coords((code >> 3) as usize),
            direction: Direction::ALL[(code & 7) as usize],
        })
        .collect();
    drop(work);
    let spacing = volume.spacing();
    let origin = volume.origin();
    let vertices = corners
        .par_iter()
        .map(|k| {
            origin
                + spacing * (DVec3::new(k[0] as f64, k[1] as f64, k[2] as f64) - DVec3::splat(0.5))
        })
        .collect();
    Ok(QuadMesh {
        vertices,
        corners,
        quads,
        surfels,
        components: comps,
        spacing,
        origin,
        connectivity,
    })
}

/// A quad corner: (vertex key, 4 × quad + corner).
type Slot = (u64, u32);

/// Sorts `(key, slot)` pairs by key: least-significant-digit radix sort, 11-bit digits, as
/// many passes as the largest key needs.
fn radix_sort(v: &mut [Slot], scratch: &mut Vec<Slot>) {
    if v.len() < 64 {
        v.sort_unstable_by_key(|e| e.0);
        return;
    }
    let max = v.iter().map(|e| e.0).max().unwrap_or(0);
    let bits = 64 - max.leading_zeros();
    scratch.clear();
    scratch.resize(v.len(), (0, 0));
    let mut src_is_v = true;
    let mut shift = 0;
    while shift < bits {
        let (src, dst): (&[Slot], &mut [Slot]) = if src_is_v {
            (v, scratch.as_mut_slice())
        } else {
            (scratch.as_slice(), v)
        };
        let mut count = vec![0usize; 2048];
        for e in src {
            count[((e.0 >> shift) & 2047) as usize] += 1;
        }
        let mut sum = 0;
        for c in count.iter_mut() {
            let n = *c;
            *c = sum;
            sum += n;
        }
        for &e in src {
            let d = ((e.0 >> shift) & 2047) as usize;
            dst[count[d]] = e;
            count[d] += 1;
        }
        src_is_v = !src_is_v;
        shift += 11;
    }
    if !src_is_v {
        v.copy_from_slice(scratch);
    }
}
