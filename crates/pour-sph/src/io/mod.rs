//! Reading and writing files: particle frames, meshes, and atomic file writes.

pub mod atomic;
pub mod mesh_io;
pub mod ply;
pub mod points_in;

pub use atomic::write_atomic;
