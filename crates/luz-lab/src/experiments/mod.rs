//! The experiments of `luz bench`: each writes charts, CSV and a log into a directory and
//! reports its progress and log lines to a [`crate::Report`].
//!
//! * [`normals`]: the thesis's normal experiments (ms vs α, rms and time vs D, the
//!   speed/accuracy frontier, the shipped real volumes).
//! * [`sman`]: SMAN rms vs D against GMAN and Sobel+tricubic, and ART convergence.
//! * [`projections`]: SMAN from exact projections of the torus against D, with the cost of
//!   the reconstruction, and the reader of its CSV points.

pub mod normals;
pub mod projections;
pub mod sman;
