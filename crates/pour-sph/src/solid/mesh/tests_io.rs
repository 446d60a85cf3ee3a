//! Reading and checking solid meshes: errors for bad meshes and files, round trips,
//! and the shipped built-in meshes.

use super::tests::{box_mesh, unit_cube};
use super::*;
use std::path::PathBuf;

fn cube_soup() -> (Vec<Vec3>, Vec<[u32; 3]>) {
    box_mesh(Vec3::ZERO, Vec3::ONE)
}

/// The message of an `InvalidInput` error for file `name`, or panics.
fn invalid(result: Result<SolidMesh>, name: &str) -> String {
    match result {
        Err(Error::InvalidInput {
            file,
            field,
            message,
        }) => {
            assert_eq!(file, name);
            assert!(!field.is_empty());
            message
        }
        other => panic!("expected InvalidInput for {name}, got {other:?}"),
    }
}

/// The message of a `Parse` error for file `name`, or panics.
fn parse_error(result: Result<SolidMesh>, name: &str) -> String {
    match result {
        Err(Error::Parse { file, message }) => {
            assert_eq!(file, name);
            message
        }
        other => panic!("expected Parse for {name}, got {other:?}"),
    }
}

#[test]
fn a_cube_with_a_hole_is_not_closed_and_the_edge_is_named() {
    let (v, mut t) = cube_soup();
    t.remove(0); // [0, 2, 3]: edges 1–3, 3–4, 4–1 lose a side; [0, 3, 1] is now triangle 1
    let m = invalid(
        SolidMesh::from_triangles(v, t, "holed", "solid[0].file"),
        "holed",
    );
    assert!(m.contains("not closed"), "{m}");
    assert!(m.contains("edge 1–4 ((0, 0, 0) to (1, 1, 0))"), "{m}");
    assert!(m.contains("belongs to 1 triangle (1)"), "{m}");
}

#[test]
fn a_flipped_triangle_is_not_consistently_oriented() {
    let (v, mut t) = cube_soup();
    t[3].swap(1, 2);
    let m = invalid(SolidMesh::from_triangles(v, t, "flip", "f"), "flip");
    assert!(m.contains("not consistently oriented"), "{m}");
    assert!(m.contains("triangles 3 and 4 both run edge 8–5"), "{m}");
}

#[test]
fn an_edge_of_three_triangles_is_refused() {
    let (mut v, mut t) = cube_soup();
    // A fin on edge 1–2 (vertices 0 and 1): used by three triangles then.
    v.push(Vec3::new(0.5, -1.0, -1.0));
    t.push([0, 8, 1]);
    t.push([1, 8, 0]);
    let m = invalid(SolidMesh::from_triangles(v, t, "fin", "f"), "fin");
    assert!(m.contains("belongs to 4 triangles"), "{m}");
}

#[test]
fn an_inside_out_cube_is_turned_out() {
    let (v, mut t) = cube_soup();
    for tri in &mut t {
        tri.swap(0, 1);
    }
    let cube = SolidMesh::from_triangles(v, t, "inside-out", "f").unwrap();
    assert!((cube.volume_m3() - 1.0).abs() < 1e-6);
    assert!((cube.signed_distance(Vec3::splat(0.5)) + 0.5).abs() < 1e-6);
    assert!((cube.signed_distance(Vec3::new(0.5, 0.5, 3.0)) - 2.0).abs() < 1e-6);
    assert!(cube.to_triangle_mesh().volume() > 0.0);
}

#[test]
fn bad_triangle_lists_are_refused_by_name() {
    let (v, t) = cube_soup();
    let m = invalid(
        SolidMesh::from_triangles(v.clone(), vec![], "none", "f"),
        "none",
    );
    assert!(m.contains("no triangles"), "{m}");
    let mut bad = t.clone();
    bad[5][2] = 8;
    let m = invalid(
        SolidMesh::from_triangles(v.clone(), bad, "range", "f"),
        "range",
    );
    assert!(
        m.contains("triangle 6 uses vertex 9, but there are only 8"),
        "{m}"
    );
    let mut nan = v.clone();
    nan[3].y = f32::NAN;
    let m = invalid(SolidMesh::from_triangles(nan, t.clone(), "nan", "f"), "nan");
    assert!(m.contains("vertex 4 is not finite"), "{m}");
    // Two sides of one triangle: closed and oriented, but flat.
    let flat = SolidMesh::from_triangles(v.clone(), vec![[0, 1, 2], [0, 2, 1]], "flat", "f");
    assert!(invalid(flat, "flat").contains("no volume"));
    let m = invalid(
        SolidMesh::from_triangles(v.clone(), vec![[0, 0, 1]], "dot", "f"),
        "dot",
    );
    assert!(m.contains("zero area"), "{m}");
}

#[test]
fn zero_area_triangles_are_dropped_unless_they_close_the_mesh() {
    let (mut v, mut t) = cube_soup();
    // A repeated index: no area, its edges cancel.
    t.push([2, 2, 5]);
    let cube = SolidMesh::from_triangles(v.clone(), t.clone(), "dup", "f").unwrap();
    assert_eq!(cube.triangles().len(), 12);
    // An unused vertex is dropped.
    v.push(Vec3::splat(9.0));
    let cube = SolidMesh::from_triangles(v.clone(), t.clone(), "extra", "f").unwrap();
    assert_eq!(cube.vertices().len(), 8);
    assert_eq!(cube.bounds().max, Vec3::ONE);
    // Split bottom edge 0–1 at its middle m = 8 (a T-junction filled by a sliver): the
    // sliver (0, m, 1) has zero area, and without it the bottom face is open.
    v[8] = Vec3::new(0.5, 0.0, 0.0);
    let mut t: Vec<[u32; 3]> = cube_soup().1;
    t[1] = [0, 3, 8]; // z = 0: [0, 3, 1] split at m
    t.push([8, 3, 1]);
    t.push([0, 8, 1]);
    let m = invalid(SolidMesh::from_triangles(v, t, "sliver", "f"), "sliver");
    assert!(
        m.contains("not closed") && m.contains("1 zero-area triangle was dropped"),
        "{m}"
    );
}

#[test]
fn broken_files_are_refused_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name);
    let name = |p: &PathBuf| p.display().to_string();
    let write = |p: &PathBuf, bytes: &[u8]| std::fs::write(p, bytes).unwrap();

    let obj = path("range.obj");
    write(&obj, b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n");
    let m = parse_error(
        SolidMesh::from_file(&obj, 1.0, Vec3::ZERO, "s"),
        &name(&obj),
    );
    assert!(
        m.contains("line 4") && m.contains("index 4 is out of range"),
        "{m}"
    );
    write(&obj, b"v 0 0 0\nf 1 2 -3\n");
    let m = parse_error(
        SolidMesh::from_file(&obj, 1.0, Vec3::ZERO, "s"),
        &name(&obj),
    );
    assert!(m.contains("before the first vertex"), "{m}");
    write(&obj, b"v 0 zero 0\n");
    let m = parse_error(
        SolidMesh::from_file(&obj, 1.0, Vec3::ZERO, "s"),
        &name(&obj),
    );
    assert!(m.contains("line 1") && m.contains("`zero`"), "{m}");
    write(&obj, b"v 0 0 0\nv 1 0 0\nf 1 2\n");
    let m = parse_error(
        SolidMesh::from_file(&obj, 1.0, Vec3::ZERO, "s"),
        &name(&obj),
    );
    assert!(m.contains("at least 3"), "{m}");
    write(&obj, b"# only vertices\nv 0 0 0\n");
    let m = invalid(
        SolidMesh::from_file(&obj, 1.0, Vec3::ZERO, "s"),
        &name(&obj),
    );
    assert!(m.contains("no triangles"), "{m}");

    let stl = path("cut.stl");
    let mut bytes = binary_stl(&unit_cube());
    bytes.truncate(bytes.len() - 7);
    write(&stl, &bytes);
    let m = parse_error(
        SolidMesh::from_file(&stl, 1.0, Vec3::ZERO, "s"),
        &name(&stl),
    );
    assert!(m.contains("truncated") && m.contains("12 triangles"), "{m}");
    write(
        &stl,
        b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n",
    );
    let m = parse_error(
        SolidMesh::from_file(&stl, 1.0, Vec3::ZERO, "s"),
        &name(&stl),
    );
    assert!(m.contains("endloop"), "{m}");
    write(&stl, b"hello");
    let m = parse_error(
        SolidMesh::from_file(&stl, 1.0, Vec3::ZERO, "s"),
        &name(&stl),
    );
    assert!(m.contains("not an STL"), "{m}");

    for empty in ["empty.obj", "empty.STL"] {
        let p = path(empty);
        write(&p, b" \n");
        let m = parse_error(SolidMesh::from_file(&p, 1.0, Vec3::ZERO, "s"), &name(&p));
        assert!(m.contains("empty"), "{m}");
    }
    let ply = path("mesh.ply");
    let m = invalid(
        SolidMesh::from_file(&ply, 1.0, Vec3::ZERO, "s"),
        &name(&ply),
    );
    assert!(m.contains(".obj or .stl"), "{m}");
    let missing = path("missing.obj");
    assert!(matches!(
        SolidMesh::from_file(&missing, 1.0, Vec3::ZERO, "s"),
        Err(Error::Io { .. })
    ));
    let m = invalid(
        SolidMesh::from_bytes(b"", "mem", "obj", 0.0, Vec3::ZERO, "s"),
        "mem",
    );
    assert!(m.contains("scale"), "{m}");
}

/// ASCII STL text of `mesh`, with zero facet normals (which the reader ignores).
fn ascii_stl(mesh: &SolidMesh) -> String {
    let mut s = String::from("solid test\n");
    for t in mesh.triangles() {
        s.push_str("  facet normal 0 0 0\n    outer loop\n");
        for &i in t {
            let v = mesh.vertices()[i as usize];
            s.push_str(&format!("      vertex {} {} {}\n", v.x, v.y, v.z));
        }
        s.push_str("    endloop\n  endfacet\n");
    }
    s.push_str("endsolid test\n");
    s
}

/// Binary STL bytes of `mesh`; the header starts with `solid` to test the detection.
fn binary_stl(mesh: &SolidMesh) -> Vec<u8> {
    let mut b = vec![0u8; 80];
    b[..11].copy_from_slice(b"solid trick");
    b.extend((mesh.triangles().len() as u32).to_le_bytes());
    for t in mesh.triangles() {
        b.extend([0u8; 12]);
        for &i in t {
            for x in mesh.vertices()[i as usize].to_array() {
                b.extend(x.to_le_bytes());
            }
        }
        b.extend([0u8; 2]);
    }
    b
}

#[test]
fn obj_and_stl_round_trips_keep_the_volume() {
    let dir = tempfile::tempdir().unwrap();
    for mesh in [unit_cube(), bottle().unwrap()] {
        let files = [
            ("m.obj", mesh.to_obj().into_bytes()),
            ("m.stl", ascii_stl(&mesh).into_bytes()),
            ("m.STL", binary_stl(&mesh)),
        ];
        for (file, bytes) in files {
            let path = dir.path().join(file);
            std::fs::write(&path, &bytes).unwrap();
            let read = SolidMesh::from_file(&path, 1.0, Vec3::ZERO, "s").unwrap();
            assert_eq!(read.triangles().len(), mesh.triangles().len(), "{file}");
            assert_eq!(read.vertices().len(), mesh.vertices().len(), "{file}");
            assert!(
                (read.volume_m3() - mesh.volume_m3()).abs() < 1e-12,
                "{file}"
            );
            let moved = SolidMesh::from_file(&path, 2.0, Vec3::new(1.0, 0.0, 0.0), "s").unwrap();
            assert!((moved.volume_m3() / mesh.volume_m3() - 8.0).abs() < 1e-6);
            assert!((moved.bounds().min - (2.0 * mesh.bounds().min + Vec3::X)).length() < 1e-6);
            let mirrored = SolidMesh::from_file(&path, -1.0, Vec3::ZERO, "s").unwrap();
            assert!((mirrored.volume_m3() - mesh.volume_m3()).abs() < 1e-12);
        }
    }
}

#[test]
fn obj_polygons_slashes_and_negative_indices() {
    // The unit cube as six quads with every index form OBJ allows.
    let text = "# cube\no cube\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\n\
                v 0 0 1\nv 1 0 1\nv 0 1 1\nv 1 1 1 1.0\nvt 0 0\nvn 0 0 1\n\
                usemtl glass\ns off\n\
                f 1 3 4 2\nf 5/1 6/1 8/1 7/1\nf 1//1 2//1 6//1 5//1\n\
                f 3/1/1 7/1/1 8/1/1 4/1/1\nf -8 -4 -2 -6\nf 2 4 8 6\n";
    let cube =
        SolidMesh::from_bytes(text.as_bytes(), "quads", ".OBJ", 1.0, Vec3::ZERO, "s").unwrap();
    assert_eq!(cube.triangles().len(), 12);
    assert!((cube.volume_m3() - 1.0).abs() < 1e-6);
    assert!((cube.signed_distance(Vec3::splat(0.5)) + 0.5).abs() < 1e-6);
    // Faces before their vertices are accepted.
    let late = "f 1 2 3\nf 1 3 4\nf 1 4 2\nf 2 4 3\nv 0 0 0\nv 0 1 0\nv 1 0 0\nv 0 0 1\n";
    let tet = SolidMesh::from_bytes(late.as_bytes(), "late", "obj", 1.0, Vec3::ZERO, "s").unwrap();
    assert!((tet.volume_m3() - 1.0 / 6.0).abs() < 1e-7);
}

fn shipped(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("scenes/meshes")
        .join(name)
}

#[test]
fn shipped_meshes_load_closed_and_equal_their_generators() {
    for (file, made) in [("bottle.obj", bottle()), ("cup.obj", cup())] {
        let made = made.unwrap();
        let read = SolidMesh::from_file(&shipped(file), 1.0, Vec3::ZERO, "s").unwrap();
        assert!(read.to_triangle_mesh().is_closed_manifold(), "{file}");
        assert_eq!(read.triangles(), made.triangles(), "{file}");
        assert_eq!(read.vertices().len(), made.vertices().len(), "{file}");
        for (a, b) in read.vertices().iter().zip(made.vertices()) {
            assert!((*a - *b).abs().max_element() <= 1e-6, "{file}: {a} vs {b}");
        }
        assert!((read.volume_m3() / made.volume_m3() - 1.0).abs() < 1e-6);
    }
}

/// Rewrites `scenes/meshes/{bottle,cup}.obj` from their generators (run with
/// `cargo test -p pour-sph --lib regenerate_shipped_meshes -- --ignored`).
#[test]
#[ignore]
fn regenerate_shipped_meshes() {
    for (file, made) in [("bottle.obj", bottle()), ("cup.obj", cup())] {
        let path = shipped(file);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, made.unwrap().to_obj()).unwrap();
    }
}
