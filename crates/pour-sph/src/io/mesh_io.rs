//! Mesh writers: VTU, Wavefront OBJ and binary little-endian PLY, written atomically.
//!
//! All three carry positions, per-vertex normals and triangles (counter-clockwise from
//! outside), and open as they are in ParaView, Blender, trimesh and meshio. Coordinates
//! are z up in every format. OBJ has no up axis of its own and Blender's OBJ importer
//! assumes y up by default: choose *Up: Z, Forward: Y* there (or import the PLY, or use
//! `tools/blender/pour_import.py`, which handles it).

use super::{vtu, write_atomic};
use crate::error::{Error, Result};
use crate::surface::TriangleMesh;
use std::io::Write;
use std::path::Path;

/// Writes `mesh` as Wavefront OBJ: `v x y z`, `vn nx ny nz`, and `f a//a b//b c//c`
/// lines (1-based indices).
pub fn write_obj(path: &Path, mesh: &TriangleMesh) -> Result<()> {
    write_atomic(path, |out| {
        writeln!(
            out,
            "# pour mesh: metres, z up (in Blender's OBJ import: Up Z, Forward Y)"
        )?;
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

/// Writes `mesh` as a VTK XML unstructured grid of triangles with a `normals` point
/// array; `time_s`, when given, is its `TimeValue`.
pub fn write_vtu_mesh(path: &Path, mesh: &TriangleMesh, time_s: Option<f64>) -> Result<()> {
    let normals: Vec<f32> = if mesh.normals.len() == mesh.vertices.len() {
        mesh.normals.iter().flat_map(|n| n.to_array()).collect()
    } else {
        vec![0.0; 3 * mesh.vertices.len()]
    };
    write_atomic(path, |w| {
        vtu::write_vtu(
            w,
            &mesh.vertices,
            &[vtu::PointArray::F32 {
                name: "normals",
                components: 3,
                values: &normals,
            }],
            vtu::Cells::Triangles(&mesh.triangles),
            time_s,
        )
    })
}

/// A mesh file format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MeshFormat {
    /// VTK XML unstructured grid of triangles.
    Vtu,
    /// Binary little-endian PLY.
    Ply,
    /// Wavefront OBJ.
    Obj,
}

impl MeshFormat {
    /// Every format.
    pub const ALL: [MeshFormat; 3] = [Self::Vtu, Self::Ply, Self::Obj];

    /// The file extension (no dot).
    pub fn extension(self) -> &'static str {
        match self {
            Self::Vtu => "vtu",
            Self::Ply => "ply",
            Self::Obj => "obj",
        }
    }

    /// The format of a file name's extension (any case), if it is one.
    pub fn from_path(path: &Path) -> Option<Self> {
        let ext = path.extension()?.to_string_lossy().to_ascii_lowercase();
        Self::ALL.into_iter().find(|f| f.extension() == ext)
    }
}

/// Writes `mesh` as VTU, OBJ or PLY by the extension of `path` (any case).
pub fn write_mesh(path: &Path, mesh: &TriangleMesh) -> Result<()> {
    write_mesh_at(path, mesh, None)
}

/// [`write_mesh`], with the simulated time for a VTU's `TimeValue`.
pub fn write_mesh_at(path: &Path, mesh: &TriangleMesh, time_s: Option<f64>) -> Result<()> {
    match MeshFormat::from_path(path) {
        Some(MeshFormat::Obj) => write_obj(path, mesh),
        Some(MeshFormat::Ply) => write_ply(path, mesh),
        Some(MeshFormat::Vtu) => write_vtu_mesh(path, mesh, time_s),
        None => Err(Error::invalid(
            path.display().to_string(),
            "extension",
            "mesh files must end in .vtu, .obj or .ply",
        )),
    }
}
