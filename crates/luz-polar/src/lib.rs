//! Polarization algebra for rendering and polarimetry (theory §7): Stokes vectors, Mueller
//! matrices with a non-polarizing fast path, reference frames that are part of the
//! value, and Fresnel reflection/transmission for dielectrics and conductors.
//!
//! All conventions (handedness, which axis is horizontal, the sign of the complex index,
//! Fresnel phases and how they relate to Mitsuba 3's `mueller.h`) are on one page,
//! `docs/polarization.md`, and each is pinned by a test.
//!
//! * [`Stokes`] — (s₀, s₁, s₂, s₃) with constructors and derived quantities.
//! * [`Mueller`] — 4×4 matrices; elements as associated functions
//!   (`Mueller::linear_polarizer`, `Mueller::quarter_wave`, `Mueller::specular_reflection`…).
//! * [`Frame`], [`Polarized`], [`Operator`] — values and operators with frames; mixing
//!   frames is an explicit rotation or an error.
//! * [`SurfaceHit`], [`reflect`] — the plane-of-incidence step at a surface.
//! * [`Mueller::is_physical`] (Cloude eigenvalues), [`Mueller::lu_chipman`].
//! * [`visualize`] — intensity, degree and angle of polarization, handedness images.
//!
//! ```
//! use luz_polar::{Frame, Mueller, Polarized, Stokes, DVec3, Complex64};
//!
//! // Horizontal light through a polarizer at 30°: Malus's law, cos²30° = 0.75.
//! let s = Mueller::linear_polarizer(30f64.to_radians()) * Stokes::linear(1.0, 0.0);
//! assert!((s.s0 - 0.75).abs() < 1e-12);
//!
//! // Unpolarized light reflected by glass (n = 1.5) at Brewster's angle is s-polarized.
//! let k = DVec3::new(1.5f64.atan().sin(), 0.0, -1.5f64.atan().cos());
//! let light = Polarized::new(Stokes::unpolarized(1.0), Frame::from_direction(k)?);
//! let out = luz_polar::reflect(&light, DVec3::Z, Complex64::new(1.5, 0.0))?;
//! assert!((out.stokes.dop() - 1.0).abs() < 1e-9);
//! # Ok::<(), luz_polar::PolarError>(())
//! ```

#![forbid(unsafe_code)]
mod angle;
pub mod error;
pub mod frame;
pub mod fresnel;
pub mod jones;
pub mod lu_chipman;
pub mod mueller;
pub mod polarized;
pub mod realizability;
pub mod spec;
pub mod stokes;
pub mod surface;
pub mod visualize;

pub use error::PolarError;
pub use frame::{FRAME_TOLERANCE, Frame};
pub use fresnel::{Fresnel, fresnel};
pub use jones::{JonesMatrix, JonesVector};
pub use lu_chipman::LuChipman;
pub use mueller::{Mueller, MuellerKind};
pub use polarized::{Operator, Polarized};
pub use realizability::cloude_eigenvalues;
pub use stokes::{Handedness, PHYSICAL_TOLERANCE, Repaired, Stokes};
pub use surface::{SurfaceHit, plane_of_incidence_frame, reflect};

/// Re-exported so callers need no direct glam dependency.
pub use glam::DVec3;
/// Re-exported so callers need no direct num-complex dependency.
pub use num_complex::Complex64;
