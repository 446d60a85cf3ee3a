//! Surface reconstruction of particle balls: closed, oriented, right size.

use pour_sph::math::Vec3;
use pour_sph::surface::{SurfaceParams, TriangleMesh, reconstruct_surface};
use std::f64::consts::PI;

/// A deterministic hash in [-0.5, 0.5), for lattice jitter.
fn jitter(i: u64) -> f32 {
    let mut x = i.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    x ^= x >> 31;
    x = x.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x ^= x >> 29;
    (x >> 40) as f32 / (1u64 << 24) as f32 - 0.5
}

/// Lattice points of `spacing` inside the ball, each moved by up to `jitter_frac` of the
/// spacing along each axis.
fn ball(centre: Vec3, radius: f32, spacing: f32, jitter_frac: f32) -> Vec<Vec3> {
    let n = (radius / spacing).ceil() as i32 + 1;
    let mut out = Vec::new();
    let mut id = 0u64;
    for k in -n..=n {
        for j in -n..=n {
            for i in -n..=n {
                let p = Vec3::new(i as f32 + 0.5, j as f32 + 0.5, k as f32 + 0.5) * spacing;
                if p.length() < radius {
                    let d = Vec3::new(jitter(3 * id), jitter(3 * id + 1), jitter(3 * id + 2));
                    out.push(centre + p + d * (jitter_frac * spacing));
                }
                id += 1;
            }
        }
    }
    out
}

const SPACING: f32 = 0.025;
const R: f32 = 0.25;

fn mesh(points: &[Vec3], params: &SurfaceParams) -> TriangleMesh {
    reconstruct_surface(points, params, None).expect("valid input")
}

fn assert_closed(m: &TriangleMesh) {
    assert!(!m.is_empty());
    assert_eq!(m.edge_defects(), Default::default());
    assert_eq!(m.normals.len(), m.vertices.len());
}

#[test]
fn ball_is_closed_oriented_one_piece_and_right_size() {
    let points = ball(Vec3::new(0.3, -0.2, 1.0), R, SPACING, 0.2);
    let params = SurfaceParams::new(0.5 * SPACING);
    let m = mesh(&points, &params);
    assert_closed(&m);
    assert_eq!(m.connected_components(), 1);
    let v_exact = 4.0 / 3.0 * PI * (R as f64).powi(3);
    let a_exact = 4.0 * PI * (R as f64).powi(2);
    let (v, a) = (m.volume(), m.area());
    eprintln!(
        "volume {v:.6} vs {v_exact:.6} ({:+.2}%), area {a:.5} vs {a_exact:.5} ({:+.2}%)",
        100.0 * (v / v_exact - 1.0),
        100.0 * (a / a_exact - 1.0)
    );
    assert!((v / v_exact - 1.0).abs() < 0.03, "volume {v} vs {v_exact}");
    assert!((a / a_exact - 1.0).abs() < 0.04, "area {a} vs {a_exact}");
    // Normals point outwards.
    let c = Vec3::new(0.3, -0.2, 1.0);
    let outward = m
        .vertices
        .iter()
        .zip(&m.normals)
        .filter(|(p, n)| (**p - c).dot(**n) > 0.0)
        .count();
    assert!(outward as f64 > 0.99 * m.vertices.len() as f64);
}

#[test]
fn volume_converges_as_the_cell_shrinks() {
    let points = ball(Vec3::ZERO, R, SPACING, 0.2);
    let v_exact = 4.0 / 3.0 * PI * (R as f64).powi(3);
    let errors: Vec<f64> = [1.0f32, 0.5, 0.25]
        .iter()
        .map(|&f| {
            let mut params = SurfaceParams::new(0.5 * SPACING);
            params.cell_size_m *= f;
            let m = mesh(&points, &params);
            assert_closed(&m);
            m.volume() / v_exact - 1.0
        })
        .collect();
    eprintln!("relative volume errors at cell r, r/2, r/4: {errors:?}");
    assert!(errors.iter().all(|e| e.abs() < 0.03));
    // The change from halving the cell shrinks: the mesh converges to the field's surface.
    assert!((errors[2] - errors[1]).abs() < (errors[1] - errors[0]).abs() + 1e-4);
}

#[test]
fn two_separated_balls_give_two_components() {
    let mut points = ball(Vec3::ZERO, 0.1, SPACING, 0.2);
    points.extend(ball(Vec3::new(0.35, 0.0, 0.0), 0.1, SPACING, 0.2));
    let m = mesh(&points, &SurfaceParams::new(0.5 * SPACING));
    assert_closed(&m);
    assert_eq!(m.connected_components(), 2);
}

#[test]
fn a_single_particle_gives_a_small_closed_blob() {
    let p = Vec3::new(0.01, -0.02, 0.5);
    let params = SurfaceParams::new(0.5 * SPACING);
    let m = mesh(&[p], &params);
    assert_closed(&m);
    assert_eq!(m.connected_components(), 1);
    let extent = m.bounds().size().max_element();
    assert!(
        extent > SPACING && extent < 4.0 * params.support_radius_m,
        "{extent}"
    );
    assert!(m.volume() > 0.0);
}

#[test]
fn no_particles_give_an_empty_mesh() {
    let m = mesh(&[], &SurfaceParams::new(0.01));
    assert!(m.is_empty() && m.vertices.is_empty() && m.normals.is_empty());
}

#[test]
fn output_does_not_depend_on_the_thread_count() {
    let points = ball(Vec3::new(0.05, 0.0, 0.0), 0.2, SPACING, 0.3);
    let params = SurfaceParams::new(0.5 * SPACING);
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("thread pool")
            .install(|| mesh(&points, &params))
    };
    let one = run(1);
    for threads in [2, 3, 7] {
        assert_eq!(run(threads), one, "{threads} threads");
    }
}

#[test]
fn bad_parameters_and_positions_are_errors() {
    let mut params = SurfaceParams::new(0.01);
    params.cell_size_m = 0.0;
    assert!(reconstruct_surface(&[Vec3::ZERO], &params, None).is_err());
    let params = SurfaceParams::new(0.01);
    assert!(reconstruct_surface(&[Vec3::new(f32::NAN, 0.0, 0.0)], &params, None).is_err());
    assert!(reconstruct_surface(&[Vec3::splat(1e9)], &params, None).is_err());
}

/// Liquid resting on a floor (the solid `z < 0`): the mesh's bottom is flat at the floor,
/// not bumpy above it and never below it.
#[test]
fn liquid_on_a_floor_meets_it_flush() {
    let s = SPACING;
    let r = 0.5 * s;
    let mut points = Vec::new();
    for k in 0..6 {
        for j in 0..10 {
            for i in 0..10 {
                points.push(Vec3::new(i as f32 * s, j as f32 * s, r + k as f32 * s));
            }
        }
    }
    let floor = |p: Vec3| p.z;
    let params = SurfaceParams::new(r);
    let m = reconstruct_surface(&points, &params, Some(&floor)).expect("valid");
    assert_closed(&m);
    let min_z = m.vertices.iter().map(|v| v.z).fold(f32::INFINITY, f32::min);
    assert!(min_z > -1e-4, "mesh enters the floor: {min_z}");
    // Vertices under the middle of the slab lie on the floor itself.
    let bottom: Vec<f32> = m
        .vertices
        .iter()
        .filter(|v| {
            v.z < 2.0 * r && (v.x - 4.5 * s).abs() < 3.0 * s && (v.y - 4.5 * s).abs() < 3.0 * s
        })
        .map(|v| v.z)
        .collect();
    assert!(!bottom.is_empty());
    assert!(bottom.iter().all(|z| z.abs() < 1e-4), "{bottom:?}");
    // Without the floor the bottom would hang below it.
    let free = mesh(&points, &params);
    let free_min = free
        .vertices
        .iter()
        .map(|v| v.z)
        .fold(f32::INFINITY, f32::min);
    assert!(free_min < -0.1 * r);
}

#[test]
#[ignore]
fn scan_iso() {
    let points = ball(Vec3::ZERO, R, SPACING, 0.1);
    let v_exact = 4.0 / 3.0 * PI * (R as f64).powi(3);
    let a_exact = 4.0 * PI * (R as f64).powi(2);
    eprintln!(
        "N s^3 / V = {}",
        points.len() as f64 * (SPACING as f64).powi(3) / v_exact
    );
    for cell in [1.0f32, 0.5] {
        for iso in [0.5f32, 0.55, 0.6, 0.65, 0.7] {
            let mut params = SurfaceParams::new(0.5 * SPACING);
            params.iso_value = iso;
            params.cell_size_m *= cell;
            let m = mesh(&points, &params);
            eprintln!(
                "cell {cell} iso {iso}: V {:+.2}% A {:+.2}%",
                100.0 * (m.volume() / v_exact - 1.0),
                100.0 * (m.area() / a_exact - 1.0)
            );
        }
    }
}
