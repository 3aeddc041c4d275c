//! The tracked surface: [`QuadMesh`], its surfels, components, topology checks and the
//! face-average vertex normals (theory §1, §4).

use crate::track::Connectivity;
use glam::DVec3;
use std::ops::Range;

/// Whether the fan cut of quad `p` from vertex `first` (0 or 1), triangles
/// `(first, first + 1, first + 2)` and `(first, first + 2, first + 3)`, faces `out` with
/// both triangles.
pub fn fan_faces_out(p: [DVec3; 4], out: DVec3, first: usize) -> bool {
    let at = |i: usize| p[(first + i) % 4];
    let facing = |a: DVec3, b: DVec3, c: DVec3| (b - a).cross(c - a).dot(out) > 0.0;
    facing(at(0), at(1), at(2)) && facing(at(0), at(2), at(3))
}

/// One of the six axis directions; the outward direction of a surfel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Direction {
    /// +x
    XPos = 0,
    /// −x
    XNeg = 1,
    /// +y
    YPos = 2,
    /// −y
    YNeg = 3,
    /// +z
    ZPos = 4,
    /// −z
    ZNeg = 5,
}

impl Direction {
    /// All six, in index order (`d as usize`).
    pub const ALL: [Direction; 6] = [
        Direction::XPos,
        Direction::XNeg,
        Direction::YPos,
        Direction::YNeg,
        Direction::ZPos,
        Direction::ZNeg,
    ];

    /// The direction with index `i` (0..6: +x, −x, +y, −y, +z, −z).
    pub fn from_index(i: usize) -> Option<Direction> {
        Direction::ALL.get(i).copied()
    }

    /// Axis: 0 = x, 1 = y, 2 = z.
    pub fn axis(self) -> usize {
        self as usize / 2
    }

    /// Whether it points along the positive axis.
    pub fn is_positive(self) -> bool {
        (self as usize).is_multiple_of(2)
    }

    /// The opposite direction.
    pub fn opposite(self) -> Direction {
        Direction::ALL[(self as usize) ^ 1]
    }

    /// Integer unit offset.
    pub fn offset(self) -> [i32; 3] {
        let mut o = [0; 3];
        o[self.axis()] = if self.is_positive() { 1 } else { -1 };
        o
    }

    /// Unit vector.
    pub fn vector(self) -> DVec3 {
        let [x, y, z] = self.offset();
        DVec3::new(x as f64, y as f64, z as f64)
    }
}

/// An oriented surfel: the face between object voxel `inside` and the face-adjacent
/// background voxel `inside + direction` (which may lie just outside the volume, at
/// coordinate −1 or n).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Surfel {
    /// The object voxel (x, y, z), always inside the volume.
    pub inside: [i32; 3],
    /// Outward direction, from `inside` to the background voxel (the face normal).
    pub direction: Direction,
}

impl Surfel {
    /// The background voxel (x, y, z) on the other side of the face.
    pub fn outside(&self) -> [i32; 3] {
        let o = self.direction.offset();
        [
            self.inside[0] + o[0],
            self.inside[1] + o[1],
            self.inside[2] + o[2],
        ]
    }
}

/// One connected boundary surface: the surfels separating one object component from one
/// background component. Its quads and its vertices are contiguous ranges of the mesh.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Component {
    /// Range into [`QuadMesh::quads`] and [`QuadMesh::surfels`].
    pub quads: Range<usize>,
    /// Range into [`QuadMesh::vertices`] and [`QuadMesh::corners`].
    pub vertices: Range<usize>,
}

/// A tracked discrete surface (theory §1) as a quad mesh with shared vertices.
///
/// * `vertices[i]` is the world position of vertex `i`; `corners[i]` its integer corner
///   index `k`: the vertex sits at **voxel** coordinates `k − (½, ½, ½)` (half-integers;
///   voxel centres are at integer voxel coordinates), so
///   `vertices[i] = origin + spacing * (k − ½)`.
/// * `quads[q]` lists 4 vertex indices counter-clockwise seen from outside (from the
///   background voxel); `surfels[q]` is its (inside voxel, outward direction) pair, the face
///   normal being `surfels[q].direction.vector()`.
/// * Components are kept apart: each has its own quads and its own vertices (a corner shared
///   by two surfaces appears once per surface). Within one surface a corner is one vertex.
#[derive(Debug, Clone, PartialEq)]
pub struct QuadMesh {
    /// Vertex positions in world coordinates.
    pub vertices: Vec<DVec3>,
    /// Integer corner index of each vertex (voxel coordinates + ½).
    pub corners: Vec<[i32; 3]>,
    /// Quads: four vertex indices, counter-clockwise seen from outside.
    pub quads: Vec<[u32; 4]>,
    /// The surfel of each quad.
    pub surfels: Vec<Surfel>,
    /// The connected surfaces, in the order they were found.
    pub components: Vec<Component>,
    /// Spacing of the tracked volume.
    pub spacing: DVec3,
    /// Origin of the tracked volume (world centre of voxel (0, 0, 0)).
    pub origin: DVec3,
    /// Object connectivity used by the tracker.
    pub connectivity: Connectivity,
}

impl QuadMesh {
    /// Number of quads.
    pub fn face_count(&self) -> usize {
        self.quads.len()
    }

    /// Voxel coordinates of vertex `i`: its corner `k − ½` (half-integers) on a tracked
    /// mesh, and where the vertex now is once it was moved off its corner (sub-voxel
    /// placement). A position within 10⁻⁹ voxel of the corner is the corner exactly.
    pub fn vertex_voxel(&self, i: usize) -> DVec3 {
        let [x, y, z] = self.corners[i];
        let corner = DVec3::new(x as f64, y as f64, z as f64) - DVec3::splat(0.5);
        let at = (self.vertices[i] - self.origin) / self.spacing;
        if (at - corner).abs().max_element() <= 1e-9 {
            corner
        } else {
            at
        }
    }

    /// The quads, each starting at a vertex from which the fan cut `(0, 1, 2), (0, 2, 3)`
    /// gives two triangles facing its outward axis: the quad as tracked where that cut
    /// works (always, while the vertices sit on their corners), rotated by one vertex where
    /// only the other diagonal does (a vertex moved inside its cell can make a quad a
    /// dart). Writers and renderers that cut quads into triangles use these.
    pub fn fan_quads(&self) -> Vec<[u32; 4]> {
        self.quads
            .iter()
            .zip(&self.surfels)
            .map(|(q, s)| {
                let p = q.map(|v| self.vertices[v as usize]);
                if fan_faces_out(p, s.direction.vector(), 0)
                    || !fan_faces_out(p, s.direction.vector(), 1)
                {
                    *q
                } else {
                    [q[1], q[2], q[3], q[0]]
                }
            })
            .collect()
    }

    /// The largest distance, on any axis and in voxels, of a vertex from its corner: 0 on
    /// the tracked voxel surface, at most ½ on a surface whose vertices stayed in their
    /// cells.
    pub fn max_corner_offset(&self) -> f64 {
        (0..self.vertices.len())
            .map(|i| {
                let [x, y, z] = self.corners[i];
                let corner = DVec3::new(x as f64, y as f64, z as f64) - DVec3::splat(0.5);
                ((self.vertices[i] - self.origin) / self.spacing - corner)
                    .abs()
                    .max_element()
            })
            .fold(0.0, f64::max)
    }

    /// Outward unit normal of quad `q` (the axis vector from inside to outside voxel).
    pub fn face_normal(&self, q: usize) -> DVec3 {
        self.surfels[q].direction.vector()
    }

    /// Face-average vertex normals (the baseline of theory §1/§4): the normalised sum of the
    /// outward unit normals of the quads around each vertex. Where that sum vanishes (only
    /// possible at a corner where a surface touches itself) the normal of the first such
    /// quad is used, so every entry is a unit vector.
    pub fn face_average_normals(&self) -> Vec<DVec3> {
        let mut sum = vec![DVec3::ZERO; self.vertices.len()];
        let mut first = vec![DVec3::ZERO; self.vertices.len()];
        for (q, s) in self.quads.iter().zip(&self.surfels) {
            let n = s.direction.vector();
            for &v in q {
                let v = v as usize;
                if first[v] == DVec3::ZERO {
                    first[v] = n;
                }
                sum[v] += n;
            }
        }
        sum.iter()
            .zip(&first)
            .map(|(s, f)| s.try_normalize().unwrap_or(*f))
            .collect()
    }

    /// Undirected edges of component `c`'s quads as sorted `(min, max)` vertex pairs, with
    /// multiplicity (each edge of a closed surface appears twice).
    fn component_edges(&self, c: &Component) -> Vec<u64> {
        let mut e = Vec::with_capacity(4 * c.quads.len());
        for q in &self.quads[c.quads.clone()] {
            for k in 0..4 {
                let (a, b) = (q[k], q[(k + 1) % 4]);
                e.push(((a.min(b) as u64) << 32) | a.max(b) as u64);
            }
        }
        e.sort_unstable();
        e
    }

    /// Number of edges of component `c`: each vertex pair joined by quad sides counts once
    /// per pair of quads glued along it (a pinched edge, used by four quads, counts twice).
    fn component_edge_count(&self, c: &Component) -> usize {
        let e = self.component_edges(c);
        e.chunk_by(|a, b| a == b).map(|g| g.len().div_ceil(2)).sum()
    }

    /// Number of edges, summed over components: for a closed surface, the number of pairs
    /// of quads glued along a side (2F); a pinched vertex pair counts once per pair.
    pub fn edge_count(&self) -> usize {
        self.components
            .iter()
            .map(|c| self.component_edge_count(c))
            .sum()
    }

    /// Euler characteristic V − E + F of component `c` (2 for a ball, 0 for a torus).
    pub fn component_euler(&self, c: usize) -> i64 {
        let comp = &self.components[c];
        comp.vertices.len() as i64 - self.component_edge_count(comp) as i64
            + comp.quads.len() as i64
    }

    /// V − E + F summed over all components.
    pub fn euler(&self) -> i64 {
        (0..self.components.len())
            .map(|c| self.component_euler(c))
            .sum()
    }

    /// Sorted directed quad edges `a → b` of component `c`, packed `a << 32 | b`.
    fn directed_edges(&self, c: &Component) -> Vec<u64> {
        let mut e = Vec::with_capacity(4 * c.quads.len());
        for q in &self.quads[c.quads.clone()] {
            for k in 0..4 {
                e.push(((q[k] as u64) << 32) | q[(k + 1) % 4] as u64);
            }
        }
        e.sort_unstable();
        e
    }

    /// Whether every component is a closed, consistently oriented surface: every directed
    /// quad edge `a → b` occurs exactly once in its component and its reverse `b → a` occurs
    /// exactly once too (so each edge belongs to exactly two quads, traversed oppositely).
    /// Fails exactly when [`QuadMesh::pinched_edges`] is non-zero.
    pub fn is_closed_and_oriented(&self) -> bool {
        self.components.iter().all(|c| {
            let e = self.directed_edges(c);
            e.windows(2).all(|w| w[0] != w[1])
                && e.iter()
                    .all(|&d| e.binary_search(&d.rotate_right(32)).is_ok())
        })
    }

    /// Whether every directed edge `a → b` occurs as often as its reverse `b → a` in its
    /// component — closed and consistently oriented, allowing pinched edges.
    pub fn is_balanced(&self) -> bool {
        self.components.iter().all(|c| {
            let e = self.directed_edges(c);
            let count = |x: u64| e.partition_point(|&y| y <= x) - e.partition_point(|&y| y < x);
            e.iter().all(|&d| count(d) == count(d.rotate_right(32)))
        })
    }

    /// Number of *pinched* edges: vertex pairs used by four quads of one component, where a
    /// surface passes twice along the edge between two object voxels that share only that
    /// edge. With 18-connectivity the two passes are linked across the edge; with
    /// 6-connectivity they are not, but the surface can still come back to the same edge
    /// (around the voxels) with its end corners glued by other voxels. The mesh stays a
    /// closed surface ([`QuadMesh::is_balanced`]); [`QuadMesh::edge_count`] counts such a
    /// pair as two edges.
    pub fn pinched_edges(&self) -> usize {
        self.components
            .iter()
            .map(|c| {
                let e = self.component_edges(c);
                e.chunk_by(|a, b| a == b).filter(|g| g.len() > 2).count()
            })
            .sum()
    }
}
