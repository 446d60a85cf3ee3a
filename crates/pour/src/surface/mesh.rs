//! Triangle meshes: the output of surface reconstruction and the input of the renderer.

use crate::math::{Aabb, Vec3};

/// An indexed triangle mesh with per-vertex normals.
///
/// Triangles are wound counter-clockwise seen from outside (their right-hand normal
/// points out of the liquid).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriangleMesh {
    /// Vertex positions (m).
    pub vertices: Vec<Vec3>,
    /// Unit vertex normals, pointing out of the liquid; same length as `vertices`.
    pub normals: Vec<Vec3>,
    /// Vertex indices of each triangle.
    pub triangles: Vec<[u32; 3]>,
}

impl TriangleMesh {
    /// Whether the mesh has no triangles.
    pub fn is_empty(&self) -> bool {
        self.triangles.is_empty()
    }

    /// The box holding every vertex.
    pub fn bounds(&self) -> Aabb {
        Aabb::from_points(&self.vertices)
    }
}
