//! # luz-surface
//!
//! Voxel volumes, analytic phantoms and Artzy–Frieder–Herman surface tracking into quad
//! meshes (theory §1), with the face-average vertex normals that are the baseline of theory §4.
//!
//! * [`Volume<T>`] holds values indexed `data[[z, y, x]]` (x fastest in memory) with spacing
//!   and origin; [`BinaryVolume`] = `Volume<bool>` is a segmented object.
//! * [`AnalyticShape`] with [`Ball`] and [`Torus`]; [`voxelize`] (voxel-centre rule) and
//!   [`voxelize_fraction`] (partial-volume gray levels) on a [`PhantomGrid`].
//! * [`track`] returns a [`QuadMesh`]: shared vertices at voxel corners, quads
//!   counter-clockwise seen from outside, the (inside voxel, outward direction) surfel of
//!   each quad, and the connected components.
//!
//! ```
//! use luz_surface::{track, voxelize, Ball, Connectivity, PhantomGrid};
//! let grid = PhantomGrid::for_size(21, 1)?;
//! let ball = voxelize(&Ball::of_size(21)?, &grid)?;
//! let mesh = track(&ball, Connectivity::Six)?;
//! assert_eq!(mesh.components.len(), 1);
//! assert_eq!(mesh.euler(), 2);
//! let normals = mesh.face_average_normals();
//! assert_eq!(normals.len(), mesh.vertices.len());
//! # Ok::<(), luz_surface::SurfaceError>(())
//! ```

#![forbid(unsafe_code)]
mod error;
pub mod io;
mod labels;
mod mesh;
mod phantom;
mod segment;
mod shape;
mod track;
mod volume;

pub use error::SurfaceError;
pub use io::{
    AnyVolume, ByteOrder, NrrdEncoding, PlyFormat, Voxel, VoxelFile, VoxelType, read_nrrd,
    read_raw, read_raw_with_sidecar, read_volume, write_glb, write_mesh, write_nrrd, write_obj,
    write_ply, write_raw, write_raw_with_sidecar,
};
pub use labels::{Label, MAX_LABELS, label_mask, label_union, labels};
pub use mesh::{Component, Direction, QuadMesh, Surfel, fan_faces_out};
pub use phantom::{Phantom, PhantomGrid, PhantomKind, PhantomShape, voxelize, voxelize_fraction};
pub use segment::{finite_f32, finite_gray, finite_range, segment, threshold_for};
pub use shape::{AnalyticShape, Ball, Torus};
pub use track::{Connectivity, track};
pub use volume::{BinaryVolume, Volume};
