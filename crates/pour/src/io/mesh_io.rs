//! Mesh writers: Wavefront OBJ and binary little-endian PLY, written atomically.
//!
//! Both formats carry positions, per-vertex normals and triangles (counter-clockwise
//! from outside), and open as they are in Blender, ParaView, trimesh and meshio.

use crate::error::{Error, Result};
use crate::surface::TriangleMesh;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Writes a file atomically: `fill` writes into a temporary file beside `path`, which is
/// then renamed over `path`, so readers never see a half-written file. On failure the
/// temporary file is removed and `path` is left as it was.
pub fn write_atomically(
    path: &Path,
    fill: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
) -> Result<()> {
    let tmp = temporary_path(path);
    let result = (|| {
        let file = File::create(&tmp)?;
        let mut out = BufWriter::with_capacity(1 << 20, file);
        fill(&mut out)?;
        let file = out.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        drop(file);
        std::fs::rename(&tmp, path)
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(path, e)
    })
}

/// `dir/.name.tmp-PID`: hidden, in the same directory (so the rename stays on one file
/// system), distinct per process.
fn temporary_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "mesh".to_owned());
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

/// Writes `mesh` as Wavefront OBJ: `v x y z`, `vn nx ny nz`, and `f a//a b//b c//c`
/// lines (1-based indices).
pub fn write_obj(path: &Path, mesh: &TriangleMesh) -> Result<()> {
    write_atomically(path, |out| {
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
    write_atomically(path, |out| {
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
