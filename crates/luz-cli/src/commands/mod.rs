//! One module per `luz` command: its arguments, one library call, printing.

pub mod art;
pub mod bench;
pub mod blob;
pub mod demo;
pub mod normals;
pub mod pattern;
pub mod polar;
pub mod render;
pub mod surface;
