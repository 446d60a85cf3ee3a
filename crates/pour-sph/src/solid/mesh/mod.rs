//! Closed triangle meshes as solids (placeholder with the agreed interface; the real
//! implementation lands from the `mesh` branch).
#![allow(missing_docs, unused_variables)]

use crate::math::{Aabb, Real, Vec3};
use crate::Result;

#[derive(Clone, Debug)]
pub struct SolidMesh {
    vertices: Vec<Vec3>,
    triangles: Vec<[u32; 3]>,
}

impl SolidMesh {
    pub fn from_file(path: &std::path::Path, scale: Real, offset_m: Vec3, field: &str) -> Result<Self> {
        Err(crate::Error::invalid(path.display().to_string(), field, "meshes are not read yet"))
    }
    pub fn from_bytes(bytes: &[u8], name: &str, extension: &str, scale: Real, offset_m: Vec3, field: &str) -> Result<Self> {
        Err(crate::Error::invalid(name, field, "meshes are not read yet"))
    }
    pub fn vertices(&self) -> &[Vec3] { &self.vertices }
    pub fn triangles(&self) -> &[[u32; 3]] { &self.triangles }
    pub fn bounds(&self) -> Aabb { Aabb::from_points(&self.vertices) }
    pub fn volume_m3(&self) -> f64 { 0.0 }
    pub fn signed_distance(&self, p: Vec3) -> Real { 1.0 }
    pub fn outward_normal(&self, p: Vec3) -> Vec3 { Vec3::Z }
    pub fn hull_contains(&self, p: Vec3) -> bool { false }
    pub fn surface_samples(&self, spacing: Real) -> Vec<(Vec3, Vec3)> { Vec::new() }
    pub fn to_triangle_mesh(&self) -> crate::surface::TriangleMesh { crate::surface::TriangleMesh::default() }
}
