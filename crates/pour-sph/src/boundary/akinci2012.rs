//! Boundary particles of Akinci, Ihmsen, Akinci, Solenthaler & Teschner 2012,
//! "Versatile rigid-fluid coupling for incompressible SPH" (ACM TOG 31(4)).
//!
//! The walls are sampled with particles *on* their surfaces. Each boundary particle b
//! gets the volume it stands for from its boundary neighbours k (eq. 4):
//!
//!   V_b = 1 / Σ_k W(x_b − x_k),
//!
//! so that a densely sampled patch counts no more than a sparse one. The liquid sees it
//! as mass ψ_b = ρ0 V_b (eq. 5) in its density,
//!
//!   ρ_i = Σ_j m_j W_ij + Σ_b ρ0 V_b W_ib      (eq. 6),
//!
//! and in its pressure force, with the boundary's pressure mirrored from the particle's
//! own (eq. 10): a_i ← −Σ_b ψ_b (p_i/ρ_i²) ∇W_ib.
//!
//! Where the samples lie. A liquid particle of the first layer at rest is half a spacing
//! s from the wall; the layers the wall stands in for would be at s/2, 3s/2, … behind the
//! wall surface. Our samples lie on the wall's surfaces moved s/2 into the material
//! (where the first mirrored layer would be), so that the first liquid layer sees the
//! wall as it would see more liquid. Samples on the surface itself would be so close
//! that the liquid's density would *fall* as a particle approached the wall once the
//! volumes are scaled for rest (the wall's share grows more slowly than the liquid's
//! shrinks), and it could sink into the wall; moved in by s/2 the density rises all the
//! way to the surface. One factor γ (our calibration, not in the paper; γ ≈ 0.70 for the
//! cubic spline with h = 2s) scales every volume, V_b = γ / Σ_k W(x_b − x_k), so that a
//! cubic lattice of liquid against a flat wall has ρ = ρ0 in its first layer too. Liquid
//! at rest against a wall thus has the rest density and no gap: its volume ends at the
//! wall surface. (The density alone does not fix the arrangement: liquid poured against
//! a wall can also settle with its first layer on the wall surface, where the guard holds
//! it, at ρ0 too; it then rests about half a spacing low — `docs/validation.md`, fill.)

use crate::kernel::CubicSpline;
use crate::math::{Aabb, Real, Vec3};
use crate::neighbors::{NeighborMethod, NeighborSearch};
use rayon::prelude::*;

/// Static boundary particles with their volumes, and a search over them.
#[derive(Clone, Debug)]
pub struct AkinciBoundary {
    position: Vec<Vec3>,
    volume_m3: Vec<Real>,
    search: NeighborSearch,
    kernel: CubicSpline,
}

impl AkinciBoundary {
    /// Boundary particles at `points`, sampled about `spacing` apart (m) on the walls'
    /// surfaces moved `spacing`/2 into the material; their volumes from the kernel
    /// `kernel` (eq. 4, scaled by [`flat_wall_scale`]).
    pub fn new(points: Vec<Vec3>, spacing: Real, kernel: &CubicSpline) -> Self {
        let gamma = flat_wall_scale(kernel, spacing);
        let mut search = NeighborSearch::new(NeighborMethod::Exact, kernel.h);
        // The points are finite and bounded (they come from the scene's geometry); a
        // failed update leaves an empty grid, so the boundary would be missing: fall
        // back to no particles rather than panic.
        let position = if search.update(&points) {
            points
        } else {
            let empty = Vec::new();
            search.update(&empty);
            empty
        };
        let volume_m3 = position
            .par_iter()
            .map(|&x_b| {
                let mut sum = 0.0;
                search.for_each_neighbor(x_b, &position, |_, _, q2| sum += kernel.value(q2.sqrt()));
                if sum > 0.0 { gamma / sum } else { 0.0 }
            })
            .collect();
        Self {
            position,
            volume_m3,
            search,
            kernel: *kernel,
        }
    }

    /// An open box: the floor and four side walls of `bounds` up to `height_m` above the
    /// floor, sampled `spacing` (m) apart, each moved `spacing`/2 outwards (into the
    /// material).
    pub fn for_box(bounds: Aabb, height_m: Real, spacing: Real, kernel: &CubicSpline) -> Self {
        Self::new(box_points(bounds, height_m, spacing), spacing, kernel)
    }

    /// The kernel the volumes are for.
    pub fn kernel(&self) -> &CubicSpline {
        &self.kernel
    }

    /// Number of boundary particles.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Positions (m).
    pub fn positions(&self) -> &[Vec3] {
        &self.position
    }

    /// Volumes V_b (m³).
    pub fn volumes_m3(&self) -> &[Real] {
        &self.volume_m3
    }

    /// Calls `f(V_b, x − x_b, |x − x_b|²)` for every boundary particle b within the
    /// support radius of `x`.
    #[inline]
    pub fn for_each_neighbor(&self, x: Vec3, mut f: impl FnMut(Real, Vec3, Real)) {
        self.search
            .for_each_neighbor(x, &self.position, |b, r, q2| f(self.volume_m3[b], r, q2));
    }
}

/// The factor γ of the boundary volumes: for a cubic lattice of spacing `s` filling the
/// half-space z > 0 (layers at z = s/2, 3s/2, …) above a wall z < 0 sampled on a square
/// lattice of spacing `s` in the plane z = −s/2, the γ for which the first layer's
/// density sum is 1: γ = (1 − Σ_j V W_0j) / Σ_b W_0b/Σ_k W_bk.
pub fn flat_wall_scale(kernel: &CubicSpline, s: Real) -> Real {
    let reach = (kernel.h / s).ceil() as i32 + 1;
    let v = s * s * s;
    let x0 = Vec3::new(0.0, 0.0, 0.5 * s);
    let (mut fluid, mut wall_sum) = (0.0f64, 0.0f64);
    // Σ_k W_bk is the same for every sample of an infinite plane.
    let mut plane = 0.0f64;
    for i in -reach..=reach {
        for j in -reach..=reach {
            let r = Vec3::new(i as Real, j as Real, -0.5) * s;
            plane += kernel.value((Vec3::new(i as Real, j as Real, 0.0) * s).length()) as f64;
            wall_sum += kernel.value((x0 - r).length()) as f64;
            for l in 0..=reach {
                let x = Vec3::new(i as Real, j as Real, l as Real + 0.5) * s;
                fluid += (v * kernel.value((x0 - x).length())) as f64;
            }
        }
    }
    let wall = wall_sum / plane;
    if wall > 0.0 {
        ((1.0 - fluid) / wall).max(0.0) as Real
    } else {
        1.0
    }
}

/// Points on the floor and the four side walls of `bounds`, up to `height` above the
/// floor, about `spacing` apart, moved `spacing`/2 outwards.
fn box_points(bounds: Aabb, height: Real, spacing: Real) -> Vec<Vec3> {
    let inset = Vec3::splat(0.5 * spacing);
    let (lo, hi) = (bounds.min - inset, bounds.max + inset);
    let steps = |len: Real| ((len / spacing).round() as usize).max(1);
    let (nx, ny, nz) = (
        steps(hi.x - lo.x),
        steps(hi.y - lo.y),
        steps(height.max(0.0) + 0.5 * spacing),
    );
    let at = |a: Real, b: Real, n: usize, k: usize| a + (b - a) * k as Real / n as Real;
    let mut out = Vec::new();
    for i in 0..=nx {
        for j in 0..=ny {
            out.push(Vec3::new(
                at(lo.x, hi.x, nx, i),
                at(lo.y, hi.y, ny, j),
                lo.z,
            ));
        }
    }
    for k in 1..=nz {
        let z = at(lo.z, lo.z + height + 0.5 * spacing, nz, k);
        for j in 0..=ny {
            let y = at(lo.y, hi.y, ny, j);
            out.push(Vec3::new(lo.x, y, z));
            out.push(Vec3::new(hi.x, y, z));
        }
        for i in 1..nx {
            let x = at(lo.x, hi.x, nx, i);
            out.push(Vec3::new(x, lo.y, z));
            out.push(Vec3::new(x, hi.y, z));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_flat_wall_fills_the_missing_half_of_a_neighbourhood() {
        // Liquid on a cubic lattice of spacing s above a floor sampled at s: the density
        // sum of a particle in the first layer (s/2 above the floor) is ≈ ρ0.
        let s = 0.02f32;
        let k = CubicSpline::new(2.0 * s);
        let bounds = Aabb {
            min: Vec3::new(-0.3, -0.3, 0.0),
            max: Vec3::new(0.3, 0.3, 0.3),
        };
        let boundary = AkinciBoundary::for_box(bounds, 0.0, s, &k);
        let v = s * s * s;
        let x0 = Vec3::new(0.0, 0.0, 0.5 * s);
        let mut fluid = 0.0;
        for i in -3..=3 {
            for j in -3..=3 {
                for l in 0..=4 {
                    let r = x0 - Vec3::new(i as f32 * s, j as f32 * s, (l as f32 + 0.5) * s);
                    fluid += v * k.value(r.length());
                }
            }
        }
        let mut wall = 0.0;
        boundary.for_each_neighbor(x0, |vb, _, q2| wall += vb * k.value(q2.sqrt()));
        let total = fluid + wall;
        assert!(wall > 0.1, "the wall term is missing: {wall}");
        assert!(
            (total - 1.0).abs() < 0.05,
            "fluid {fluid} + wall {wall} = {total}"
        );
    }
}
