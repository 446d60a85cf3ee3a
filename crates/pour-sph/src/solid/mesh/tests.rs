//! Geometry of solid meshes: volumes, signed distances against analytic shapes, hulls,
//! samples.

use super::*;
use proptest::prelude::*;

/// The 12 triangles of the box `[lo, hi]`, outward; vertex `x + 2y + 4z` is the corner
/// with those bits high.
pub(super) fn box_mesh(lo: Vec3, hi: Vec3) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let vertices = (0..8)
        .map(|i| {
            Vec3::new(
                if i & 1 == 0 { lo.x } else { hi.x },
                if i & 2 == 0 { lo.y } else { hi.y },
                if i & 4 == 0 { lo.z } else { hi.z },
            )
        })
        .collect();
    let triangles = vec![
        [0, 2, 3],
        [0, 3, 1], // z = lo
        [4, 5, 7],
        [4, 7, 6], // z = hi
        [0, 1, 5],
        [0, 5, 4], // y = lo
        [2, 6, 7],
        [2, 7, 3], // y = hi
        [0, 4, 6],
        [0, 6, 2], // x = lo
        [1, 3, 7],
        [1, 7, 5], // x = hi
    ];
    (vertices, triangles)
}

/// The unit cube centred at the origin.
pub(super) fn unit_cube() -> SolidMesh {
    let (v, t) = box_mesh(Vec3::splat(-0.5), Vec3::splat(0.5));
    SolidMesh::from_triangles(v, t, "cube", "test").unwrap()
}

/// Analytic signed distance to the box of centre `c` and half sizes `h`.
fn box_sdf(p: Vec3, c: Vec3, h: Vec3) -> f32 {
    let q = (p - c).abs() - h;
    q.max(Vec3::ZERO).length() + q.max_element().min(0.0)
}

/// A small deterministic generator (xorshift64*), uniform in [0, 1).
pub(super) struct Rng(u64);

impl Rng {
    pub(super) fn next(&mut self) -> f32 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 40) as f32 / (1u64 << 24) as f32
    }

    pub(super) fn in_box(&mut self, lo: Vec3, hi: Vec3) -> Vec3 {
        lo + (hi - lo) * Vec3::new(self.next(), self.next(), self.next())
    }
}

#[test]
fn unit_cube_volume_and_known_distances() {
    let cube = unit_cube();
    assert!((cube.volume_m3() - 1.0).abs() < 1e-6);
    assert_eq!(cube.signed_distance(Vec3::ZERO), -0.5);
    assert!((cube.signed_distance(Vec3::new(2.0, 0.5, 0.5)) - 1.5).abs() < 1e-6);
    // Beyond a corner: the distance to it.
    let d = cube.signed_distance(Vec3::splat(1.5));
    assert!((d - 3.0f32.sqrt()).abs() < 1e-6, "{d}");
    assert!(cube.signed_distance(Vec3::NAN).is_nan());
    assert_eq!(cube.bounds().size(), Vec3::ONE);
}

#[test]
fn cube_distance_matches_the_box_near_edges_and_corners() {
    let cube = unit_cube();
    let mut rng = Rng(0x1234_5678_9abc_def1);
    let mut worst: f32 = 0.0;
    for i in 0..2000 {
        // Half anywhere around the cube, half within 0.05 of a corner or an edge.
        let p = if i % 2 == 0 {
            rng.in_box(Vec3::splat(-1.5), Vec3::splat(1.5))
        } else {
            let mut p = rng.in_box(Vec3::splat(-0.55), Vec3::splat(0.55));
            for axis in 0..(1 + i % 3 / 2) {
                let a = (i / 3 + axis) % 3;
                p[a] = p[a].signum() * (0.5 + 0.1 * (rng.next() - 0.5));
            }
            p
        };
        let exact = box_sdf(p, Vec3::ZERO, Vec3::splat(0.5));
        let d = cube.signed_distance(p);
        assert!((d - exact).abs() < 1e-5, "at {p}: {d} vs {exact}");
        assert_eq!(cube.signed_distances(&[p])[0], d);
        worst = worst.max((d - exact).abs());
    }
    assert!(worst < 1e-5);
}

#[test]
fn cube_normals_are_the_gradient_of_the_box_distance() {
    let cube = unit_cube();
    let mut rng = Rng(7);
    for _ in 0..500 {
        let p = rng.in_box(Vec3::splat(-1.0), Vec3::splat(1.0));
        let exact = box_sdf(p, Vec3::ZERO, Vec3::splat(0.5));
        if exact.abs() < 0.01 {
            continue;
        }
        let e = 1e-3;
        let grad = Vec3::new(
            box_sdf(p + Vec3::X * e, Vec3::ZERO, Vec3::splat(0.5))
                - box_sdf(p - Vec3::X * e, Vec3::ZERO, Vec3::splat(0.5)),
            box_sdf(p + Vec3::Y * e, Vec3::ZERO, Vec3::splat(0.5))
                - box_sdf(p - Vec3::Y * e, Vec3::ZERO, Vec3::splat(0.5)),
            box_sdf(p + Vec3::Z * e, Vec3::ZERO, Vec3::splat(0.5))
                - box_sdf(p - Vec3::Z * e, Vec3::ZERO, Vec3::splat(0.5)),
        ) / (2.0 * e);
        let n = cube.outward_normal(p);
        assert!((n.length() - 1.0).abs() < 1e-5);
        // Inside, the gradient jumps across the diagonal planes; away from them it is an axis.
        if exact > 0.0 || grad.length() > 0.99 {
            assert!(n.dot(grad.normalize()) > 0.999, "at {p}: {n} vs {grad}");
        }
        let c = cube.closest(p).unwrap();
        assert!((c.point + c.normal * c.signed_distance - p).length() < 1e-5);
    }
    // On a face: the face normal.
    let n = cube.outward_normal(Vec3::new(0.5, 0.1, 0.2));
    assert!((n - Vec3::X).length() < 1e-6, "{n}");
}

/// Volume of `profile` revolved in `segments` steps: Pappus, `2π ∬ r dA` with
/// `∬ r dA = Σ (rᵢ + rᵢ₊₁)(rᵢ zᵢ₊₁ − rᵢ₊₁ zᵢ)/6`, times `N sin(2π/N)/(2π)`, the ratio
/// of an N-gon's area to its circumcircle's (every horizontal slice of the mesh is one).
fn revolved_volume(profile: &[(Real, Real)], segments: usize) -> f64 {
    let n = profile.len();
    let moment: f64 = (0..n)
        .map(|i| {
            let (r0, z0) = profile[i];
            let (r1, z1) = profile[(i + 1) % n];
            let (r0, z0, r1, z1) = (r0 as f64, z0 as f64, r1 as f64, z1 as f64);
            (r0 + r1) * (r0 * z1 - r1 * z0) / 6.0
        })
        .sum();
    let k = segments as f64 * (2.0 * std::f64::consts::PI / segments as f64).sin() / 2.0;
    2.0 * k * moment
}

/// A sphere of radius `r`: a semicircle of `steps` edges from the south pole to the north.
fn sphere(r: f32, steps: usize, segments: usize) -> SolidMesh {
    let profile: Vec<(Real, Real)> = (0..=steps)
        .map(|k| {
            let phi = std::f32::consts::PI * k as f32 / steps as f32;
            if k == 0 || k == steps {
                (0.0, -r * phi.cos())
            } else {
                (r * phi.sin(), -r * phi.cos())
            }
        })
        .collect();
    SolidMesh::revolve(&profile, segments, "sphere").unwrap()
}

#[test]
fn revolved_sphere_volume_and_distance() {
    let r = 0.05;
    let s = sphere(r, 32, 64);
    let exact = 4.0 / 3.0 * std::f64::consts::PI * (r as f64).powi(3);
    assert!(
        (s.volume_m3() / exact - 1.0).abs() < 0.01,
        "{}",
        s.volume_m3() / exact
    );
    // The polygon lies inside the sphere, at most r(1 − cos(π/64)²) below it.
    let sag = r * (1.0 - (std::f32::consts::PI / 64.0).cos().powi(2));
    let mut rng = Rng(99);
    for _ in 0..2000 {
        let p = rng.in_box(Vec3::splat(-2.0 * r), Vec3::splat(2.0 * r));
        let exact = p.length() - r;
        let d = s.signed_distance(p);
        assert!(
            d >= exact - 1e-6 && d <= exact + sag + 1e-6,
            "at {p}: {d} vs {exact}"
        );
    }
    assert!((s.signed_distance(Vec3::ZERO) + r).abs() <= sag);
    assert!(s.hull_contains(Vec3::splat(0.5 * r / 3f32.sqrt())));
    assert!(!s.hull_contains(Vec3::new(0.0, 0.0, 1.01 * r)));
}

#[test]
fn cup_cavity_is_in_the_hull_and_outside_the_material() {
    let cup = cup().unwrap();
    assert!(cup.triangles().len() < 3000, "{}", cup.triangles().len());
    let b = cup.bounds();
    assert!((b.max.z - 0.10).abs() < 1e-6 && b.min.z == 0.0);
    assert!((b.max.x - 0.045).abs() < 1e-6);
    // Cavity centre: 0.041·cos(π/48) to the inner wall's flat faces, 0.044 to the floor.
    let centre = Vec3::new(0.0, 0.0, 0.05);
    assert!(cup.hull_contains(centre));
    let d = cup.signed_distance(centre);
    let wall = 0.041 * (std::f32::consts::PI / 48.0).cos();
    assert!((d - wall).abs() < 1e-5, "{d} vs {wall}");
    for z in [0.01, 0.05, 0.09] {
        let p = Vec3::new(0.02, 0.01, z);
        assert!(cup.hull_contains(p) && cup.signed_distance(p) > 0.0, "{p}");
    }
    // In the wall and the floor: material.
    assert!(cup.signed_distance(Vec3::new(0.043, 0.0, 0.05)) < -0.0019);
    assert!((cup.signed_distance(Vec3::new(0.0, 0.0, 0.003)) + 0.003).abs() < 1e-6);
    // Below and above: neither.
    for p in [Vec3::new(0.0, 0.0, -0.01), Vec3::new(0.0, 0.0, 0.2)] {
        assert!(!cup.hull_contains(p) && cup.signed_distance(p) > 0.0);
    }
    let exact = revolved_volume(&cup_profile(), BUILT_IN_SEGMENTS);
    assert!(
        (cup.volume_m3() / exact - 1.0).abs() < 1e-5,
        "{}",
        cup.volume_m3()
    );
}

#[test]
fn bottle_is_hollow_and_open_through_the_neck() {
    let bottle = bottle().unwrap();
    assert!(
        bottle.triangles().len() < 4000,
        "{}",
        bottle.triangles().len()
    );
    let b = bottle.bounds();
    assert!((b.max.z - 0.30).abs() < 1e-6 && b.min.z == 0.0);
    assert!((b.max.x - 0.040).abs() < 1e-6);
    // Cavity: body, shoulder, neck, mouth.
    for z in [0.01, 0.1, 0.21, 0.26, 0.299] {
        let p = Vec3::new(0.0, 0.0, z);
        assert!(bottle.signed_distance(p) > 0.0, "{p}");
        assert!(bottle.hull_contains(p), "{p}");
    }
    // Glass: the floor, the body wall, the neck wall, the lip.
    for p in [
        Vec3::new(0.0, 0.0, 0.003),
        Vec3::new(0.038, 0.0, 0.1),
        Vec3::new(0.0, 0.013, 0.27),
        Vec3::new(0.013, 0.0, 0.299),
    ] {
        assert!(bottle.signed_distance(p) < 0.0, "{p}");
    }
    // Outside next to the neck: outside the glass, inside the hull (under the shoulder's
    // chord) or not.
    assert!(bottle.signed_distance(Vec3::new(0.02, 0.0, 0.27)) > 0.0);
    assert!(!bottle.hull_contains(Vec3::new(0.0, 0.0, 0.31)));
    // Wall 4 mm thick: the middle of the body wall is 2 mm from both sides.
    let d = bottle.signed_distance(Vec3::new(0.038, 0.0, 0.1));
    assert!((d + 0.002).abs() < 1e-5, "{d}");
    // About 0.27 L of glass (0.6 kg).
    let exact = revolved_volume(&bottle_profile(), BUILT_IN_SEGMENTS);
    assert!(
        (bottle.volume_m3() / exact - 1.0).abs() < 1e-5,
        "{}",
        bottle.volume_m3()
    );
    assert!((2.5e-4..2.9e-4).contains(&exact), "{exact}");
}

/// Winding number of the closed mesh around `p`: the solid angles of its triangles
/// (Van Oosterom & Strackee 1983, `tan(Ω/2) = a·(b×c) / (abc + (a·b)c + (a·c)b +
/// (b·c)a)` with `a, b, c` the corners relative to `p`) over 4π; 1 inside, 0 outside.
fn winding_number(mesh: &SolidMesh, p: Vec3) -> f64 {
    let total: f64 = mesh
        .triangles()
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| (mesh.vertices()[i as usize] - p).as_dvec3());
            let (la, lb, lc) = (a.length(), b.length(), c.length());
            let det = a.dot(b.cross(c));
            let div = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
            2.0 * det.atan2(div)
        })
        .sum();
    total / (4.0 * std::f64::consts::PI)
}

#[test]
fn distance_sign_agrees_with_the_winding_number() {
    for mesh in [bottle().unwrap(), cup().unwrap(), sphere(1.0, 7, 5)] {
        let b = mesh
            .bounds()
            .padded(0.1 * mesh.bounds().size().max_element());
        let mut rng = Rng(31);
        for _ in 0..1500 {
            let p = rng.in_box(b.min, b.max);
            let d = mesh.signed_distance(p);
            let w = winding_number(&mesh, p);
            assert!((w - w.round()).abs() < 1e-6 && (w.round() == 0.0 || w.round() == 1.0));
            if d.abs() > 1e-6 {
                assert_eq!(d < 0.0, w.round() == 1.0, "{}: {p}: {d}, {w}", mesh.name());
            }
        }
    }
    // Just off the bottle's surface in every direction, at its edges and corners too.
    let bottle = bottle().unwrap();
    let mut rng = Rng(8);
    for (q, _) in bottle.surface_samples(0.01) {
        let u = (rng.in_box(Vec3::splat(-1.0), Vec3::ONE)).normalize_or(Vec3::X);
        let p = q + 3e-4 * u;
        let d = bottle.signed_distance(p);
        if d.abs() > 1e-6 {
            let w = winding_number(&bottle, p).round();
            assert_eq!(d < 0.0, w == 1.0, "{p}: {d}, {w}");
        }
    }
}

#[test]
fn hull_planes_hold_every_vertex() {
    for mesh in [
        unit_cube(),
        cup().unwrap(),
        bottle().unwrap(),
        sphere(1.0, 16, 24),
    ] {
        assert!(mesh.hull.planes.len() >= 4, "{}", mesh.name());
        for &v in mesh.vertices() {
            assert!(mesh.hull_contains(v), "{}: {v}", mesh.name());
        }
        // Each plane touches the points (no plane floats away from them).
        for &(n, d) in &mesh.hull.planes {
            let top = mesh
                .vertices()
                .iter()
                .map(|v| n.dot(v.as_dvec3()))
                .fold(f64::NEG_INFINITY, f64::max);
            assert!((top - d).abs() < 1e-6, "{}", mesh.name());
        }
    }
    let cube = unit_cube();
    assert!(cube.hull_contains(Vec3::splat(0.4)) && !cube.hull_contains(Vec3::splat(0.6)));
    assert!(!cube.hull_contains(Vec3::new(0.0, 0.0, 0.5001)));
}

#[test]
fn surface_samples_lie_on_the_surface_at_the_spacing() {
    let cube = unit_cube();
    let samples = cube.surface_samples(0.05);
    let ideal = 6.0 / (0.05f32 * 0.05);
    let ratio = samples.len() as f32 / ideal;
    assert!((0.9..1.1).contains(&ratio), "{ratio}");
    for &(p, n) in &samples {
        assert!(cube.signed_distance(p).abs() < 1e-6, "{p}");
        assert!((n.length() - 1.0).abs() < 1e-5);
        let outward = cube.outward_normal(p + 0.01 * n);
        assert!(n.dot(outward) > 0.5, "{p}: {n} vs {outward}");
    }
    // No two samples closer than 0.7 spacing.
    let mut sorted: Vec<Vec3> = samples.iter().map(|s| s.0).collect();
    sorted.sort_by(|a, b| a.x.total_cmp(&b.x));
    for (i, a) in sorted.iter().enumerate() {
        for b in sorted[i + 1..].iter().take_while(|b| b.x - a.x < 0.035) {
            assert!(a.distance(*b) >= 0.035 * (1.0 - 1e-6), "{a} {b}");
        }
    }
    // The bottle's long thin triangles and its fine rings at the lip and the heel:
    // still about area/spacing².
    let bottle = bottle().unwrap();
    let area = bottle.to_triangle_mesh().area() as f32;
    for spacing in [0.002, 0.005] {
        let n = bottle.surface_samples(spacing).len() as f32;
        let ratio = n * spacing * spacing / area;
        assert!((0.85..1.2).contains(&ratio), "{spacing}: {ratio}");
    }
    // No holes: every point of a four times finer sampling has a sample near it.
    let spacing = 0.005;
    let coarse: Vec<Vec3> = bottle
        .surface_samples(spacing)
        .iter()
        .map(|s| s.0)
        .collect();
    let mut worst: f32 = 0.0;
    for (p, _) in bottle.surface_samples(spacing / 4.0) {
        let near = coarse
            .iter()
            .map(|q| q.distance_squared(p))
            .fold(f32::INFINITY, f32::min);
        worst = worst.max(near.sqrt());
    }
    assert!(worst < spacing, "{}", worst / spacing);
    assert!(bottle.surface_samples(0.0).is_empty() && cube.surface_samples(f32::NAN).is_empty());
}

#[test]
fn triangle_mesh_is_closed_with_the_same_volume_and_unit_normals() {
    for mesh in [unit_cube(), bottle().unwrap()] {
        let t = mesh.to_triangle_mesh();
        assert!(t.is_closed_manifold());
        assert!((t.volume() - mesh.volume_m3()).abs() < 1e-9 * mesh.volume_m3().max(1.0));
        assert_eq!(t.normals.len(), t.vertices.len());
        assert!(t.normals.iter().all(|n| (n.length() - 1.0).abs() < 1e-5));
    }
}

#[test]
fn revolve_refuses_bad_profiles_and_turns_clockwise_ones_out() {
    let square = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)];
    let e = SolidMesh::revolve(&square, 2, "p").unwrap_err().to_string();
    assert!(e.contains("segments"), "{e}");
    let e = SolidMesh::revolve(&square[..2], 8, "p")
        .unwrap_err()
        .to_string();
    assert!(e.contains("at least 3"), "{e}");
    let bow_tie = [(0.0, 0.0), (1.0, 1.0), (1.0, 0.0), (0.0, 1.0)];
    let e = SolidMesh::revolve(&bow_tie, 8, "p")
        .unwrap_err()
        .to_string();
    assert!(e.contains("cross"), "{e}");
    let e = SolidMesh::revolve(&[(0.0, 0.0), (-1.0, 0.0), (0.0, 1.0)], 8, "p")
        .unwrap_err()
        .to_string();
    assert!(e.contains("r ≥ 0"), "{e}");
    let e = SolidMesh::revolve(&[(0.0, 0.0), (0.0, 1.0), (0.0, 2.0)], 8, "p")
        .unwrap_err()
        .to_string();
    assert!(e.contains("p"), "{e}");
    let ccw = SolidMesh::revolve(&square, 16, "p").unwrap();
    let mut reversed = square;
    reversed.reverse();
    let cw = SolidMesh::revolve(&reversed, 16, "p").unwrap();
    assert!((ccw.volume_m3() - cw.volume_m3()).abs() < 1e-9);
    // A 16-gon prism of circumradius 1.
    let exact = 0.5 * 16.0 * (2.0 * std::f64::consts::PI / 16.0).sin();
    assert!(
        (ccw.volume_m3() - exact).abs() < 1e-5,
        "{}",
        ccw.volume_m3()
    );
    // A torus: no poles.
    let ring = [(1.0, 0.0), (1.5, 0.0), (1.5, 0.5), (1.0, 0.5)];
    let torus = SolidMesh::revolve(&ring, 32, "torus").unwrap();
    assert!(torus.signed_distance(Vec3::new(0.0, 0.0, 0.25)) > 0.9);
    assert!(torus.signed_distance(Vec3::new(1.2, 0.0, 0.25)) < 0.0);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn box_mesh_distance_is_the_box_distance(
        c in prop::array::uniform3(-1.0f32..1.0),
        h in prop::array::uniform3(0.05f32..1.0),
        points in prop::collection::vec(prop::array::uniform3(-3.0f32..3.0), 32),
    ) {
        let (c, h) = (Vec3::from_array(c), Vec3::from_array(h));
        let (v, t) = box_mesh(c - h, c + h);
        let mesh = SolidMesh::from_triangles(v, t, "box", "test").unwrap();
        prop_assert!((mesh.volume_m3() / (8.0 * h.x * h.y * h.z) as f64 - 1.0).abs() < 1e-5);
        for p in points {
            let p = Vec3::from_array(p);
            let exact = box_sdf(p, c, h);
            let d = mesh.signed_distance(p);
            prop_assert!((d - exact).abs() < 1e-5, "at {}: {} vs {}", p, d, exact);
        }
    }

    #[test]
    fn hull_holds_every_point_of_grids_and_clouds(
        points in prop::collection::vec(prop::array::uniform3(-1.0f32..1.0), 4..200),
        grid in prop::collection::vec(prop::array::uniform3(0u8..4), 4..100),
    ) {
        // Random clouds, and points of a 4³ grid (many coplanar, collinear, repeated).
        let clouds = [
            points.iter().map(|&p| Vec3::from_array(p)).collect::<Vec<_>>(),
            grid.iter().map(|g| Vec3::from_array(g.map(|x| x as f32 * 0.25))).collect(),
        ];
        for cloud in clouds {
            let hull = super::hull::Hull::new(&cloud);
            for &p in &cloud {
                prop_assert!(hull.contains(p), "{}", p);
            }
            let centre = cloud.iter().sum::<Vec3>() / cloud.len() as f32;
            prop_assert!(hull.contains(centre));
            prop_assert!(!hull.contains(Vec3::splat(1.5)));
        }
    }
}

/// Signed-distance calls per second for the bottle over a grid of its padded box (run
/// with `--release --ignored --nocapture`).
#[test]
#[ignore]
fn signed_distance_speed() {
    let bottle = bottle().unwrap();
    let b = bottle.bounds().padded(0.02);
    let n = 100;
    let points: Vec<Vec3> = (0..n * n * n)
        .map(|i| {
            let f = Vec3::new((i % n) as f32, (i / n % n) as f32, (i / (n * n)) as f32)
                / (n - 1) as f32;
            b.min + f * b.size()
        })
        .collect();
    let start = std::time::Instant::now();
    let serial: f32 = points.iter().map(|&p| bottle.signed_distance(p)).sum();
    let one = start.elapsed().as_secs_f64();
    let start = std::time::Instant::now();
    let parallel: f32 = bottle.signed_distances(&points).iter().sum();
    let all = start.elapsed().as_secs_f64();
    assert_eq!(serial.to_bits(), parallel.to_bits());
    println!(
        "bottle ({} triangles): {:.2e} signed distances/s on one thread, {:.2e}/s on {} threads",
        bottle.triangles().len(),
        points.len() as f64 / one,
        points.len() as f64 / all,
        rayon::current_num_threads()
    );
}

#[test]
#[ignore]
fn big_mesh_setup_time() {
    let start = std::time::Instant::now();
    let s = sphere(1.0, 700, 1400);
    println!(
        "sphere of {} triangles set up in {:.2} s",
        s.triangles().len(),
        start.elapsed().as_secs_f64()
    );
    let start = std::time::Instant::now();
    let h = super::hull::Hull::new(s.vertices());
    println!(
        "hull of {} planes in {:.2} s",
        h.planes.len(),
        start.elapsed().as_secs_f64()
    );
    let start = std::time::Instant::now();
    let _ = super::sdf::Distance::new(s.vertices(), s.triangles());
    println!("bvh in {:.2} s", start.elapsed().as_secs_f64());
}

#[test]
#[ignore]
fn hull_speed() {
    let bottle = bottle().unwrap();
    let b = bottle.bounds().padded(0.0);
    let mut rng = Rng(5);
    let points: Vec<Vec3> = (0..200_000).map(|_| rng.in_box(b.min, b.max)).collect();
    let start = std::time::Instant::now();
    let inside = points.iter().filter(|&&p| bottle.hull_contains(p)).count();
    println!(
        "hull of {} planes: {:.2e} contains/s, {} of {} inside",
        bottle.hull.planes.len(),
        points.len() as f64 / start.elapsed().as_secs_f64(),
        inside,
        points.len()
    );
}

/// A line at a time gives what the points one by one give, on every line of the cavity
/// profiles' grids of the cup, the bottle and a tilted box (planes of every slope), and
/// on lines through the hulls' vertical faces.
#[test]
fn held_on_a_column_is_held_point_by_point() {
    let (v, t) = box_mesh(Vec3::new(-0.02, -0.03, 0.0), Vec3::new(0.02, 0.03, 0.05));
    let turn = glam::Quat::from_axis_angle(Vec3::new(1.0, 2.0, 0.5).normalize(), 0.7);
    let tilted: Vec<Vec3> = v.iter().map(|&p| turn * p).collect();
    let tilted = SolidMesh::from_triangles(tilted, t, "tilted box", "test").unwrap();
    for (mesh, hollow) in [
        (cup().unwrap(), true),
        (bottle().unwrap(), true),
        (tilted, false),
    ] {
        let b = mesh.bounds();
        let (nx, ny, nz) = (37, 41, 150);
        let d = b.size() / Vec3::new(nx as f32, ny as f32, nz as f32);
        let zs: Vec<f32> = (0..nz)
            .map(|k| b.min.z - 0.1 * b.size().z + (k as f32 + 0.5) * 1.2 * d.z)
            .collect();
        let mut out = vec![false; nz];
        let (mut held, mut lines) = (0, 0);
        for j in 0..=ny {
            for i in 0..=nx {
                let (x, y) = (b.min.x + i as f32 * d.x, b.min.y + j as f32 * d.y);
                mesh.held_on_column(x, y, &zs, &mut out);
                for (&z, &got) in zs.iter().zip(&out) {
                    let p = Vec3::new(x, y, z);
                    let want = mesh.hull_contains(p) && mesh.signed_distance(p) > 0.0;
                    assert_eq!(got, want, "{}: {p}", mesh.name());
                    held += got as usize;
                }
                lines += 1;
            }
        }
        // The cavities fill about half of their boxes; a box has none.
        assert_eq!(held > lines, hollow, "{}: {held} held", mesh.name());
    }
}
