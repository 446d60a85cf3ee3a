//! Surface reconstruction of particle balls: closed, oriented, right size.

use pour::math::Vec3;
use pour::surface::{SurfaceParams, TriangleMesh, reconstruct_surface};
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
