//! Particle sets shared by the benchmarks.

use glam::Vec3;

/// A deterministic hash of `i` in [-0.5, 0.5).
fn jitter(i: u64) -> f32 {
    let mut x = i.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    x ^= x >> 31;
    x = x.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x ^= x >> 29;
    (x >> 40) as f32 / (1u64 << 24) as f32 - 0.5
}

/// About `n` particles on a cubic lattice of `spacing_m` filling a cube standing on the
/// origin, each moved by up to ±10 % of the spacing along each axis.
pub fn liquid_block(n: usize, spacing_m: f32) -> Vec<Vec3> {
    let side = (n as f64).cbrt().round().max(1.0) as usize;
    let mut out = Vec::with_capacity(side * side * side);
    let mut id = 0u64;
    for k in 0..side {
        for j in 0..side {
            for i in 0..side {
                let d = Vec3::new(jitter(3 * id), jitter(3 * id + 1), jitter(3 * id + 2));
                let p = Vec3::new(i as f32, j as f32, k as f32) + 0.2 * d;
                out.push(p * spacing_m);
                id += 1;
            }
        }
    }
    out
}

/// The liquid of the dam break: about `n` particles on a cubic lattice of `spacing_m` in
/// a column twice as tall as it is wide (2:1), standing in the corner of a closed box at
/// the origin, each moved by up to ±1 % of the spacing along each axis so that no two
/// distances tie.
pub fn dam_break_column(n: usize, spacing_m: f32) -> Vec<Vec3> {
    let side = ((n as f64 / 2.0).cbrt().round() as usize).max(1);
    let (nx, ny, nz) = (side, side, 2 * side);
    let mut out = Vec::with_capacity(nx * ny * nz);
    let mut id = 0u64;
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let d = Vec3::new(jitter(3 * id), jitter(3 * id + 1), jitter(3 * id + 2));
                let p = Vec3::new(i as f32 + 0.5, j as f32 + 0.5, k as f32 + 0.5) + 0.02 * d;
                out.push(p * spacing_m);
                id += 1;
            }
        }
    }
    out
}
