//! Mesh writers: Wavefront OBJ and binary little-endian PLY, written atomically.
//!
//! Both formats carry positions, per-vertex normals and triangles (counter-clockwise
//! from outside), and open as they are in Blender, ParaView, trimesh and meshio.

use super::write_atomic;
use crate::error::{Error, Result};
use crate::surface::TriangleMesh;
use std::io::Write;
use std::path::Path;

/// Writes `mesh` as Wavefront OBJ: `v x y z`, `vn nx ny nz`, and `f a//a b//b c//c`
/// lines (1-based indices).
pub fn write_obj(path: &Path, mesh: &TriangleMesh) -> Result<()> {
    write_atomic(path, |out| {
        writeln!(out, "# pour surface mesh")?;
        writeln!(
            out,
            "# {} vertices, {} triangles",
            mesh.vertices.len(),
            mesh.triangles.len()
        )?;
        for v in &mesh.vertices {
            writeln!(out, "v {} {} {}", v.x, v.y, v.z)?;
        }
        for n in &mesh.normals {
            writeln!(out, "vn {} {} {}", n.x, n.y, n.z)?;
        }
        let with_normals = mesh.normals.len() == mesh.vertices.len();
        for t in &mesh.triangles {
            let [a, b, c] = t.map(|i| i + 1);
            if with_normals {
                writeln!(out, "f {a}//{a} {b}//{b} {c}//{c}")?;
            } else {
                writeln!(out, "f {a} {b} {c}")?;
            }
        }
        Ok(())
    })
}

/// Writes `mesh` as binary little-endian PLY: vertex `x y z nx ny nz` (float) and face
/// `vertex_indices` (list uchar int). Missing normals are written as zero.
pub fn write_ply(path: &Path, mesh: &TriangleMesh) -> Result<()> {
    write_atomic(path, |out| {
        write!(
            out,
            "ply\nformat binary_little_endian 1.0\ncomment pour surface mesh\n\
             element vertex {}\nproperty float x\nproperty float y\nproperty float z\n\
             property float nx\nproperty float ny\nproperty float nz\n\
             element face {}\nproperty list uchar int vertex_indices\nend_header\n",
            mesh.vertices.len(),
            mesh.triangles.len()
        )?;
        for (i, v) in mesh.vertices.iter().enumerate() {
            let n = mesh.normals.get(i).copied().unwrap_or_default();
            for x in [v.x, v.y, v.z, n.x, n.y, n.z] {
                out.write_all(&x.to_le_bytes())?;
            }
        }
        for t in &mesh.triangles {
            out.write_all(&[3u8])?;
            for &i in t {
                out.write_all(&(i as i32).to_le_bytes())?;
            }
        }
        Ok(())
    })
}

/// Writes `mesh` as OBJ or PLY by the extension of `path` (`.obj`, `.ply`, any case).
pub fn write_mesh(path: &Path, mesh: &TriangleMesh) -> Result<()> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    match ext.as_deref() {
        Some("obj") => write_obj(path, mesh),
        Some("ply") => write_ply(path, mesh),
        _ => Err(Error::invalid(
            path.display().to_string(),
            "extension",
            "mesh files must end in .obj or .ply",
        )),
    }
}
