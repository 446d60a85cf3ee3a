//! The paper's collision response (§3.3, eq. 8) with fixed particles lining the walls.
//!
//! For a liquid particle at x with velocity v, each fixed particle b within the contact
//! distance R = r_fixed + r_liquid gives a penetration depth d_b = R − N_b·(x − x_b),
//! measured along b's wall normal N_b (so a flat wall acts as a plane, not as a row of
//! bumps). Their weighted mean d and normal N give, for d > 0, the response
//!
//!   a += (stiff · d − damp · (N_b · v)) · N_b,   stiff = 30000, damp = 128.
//!
//! Eq. (8) prints it as a velocity update; in metres per second per step it would throw
//! particles out at hundreds of m/s, so it is an acceleration, as in the penalty
//! boundaries of Hoetzlein's "Fluids" code. The depths are averaged, not
//! summed: a sum would multiply the stiffness by the number of fixed particles in reach.
//!
//! The floor and the sides of the simulation domain respond the same way, as planes.

use crate::math::{Aabb, Real, Vec3};
use crate::neighbors::UniformGrid;
use crate::vessel::Vessel;
use serde::{Deserialize, Serialize};

/// The region the liquid lives in: a floor (the plane the vessel stands on) and four side
/// walls, so that liquid that spills is kept and the grid stays bounded. No ceiling acts
/// on the liquid, but the box's top bounds where sources may be.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Domain {
    /// The box (m); its bottom is the floor.
    pub bounds: Aabb,
}

/// Penalty walls: the vessel's fixed particles, the floor and the domain's sides.
#[derive(Clone, Debug)]
pub struct PenaltyBoundary {
    vessel: Vessel,
    domain: Domain,
    fixed_normal: Vec<Vec3>,
    grid: UniformGrid,
    contact_radius: Real,
    particle_radius: Real,
    stiffness: Real,
    damping: Real,
}

impl PenaltyBoundary {
    /// Lines `vessel` with fixed particles `fixed_spacing` apart of radius `fixed_radius`
    /// (m), for liquid particles of radius `particle_radius` (m).
    pub fn new(
        vessel: Vessel,
        domain: Domain,
        fixed_spacing: Real,
        fixed_radius: Real,
        particle_radius: Real,
        stiffness: Real,
        damping: Real,
    ) -> Self {
        let lining = vessel.lining(fixed_spacing, fixed_radius);
        let positions: Vec<Vec3> = lining.iter().map(|f| f.position).collect();
        let contact_radius = fixed_radius + particle_radius;
        let mut grid = UniformGrid::new(contact_radius);
        grid.rebuild(&positions);
        Self {
            vessel,
            domain,
            fixed_normal: lining.iter().map(|f| f.normal).collect(),
            grid,
            contact_radius,
            particle_radius,
            stiffness,
            damping,
        }
    }

    /// The vessel.
    pub fn vessel(&self) -> &Vessel {
        &self.vessel
    }

    /// The domain.
    pub fn domain(&self) -> &Domain {
        &self.domain
    }

    /// Number of fixed particles.
    pub fn fixed_count(&self) -> usize {
        self.fixed_normal.len()
    }

    /// The wall acceleration on a liquid particle at `x` moving at `v`.
    ///
    /// The penetration depth and the normal are blended over the fixed particles in
    /// contact, with weights w = (1 − q²/R²)²: with the nearest one alone, the depth
    /// would jump where the nearest changes on a curved wall, and a force field with
    /// jumps does work on liquid that slides along it.
    /// Only fixed particles facing the same way as the nearest one take part: a thin
    /// wall's inner and outer linings can coincide, and must not cancel.
    #[inline]
    pub fn acceleration(&self, x: Vec3, v: Vec3) -> Vec3 {
        let r2 = self.contact_radius * self.contact_radius;
        let mut nearest = (r2, usize::MAX);
        // Every fixed particle is in or on the wall, so none is in reach of a particle
        // farther than the contact radius from it: most particles skip the search.
        let near_wall = self.vessel.wall_sdf(x) < self.contact_radius;
        if near_wall {
            self.grid.for_each_candidate(x, |b, x_b| {
                let q2 = (x - x_b).length_squared();
                if q2 < nearest.0 {
                    nearest = (q2, b);
                }
            });
        }
        let (mut w_sum, mut depth, mut normal) = (0.0, 0.0, Vec3::ZERO);
        if nearest.1 != usize::MAX {
            let side = self.fixed_normal[nearest.1];
            let inv_r2 = 1.0 / r2;
            self.grid.for_each_candidate(x, |b, x_b| {
                let q2 = (x - x_b).length_squared();
                let n = self.fixed_normal[b];
                if q2 < r2 && n.dot(side) > 0.5 {
                    let w = 1.0 - q2 * inv_r2;
                    let w = w * w;
                    w_sum += w;
                    depth += w * (self.contact_radius - n.dot(x - x_b));
                    normal += w * n;
                }
            });
        }
        let mut a = Vec3::ZERO;
        if w_sum > 0.0 {
            let n = normal.normalize_or_zero();
            a += self.response(depth / w_sum, n, v);
        }
        let (lo, hi, r) = (
            self.domain.bounds.min,
            self.domain.bounds.max,
            self.particle_radius,
        );
        a += self.response(r - (x.z - lo.z), Vec3::Z, v);
        a += self.response(r - (x.x - lo.x), Vec3::X, v);
        a += self.response(r - (hi.x - x.x), -Vec3::X, v);
        a += self.response(r - (x.y - lo.y), Vec3::Y, v);
        a += self.response(r - (hi.y - x.y), -Vec3::Y, v);
        a
    }

    /// Eq. (8) for penetration `d` along normal `n`.
    #[inline]
    fn response(&self, d: Real, n: Vec3, v: Vec3) -> Vec3 {
        if d > 0.0 {
            n * (self.stiffness * d - self.damping * n.dot(v))
        } else {
            Vec3::ZERO
        }
    }

    /// The guard behind the penalty: if a step took a particle from `x_prev` into the
    /// wall material or out of the domain, it is put back on the surface of the side it
    /// came from and its velocity into that surface is removed. Returns whether it acted.
    pub fn confine(&self, x_prev: Vec3, x: &mut Vec3, v: &mut Vec3) -> bool {
        let mut acted = false;
        let t = self.vessel.wall_thickness_m;
        for _ in 0..4 {
            if !self.vessel.in_wall(*x) {
                break;
            }
            acted = true;
            let phi = self.vessel.cavity_sdf(*x);
            let n = self.vessel.cavity_normal(*x);
            if x_prev.z >= self.vessel.rim_z() {
                x.z = self.vessel.rim_z();
                v.z = v.z.max(0.0);
            } else if self.vessel.cavity_sdf(x_prev) <= 0.5 * t {
                *x -= n * phi;
                let vn = v.dot(n);
                if vn > 0.0 {
                    *v -= n * vn;
                }
            } else {
                *x += n * (t - phi);
                let vn = v.dot(n);
                if vn < 0.0 {
                    *v -= n * vn;
                }
            }
        }
        let (lo, hi) = (self.domain.bounds.min, self.domain.bounds.max);
        for axis in 0..3 {
            if x[axis] < lo[axis] {
                x[axis] = lo[axis];
                v[axis] = v[axis].max(0.0);
                acted = true;
            }
            if axis < 2 && x[axis] > hi[axis] {
                x[axis] = hi[axis];
                v[axis] = v[axis].min(0.0);
                acted = true;
            }
        }
        acted
    }
}
