//! Reading and writing files: particle frames, meshes, and atomic file writes.

pub mod mesh_io;
pub mod points_in;
