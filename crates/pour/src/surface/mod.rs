//! Surface reconstruction: from plain particle positions to a closed triangle mesh
//! (the paper's marching cubes, §4 step ⑦).

pub mod mesh;

pub use mesh::TriangleMesh;
