//! Mesh files written and read back; particle files of every supported format read,
//! and malformed ones rejected with an error naming the file.

use pour_sph::Error;
use pour_sph::io::mesh_io::{write_mesh, write_obj, write_ply};
use pour_sph::io::points_in::read_points;
use pour_sph::math::Vec3;
use pour_sph::surface::{SurfaceParams, TriangleMesh, reconstruct_surface};
use std::path::Path;

fn blob_mesh() -> TriangleMesh {
    let mut points = Vec::new();
    for k in 0..5 {
        for j in 0..5 {
            for i in 0..5 {
                points.push(Vec3::new(i as f32, j as f32, k as f32) * 0.025);
            }
        }
    }
    reconstruct_surface(&points, &SurfaceParams::new(0.0125), None).expect("valid")
}

fn no_temporary_files(dir: &Path) {
    for e in std::fs::read_dir(dir).expect("list") {
        let name = e.expect("entry").file_name().to_string_lossy().into_owned();
        assert!(!name.contains(".tmp"), "left over: {name}");
    }
}

#[test]
fn obj_round_trip() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mesh = blob_mesh();
    let path = dir.path().join("m.obj");
    write_obj(&path, &mesh).expect("write");
    let text = std::fs::read_to_string(&path).expect("read");
    let mut vertices = Vec::new();
    let (mut normals, mut faces) = (0, Vec::new());
    for line in text.lines() {
        let w: Vec<&str> = line.split_whitespace().collect();
        match w.first() {
            Some(&"v") => vertices.push(Vec3::new(
                w[1].parse().expect("x"),
                w[2].parse().expect("y"),
                w[3].parse().expect("z"),
            )),
            Some(&"vn") => normals += 1,
            Some(&"f") => {
                let idx: Vec<u32> = w[1..]
                    .iter()
                    .map(|c| {
                        let (v, n) = c.split_once("//").expect("v//vn");
                        assert_eq!(v, n);
                        v.parse::<u32>().expect("index") - 1
                    })
                    .collect();
                faces.push([idx[0], idx[1], idx[2]]);
            }
            _ => {}
        }
    }
    assert_eq!(vertices, mesh.vertices);
    assert_eq!(normals, mesh.normals.len());
    assert_eq!(faces, mesh.triangles);
    no_temporary_files(dir.path());
}

#[test]
fn ply_round_trip() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mesh = blob_mesh();
    let path = dir.path().join("m.ply");
    write_ply(&path, &mesh).expect("write");
    assert_eq!(read_points(&path).expect("read"), mesh.vertices);
    let bytes = std::fs::read(&path).expect("read");
    let header = String::from_utf8_lossy(&bytes[..400.min(bytes.len())]).into_owned();
    assert!(header.contains(&format!("element face {}", mesh.triangles.len())));
    let header_len = header.find("end_header\n").expect("header") + "end_header\n".len();
    let expected = header_len + 24 * mesh.vertices.len() + 13 * mesh.triangles.len();
    assert_eq!(bytes.len(), expected);
    // The last face, decoded.
    let last = &bytes[bytes.len() - 13..];
    assert_eq!(last[0], 3);
    let idx: Vec<u32> = (0..3)
        .map(|k| i32::from_le_bytes(last[1 + 4 * k..5 + 4 * k].try_into().expect("4")) as u32)
        .collect();
    assert_eq!(idx, mesh.triangles.last().expect("faces").to_vec());
    no_temporary_files(dir.path());
}

#[test]
fn empty_mesh_and_bad_extension() {
    let dir = tempfile::tempdir().expect("tempdir");
    let empty = TriangleMesh::default();
    write_mesh(&dir.path().join("e.obj"), &empty).expect("obj");
    write_mesh(&dir.path().join("e.ply"), &empty).expect("ply");
    assert!(
        read_points(&dir.path().join("e.ply"))
            .expect("read")
            .is_empty()
    );
    assert!(write_mesh(&dir.path().join("e.stl"), &empty).is_err());
    assert!(matches!(
        write_mesh(&dir.path().join("no/such/dir/e.obj"), &empty),
        Err(Error::Io { .. })
    ));
}

const POINTS: [[f32; 3]; 3] = [[0.0, 1.0, 2.0], [-1.5, 0.25, 3.0], [10.0, -20.0, 0.5]];

fn expected() -> Vec<Vec3> {
    POINTS.iter().map(|&p| Vec3::from_array(p)).collect()
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).expect("write");
    p
}

/// Our particle frames: binary little-endian, x y z vx vy vz density pressure.
fn frame_bytes() -> Vec<u8> {
    let mut b = format!(
        "ply\nformat binary_little_endian 1.0\ncomment particles\nelement vertex {}\n\
         property float x\nproperty float y\nproperty float z\nproperty float vx\n\
         property float vy\nproperty float vz\nproperty float density\n\
         property float pressure\nend_header\n",
        POINTS.len()
    )
    .into_bytes();
    for p in POINTS {
        for v in [p[0], p[1], p[2], 1.0, 2.0, 3.0, 1000.0, 5.0] {
            b.extend_from_slice(&v.to_le_bytes());
        }
    }
    b
}

#[test]
fn reads_our_particle_frames() {
    let dir = tempfile::tempdir().expect("tempdir");
    let p = write(dir.path(), "frame.ply", &frame_bytes());
    assert_eq!(read_points(&p).expect("read"), expected());
}

#[test]
fn reads_ascii_ply_with_other_elements_and_types() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut text = String::from(
        "ply\nformat ascii 1.0\nelement camera 1\nproperty list uchar int ids\n\
         element vertex 3\nproperty int id\nproperty double z\nproperty double x\n\
         property list uchar float extra\nproperty double y\nelement face 0\n\
         property list uchar int vertex_indices\nend_header\n2 7 8\n",
    );
    for (i, p) in POINTS.iter().enumerate() {
        text += &format!("{i} {} {} 2 0.5 0.5 {}\n", p[2], p[0], p[1]);
    }
    let p = write(dir.path(), "a.ply", text.as_bytes());
    assert_eq!(read_points(&p).expect("read"), expected());
}

#[test]
fn reads_big_endian_ply_with_integer_and_double_coordinates() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut b = b"ply\nformat binary_big_endian 1.0\nelement vertex 2\nproperty short x\n\
                  property uchar flag\nproperty int y\nproperty double z\nend_header\n"
        .to_vec();
    for (x, y, z) in [(-3i16, 70000i32, 0.5f64), (12, -4, -2.25)] {
        b.extend_from_slice(&x.to_be_bytes());
        b.push(1);
        b.extend_from_slice(&y.to_be_bytes());
        b.extend_from_slice(&z.to_be_bytes());
    }
    let p = write(dir.path(), "be.ply", &b);
    assert_eq!(
        read_points(&p).expect("read"),
        vec![Vec3::new(-3.0, 70000.0, 0.5), Vec3::new(12.0, -4.0, -2.25)]
    );
}

#[test]
fn reads_legacy_vtk_ascii_and_binary() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut ascii = String::from(
        "# vtk DataFile Version 3.0\nparticles\nASCII\nDATASET POLYDATA\nPOINTS 3 float\n",
    );
    for p in POINTS {
        ascii += &format!("{} {} {}\n", p[0], p[1], p[2]);
    }
    ascii += "VERTICES 3 6\n1 0\n1 1\n1 2\n";
    let a = write(dir.path(), "a.vtk", ascii.as_bytes());
    assert_eq!(read_points(&a).expect("ascii"), expected());

    let mut bin = b"# vtk DataFile Version 2.0\nparticles\nBINARY\n\nDATASET UNSTRUCTURED_GRID\n\
                    POINTS 3 double\n"
        .to_vec();
    for p in POINTS {
        for v in p {
            bin.extend_from_slice(&(v as f64).to_be_bytes());
        }
    }
    bin.extend_from_slice(b"\nCELLS 0 0\n");
    let b = write(dir.path(), "b.vtk", &bin);
    assert_eq!(read_points(&b).expect("binary"), expected());
}

fn parse_error(path: &Path) -> String {
    match read_points(path) {
        Err(e @ Error::Parse { .. }) => {
            let text = e.to_string();
            let name = path
                .file_name()
                .expect("name")
                .to_string_lossy()
                .into_owned();
            assert!(text.contains(&name), "{text}");
            text
        }
        other => panic!("expected a parse error, got {other:?}"),
    }
}

#[test]
fn malformed_files_are_errors_naming_the_file() {
    let dir = tempfile::tempdir().expect("tempdir");
    let full = frame_bytes();
    let truncated = write(dir.path(), "truncated.ply", &full[..full.len() - 7]);
    assert!(parse_error(&truncated).contains("truncated"));

    let no_y = write(
        dir.path(),
        "no_y.ply",
        b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float z\n\
          end_header\n1 2\n",
    );
    assert!(parse_error(&no_y).contains("`y`"));

    let no_end = write(
        dir.path(),
        "no_end.ply",
        b"ply\nformat ascii 1.0\nelement vertex 1\n",
    );
    assert!(parse_error(&no_end).contains("end_header"));

    let short_ascii = write(
        dir.path(),
        "short.ply",
        b"ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n\
          property float z\nend_header\n1 2 3\n4 5\n",
    );
    parse_error(&short_ascii);

    let vtk = write(
        dir.path(),
        "cut.vtk",
        b"# vtk DataFile Version 3.0\nx\nBINARY\nDATASET POLYDATA\nPOINTS 10 float\n\0\0",
    );
    assert!(parse_error(&vtk).contains("truncated"));

    let grid = write(
        dir.path(),
        "grid.vtk",
        b"# vtk DataFile Version 3.0\nx\nASCII\nDATASET STRUCTURED_POINTS\n",
    );
    parse_error(&grid);

    let junk = write(dir.path(), "junk.ply", b"\x00\x01garbage");
    parse_error(&junk);

    assert!(matches!(
        read_points(&dir.path().join("missing.ply")),
        Err(Error::Io { .. })
    ));
}
