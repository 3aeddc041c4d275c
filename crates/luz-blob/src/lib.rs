//! Kaiser–Bessel blobs (theory §2, §3): accurate Bessel functions, blob values, radial
//! derivatives, gradients, Fourier and X-ray transforms, the parameter relations that make
//! a blob expansion reproduce constants, lattices (simple cubic, bcc, fcc) and sparse blob
//! expansions evaluated in parallel.
//!
//! ```
//! use luz_blob::{Blob, Grid, params};
//! // The standard blob of the thesis's GMAN method: m = 2, a = 4.9416 on a unit cubic grid.
//! let alpha = params::alpha_for(Grid::Cubic, 1.0, 4.9416, 2).unwrap();
//! assert!((alpha - 30.25).abs() < 0.01);
//! let blob = Blob::new(2, alpha, 4.9416).unwrap();
//! assert_eq!(blob.value(0.0), 1.0);
//! assert!(blob.derivative(1.0) < 0.0);
//! ```

#![forbid(unsafe_code)]
pub mod bessel;
pub mod blob;
pub mod error;
pub mod expansion;
pub mod lattice;
pub mod params;
pub mod table;
pub mod zeros;

pub use blob::Blob;
pub use error::BlobError;
pub use expansion::BlobExpansion;
pub use lattice::{Grid, Lattice};
pub use table::BlobTable;
