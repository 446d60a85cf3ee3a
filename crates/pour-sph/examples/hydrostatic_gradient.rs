//! Why the hydrostatic tank's pressure slope is off ρ0 g, and whether kernel-gradient
//! correction (Bonet & Lok 1999) would help: on the `water` tank of
//! `pour validate hydrostatic` (5 mm, 20³ particles) settled for `T` seconds (first
//! argument, default 2), the slope k of a linear κ = k (H − z) that the DFSPH pressure
//! force −Σ_j V (κ_i + κ_j) ∇W_ij needs to hold each interior particle up, as k/g − 1:
//! with ∇W_ij as it is, with ½(L_i + L_j) ∇W_ij, and with L_i ∇W_ij, where L_i is the
//! inverse of B_i = Σ_j V ∇W_ij ⊗ (x_j − x_i); and the share of the zeroth-order part
//! −2κ_i Σ_j V ∇W_ij. Printed for the starting lattice and at T/2 and T.
//!
//! `cargo run --release -p pour-sph --example hydrostatic_gradient -- 2`
use glam::{Mat3, Vec3};
use pour_sph::kernel::CubicSpline;
use pour_sph::math::Aabb;
use pour_sph::neighbors::{NeighborMethod, NeighborSearch};
use pour_sph::preset::Preset;
use pour_sph::validation::dam_break;
use pour_sph::validation::tank::{Tank, lattice};

fn main() {
    let duration_s: f64 = std::env::args()
        .nth(1)
        .map(|a| a.parse().expect("a duration in seconds"))
        .unwrap_or(2.0);
    let model = dam_break::with_spacing(Preset::Water.defaults(), 0.005);
    let s = model.rest_spacing_m();
    let n = 20usize;
    let w = n as f32 * s;
    let bounds = Aabb {
        min: Vec3::ZERO,
        max: Vec3::new(w, w, 3.0 * w),
    };
    let start = lattice(Vec3::ZERO, [n, n, n], s);
    let mut tank = Tank::new(model, bounds, 1.5 * w, &start).expect("the tank");
    let h = model.support_radius_m();
    let surface_m = start.len() as f32 * s * s * s / (w * w);
    report(&start, "lattice", h, s, w, surface_m);
    for t in [0.5 * duration_s, duration_s] {
        while tank.time_s() < t - 1e-9 {
            let next = (tank.time_s() + 0.01).min(t);
            tank.advance_to(next).expect("the tank runs");
        }
        let positions = tank.particles().position.clone();
        report(&positions, &format!("t = {t} s"), h, s, w, surface_m);
    }
}

/// Prints the slopes for the particles at `x` (one support radius `h` or more from the
/// walls, the floor and the surface at `surface_m`).
fn report(x: &[Vec3], label: &str, h: f32, s: f32, w: f32, surface_m: f32) {
    let kernel = CubicSpline::new(h);
    let volume = s * s * s;
    let mut search = NeighborSearch::new(NeighborMethod::Exact, h);
    assert!(search.update(x));
    let gradients = |i: usize, f: &mut dyn FnMut(usize, Vec3)| {
        search.for_each_neighbor_of(i, x, |j, r, q2| {
            if j != i {
                f(j, kernel.gradient(r, q2.sqrt()) * volume);
            }
        });
    };
    let correction: Vec<Mat3> = (0..x.len())
        .map(|i| {
            let mut b = Mat3::ZERO;
            gradients(i, &mut |j, g| {
                let d = x[j] - x[i];
                b += Mat3::from_cols(g * d.x, g * d.y, g * d.z);
            });
            if b.determinant().abs() > 1e-3 {
                b.inverse()
            } else {
                Mat3::IDENTITY
            }
        })
        .collect();
    let interior = |p: Vec3| {
        p.x >= h && p.x <= w - h && p.y >= h && p.y <= w - h && p.z >= h && surface_m - p.z >= h
    };
    let mut sums = [0.0f64; 5];
    let mut count = 0.0f64;
    for i in (0..x.len()).filter(|&i| interior(x[i])) {
        let kappa_i = surface_m - x[i].z;
        let mut forces = [Vec3::ZERO; 4];
        gradients(i, &mut |j, g| {
            let pair = kappa_i + surface_m - x[j].z;
            forces[0] -= g * pair;
            forces[1] -= ((correction[i] + correction[j]) * 0.5 * g) * pair;
            forces[2] -= (correction[i] * g) * pair;
            forces[3] -= g * (2.0 * kappa_i);
        });
        // k a_z = g for κ = k (H − z) with k = 1: k/g − 1 = 1/a_z − 1.
        for (sum, a) in sums.iter_mut().zip(&forces[..3]) {
            *sum += 1.0 / a.z as f64 - 1.0;
        }
        sums[3] += forces[3].z as f64;
        sums[4] += correction[i].z_axis.z as f64;
        count += 1.0;
    }
    let pct = |k: usize| 100.0 * sums[k] / count;
    println!(
        "{label}: {count} interior particles; slope needed: as is {:+.3} %, \
         ½(L_i + L_j) {:+.3} %, L_i {:+.3} %; zeroth-order share {:+.3} %; mean L_zz {:.4}",
        pct(0),
        pct(1),
        pct(2),
        pct(3),
        sums[4] / count
    );
}
