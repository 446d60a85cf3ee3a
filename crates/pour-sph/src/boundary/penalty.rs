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
//! The floor and the sides of the simulation domain are plane solids and respond the
//! same way, as planes. Each solid's response is computed in its own frame, to the
//! particle's velocity relative to the solid: a moving container pushes.

use crate::math::{Aabb, Real, Vec3};
use crate::neighbors::UniformGrid;
use crate::solid::{Shape, Solid, SolidState};
use serde::{Deserialize, Serialize};

/// The region the liquid lives in: a floor (the plane the vessel stands on) and four side
/// walls, so that liquid that spills is kept and the grid stays bounded. No ceiling acts
/// on the liquid, but the box's top bounds where sources may be.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Domain {
    /// The box (m); its bottom is the floor.
    pub bounds: Aabb,
}

/// How a solid is lined with fixed particles.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FixedParticles {
    /// Distance between neighbouring fixed particles (m).
    pub spacing_m: Real,
    /// Radius of a fixed particle (m), larger than a liquid particle's (paper §3.3).
    pub radius_m: Real,
}

/// Fixed particles in contact with one liquid particle that [`PenaltyBoundary`] keeps
/// from its grid scan (a lining of spacing s and contact radius R has about
/// π R² / s² per layer in contact; the paper's 1.2 cm and 2 cm about 9, two layers at a
/// thin wall's edge 18).
const IN_CONTACT_CAPACITY: usize = 48;

/// The penalty response of one solid: fixed particles lining it (in its own frame), or
/// the plane itself.
#[derive(Clone, Debug)]
enum Lining {
    Plane,
    Fixed {
        normal: Vec<Vec3>,
        grid: Box<UniformGrid>,
        count: usize,
        /// Fixed radius + liquid radius (m).
        contact_radius: Real,
    },
}

/// Penalty walls: every solid's fixed particles (planes respond as planes), posed with
/// their solid at each step.
#[derive(Clone, Debug)]
pub struct PenaltyBoundary {
    linings: Vec<Lining>,
    particle_radius: Real,
    stiffness: Real,
    damping: Real,
}

impl PenaltyBoundary {
    /// Lines each of `solids` with fixed particles as `linings` says (one per solid),
    /// for liquid particles of radius `particle_radius` (m).
    pub fn new(
        solids: &[Solid],
        linings: &[FixedParticles],
        particle_radius: Real,
        stiffness: Real,
        damping: Real,
    ) -> Self {
        assert_eq!(solids.len(), linings.len(), "one lining per solid");
        let linings = solids
            .iter()
            .zip(linings)
            .map(|(solid, fixed)| match solid.shape {
                Shape::Plane => Lining::Plane,
                _ => {
                    let contact_radius = fixed.radius_m + particle_radius;
                    let lining = solid.shape.lining(fixed.spacing_m, fixed.radius_m);
                    let positions: Vec<Vec3> = lining.iter().map(|f| f.position).collect();
                    let mut grid = UniformGrid::new(contact_radius);
                    grid.rebuild(&positions);
                    Lining::Fixed {
                        normal: lining.iter().map(|f| f.normal).collect(),
                        grid: Box::new(grid),
                        count: positions.len(),
                        contact_radius,
                    }
                }
            })
            .collect();
        Self {
            linings,
            particle_radius,
            stiffness,
            damping,
        }
    }

    /// Number of fixed particles.
    pub fn fixed_count(&self) -> usize {
        self.linings
            .iter()
            .map(|l| match l {
                Lining::Plane => 0,
                Lining::Fixed { count, .. } => *count,
            })
            .sum()
    }

    /// The wall acceleration on a liquid particle at `x` moving at `v`, from every solid
    /// of `solids` at `states`: each solid's response in its own frame, to the velocity
    /// relative to the solid's material there.
    ///
    /// The penetration depth and the normal are blended over the fixed particles in
    /// contact, with weights w = (1 − q²/R²)²: with the nearest one alone, the depth
    /// would jump where the nearest changes on a curved wall, and a force field with
    /// jumps does work on liquid that slides along it.
    /// Only fixed particles facing the same way as the nearest one take part: a thin
    /// wall's inner and outer linings can coincide, and must not cancel.
    #[inline]
    pub fn acceleration(&self, solids: &[Solid], states: &[SolidState], x: Vec3, v: Vec3) -> Vec3 {
        let mut a = Vec3::ZERO;
        for ((lining, solid), state) in self.linings.iter().zip(solids).zip(states) {
            // Out of reach of the material: no response (a plane's acts only within
            // the particle's radius, a lining's within the contact radius).
            let reach = match lining {
                Lining::Plane => self.particle_radius,
                &Lining::Fixed { contact_radius, .. } => contact_radius,
            };
            if state.bound.beyond(x, reach) {
                continue;
            }
            let pose = &state.pose;
            let local = pose.to_local(x);
            // Every fixed particle is in or on the wall, so none is in reach of a
            // particle farther than the contact radius from it: most particles skip the
            // search, and the relative velocity.
            let in_reach = match lining {
                Lining::Plane => local.z < self.particle_radius,
                &Lining::Fixed { contact_radius, .. } => {
                    solid.shape.material_sdf(local) < contact_radius
                }
            };
            if !in_reach {
                continue;
            }
            let v_rel = if state.velocity.is_zero() {
                pose.unrotate(v)
            } else {
                pose.unrotate(v - state.velocity.at(pose, x))
            };
            let a_local = match lining {
                Lining::Plane => self.response(self.particle_radius - local.z, Vec3::Z, v_rel),
                &Lining::Fixed {
                    ref normal,
                    ref grid,
                    contact_radius,
                    ..
                } => {
                    self.lined_response(&solid.shape, (normal, grid, contact_radius), local, v_rel)
                }
            };
            if a_local != Vec3::ZERO {
                a += pose.rotate(a_local);
            }
        }
        a
    }

    /// The response of a lining to a particle at local `x` moving at `v` (local,
    /// relative to the wall), for `x` within the contact radius of the material.
    fn lined_response(
        &self,
        shape: &Shape,
        (fixed_normal, grid, contact_radius): (&[Vec3], &UniformGrid, Real),
        x: Vec3,
        v: Vec3,
    ) -> Vec3 {
        let r2 = contact_radius * contact_radius;
        // One scan of the grid: the fixed particles in contact are kept (in the grid's
        // order) for the blend below, which then needs no second scan; more than fit
        // (not seen with the built-in linings, about 10 in contact) scan again.
        let mut in_contact = [(0.0, 0u32, Vec3::ZERO); IN_CONTACT_CAPACITY];
        let (mut found, mut overflow) = (0, false);
        let mut nearest = (r2, usize::MAX, Vec3::ZERO);
        grid.for_each_candidate(x, |b, x_b| {
            let q2 = (x - x_b).length_squared();
            if q2 < r2 {
                if found < IN_CONTACT_CAPACITY {
                    in_contact[found] = (q2, b as u32, x_b);
                    found += 1;
                } else {
                    overflow = true;
                }
            }
            if q2 < nearest.0 {
                nearest = (q2, b, x_b);
            }
        });
        if nearest.1 == usize::MAX {
            return Vec3::ZERO;
        }
        let mut side = fixed_normal[nearest.1];
        if side.dot(x - nearest.2) < 0.0 {
            // Behind the nearest fixed particle's wall: in it, or in front of the far
            // side of a wall thinner than the fixed particles' radius, whose lining
            // reaches through it (a mesh cup's). The side the particle is on is the
            // material's outward normal here; with the far side's lining it would be
            // pushed through the wall.
            side = shape.material_normal(x);
        }
        let inv_r2 = 1.0 / r2;
        let (mut w_sum, mut depth, mut normal) = (0.0, 0.0, Vec3::ZERO);
        let mut blend = |q2: Real, b: usize, x_b: Vec3| {
            let n = fixed_normal[b];
            if n.dot(side) > 0.5 {
                let w = 1.0 - q2 * inv_r2;
                let w = w * w;
                w_sum += w;
                depth += w * (contact_radius - n.dot(x - x_b));
                normal += w * n;
            }
        };
        if overflow {
            grid.for_each_candidate(x, |b, x_b| {
                let q2 = (x - x_b).length_squared();
                if q2 < r2 {
                    blend(q2, b, x_b);
                }
            });
        } else {
            for &(q2, b, x_b) in &in_contact[..found] {
                blend(q2, b as usize, x_b);
            }
        }
        if w_sum > 0.0 {
            self.response(depth / w_sum, normal.normalize_or_zero(), v)
        } else {
            Vec3::ZERO
        }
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
}

/// The geometric guard behind every wall response: a particle that a step took into a
/// solid's material (or a solid moved onto) is put back on the nearest surface and its
/// velocity into that surface, relative to the solid's, is removed. Returns whether it
/// acted.
///
/// `x_prev` is where the particle was before the step. If it was outside the material
/// and the nearest surface now lies on the far side of a thin wall (the step took the
/// particle past the wall's middle), the particle goes back to where its path entered
/// the material instead, so that no step takes it through a wall.
pub fn confine(
    solids: &[Solid],
    states: &[SolidState],
    x_prev: Vec3,
    x: &mut Vec3,
    v: &mut Vec3,
) -> bool {
    let mut acted = false;
    for (solid, state) in solids.iter().zip(states) {
        if state.bound.beyond(*x, 0.0) {
            continue;
        }
        let pose = &state.pose;
        let mut local = pose.to_local(*x);
        if !solid.shape.may_touch_material(local) {
            continue;
        }
        let mut phi = solid.shape.material_sdf(local);
        if phi >= 0.0 {
            continue;
        }
        acted = true;
        let inside = local;
        let mut n = Vec3::Z;
        // The distance of a vessel's wall is a lower bound away from the surface: a few
        // steps along the normal reach it.
        for _ in 0..4 {
            if phi >= 0.0 {
                break;
            }
            n = solid.shape.material_normal(local);
            local -= n * phi;
            phi = solid.shape.material_sdf(local);
        }
        let before = pose.to_local(x_prev);
        if n.dot(before - local) < 0.0 && solid.shape.material_sdf(before) >= 0.0 {
            // The surface reached is behind where the particle came from: the far side.
            (local, n) = entry_point(&solid.shape, before, inside);
        }
        *x = pose.to_world(local);
        let n_world = pose.rotate(n);
        let wall_v = state.velocity.at(pose, *x);
        let vn = (*v - wall_v).dot(n_world);
        if vn < 0.0 {
            *v -= n_world * vn;
        }
    }
    acted
}

/// Where the segment from `outside` (not in `shape`'s material) to `inside` (in it)
/// enters the material, on the outside to within 2⁻¹⁶ of the segment, and the surface
/// normal there (bisection: the distance need not be exact).
fn entry_point(shape: &Shape, outside: Vec3, inside: Vec3) -> (Vec3, Vec3) {
    let (mut a, mut b) = (outside, inside);
    for _ in 0..16 {
        let mid = 0.5 * (a + b);
        if shape.material_sdf(mid) >= 0.0 {
            a = mid;
        } else {
            b = mid;
        }
    }
    let n = shape.material_normal(b);
    (a, if n.dot(outside - a) >= 0.0 { n } else { -n })
}

/// The guard of one step: [`confine`] against the solids where they are at the step's
/// end.
#[derive(Clone, Copy, Debug)]
pub struct Guard<'a> {
    solids: &'a [Solid],
    states: &'a [SolidState],
}

impl<'a> Guard<'a> {
    /// The guard against `solids` at time `t` (s); their states then are put in `states`.
    pub fn at(solids: &'a [Solid], states: &'a mut [SolidState], t: f64) -> Self {
        for (solid, state) in solids.iter().zip(states.iter_mut()) {
            *state = solid.state_at(t);
        }
        Self { solids, states }
    }

    /// Puts a particle that is in a solid's material back ([`confine`]; `x_prev` is
    /// where it was before the step); whether it acted.
    #[inline]
    pub fn apply(&self, x_prev: Vec3, x: &mut Vec3, v: &mut Vec3) -> bool {
        confine(self.solids, self.states, x_prev, x, v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Overrides, Scene};

    /// The blended response of one lining, from every fixed particle in contact
    /// (brute force, in index order): the reference for [`PenaltyBoundary`]'s one scan.
    fn reference(walls: &PenaltyBoundary, shape: &Shape, x: Vec3, v: Vec3) -> Vec3 {
        let Lining::Fixed {
            normal,
            grid,
            contact_radius,
            ..
        } = &walls.linings[0]
        else {
            unreachable!("the glass is lined")
        };
        let r2 = contact_radius * contact_radius;
        let mut all = Vec::new();
        grid.for_each_candidate(x, |b, x_b| all.push((b, x_b)));
        all.sort_by_key(|&(b, _)| b);
        let in_contact: Vec<_> = all
            .into_iter()
            .filter(|&(_, x_b)| (x - x_b).length_squared() < r2)
            .collect();
        let Some(&(nearest, x_n)) = in_contact.iter().min_by(|a, b| {
            (x - a.1)
                .length_squared()
                .total_cmp(&(x - b.1).length_squared())
        }) else {
            return Vec3::ZERO;
        };
        let mut side = normal[nearest];
        if side.dot(x - x_n) < 0.0 {
            side = shape.material_normal(x);
        }
        let (mut w_sum, mut depth, mut n_sum) = (0.0, 0.0, Vec3::ZERO);
        for (b, x_b) in in_contact {
            let n = normal[b];
            if n.dot(side) > 0.5 {
                let w = (1.0 - (x - x_b).length_squared() / r2).powi(2);
                w_sum += w;
                depth += w * (contact_radius - n.dot(x - x_b));
                n_sum += w * n;
            }
        }
        if w_sum > 0.0 {
            walls.response(depth / w_sum, n_sum.normalize_or_zero(), v)
        } else {
            Vec3::ZERO
        }
    }

    /// With the paper's lining (about 10 fixed particles in contact) and with one so
    /// dense that more are in contact than one scan keeps (the second scan), the
    /// response is the blend over all of them, at points along the glass's wall, its
    /// round bottom and its rim.
    #[test]
    fn the_response_blends_every_fixed_particle_in_contact() {
        let text = r#"
name = "lined"
duration_s = 0.1
[liquid]
preset = "paper"
[[solid]]
name = "glass"
shape = "glass"
radius_m = 0.25
height_m = 0.6
wall_thickness_m = 0.03
[[source]]
kind = "fill"
solid = "glass"
volume_ml = 50
"#;
        let scene = Scene::from_toml_in(text, "<test>", None, &Overrides::default()).unwrap();
        let solids = scene.build_solids().unwrap();
        let glass = &solids[..1];
        let paper = scene.linings()[0];
        let dense = FixedParticles {
            spacing_m: 0.25 * paper.spacing_m,
            ..paper
        };
        let v = Vec3::new(0.2, -0.1, -0.5);
        for lining in [paper, dense] {
            let walls = PenaltyBoundary::new(glass, &[lining], 0.01, 3.0e4, 128.0);
            let mut compared = 0;
            for k in 0..400 {
                // Points on a spiral from the axis to the wall, from the glass's
                // bottom to its rim; those within reach of the wall are compared.
                let t = k as Real / 400.0;
                let (angle, height) = (37.0 * t, 0.6 * t);
                let r = 0.25 * (1.0 - ((k * 7) % 10) as Real / 40.0);
                let x = Vec3::new(r * angle.cos(), r * angle.sin(), height);
                let ours = walls.lined_response(
                    &glass[0].shape,
                    match &walls.linings[0] {
                        Lining::Fixed {
                            normal,
                            grid,
                            contact_radius,
                            ..
                        } => (normal, grid, *contact_radius),
                        Lining::Plane => unreachable!(),
                    },
                    x,
                    v,
                );
                let expected = reference(&walls, &glass[0].shape, x, v);
                let scale = expected.length().max(1.0);
                assert!(
                    (ours - expected).length() <= 1e-4 * scale,
                    "{lining:?} at {x}: {ours} vs {expected}"
                );
                compared += usize::from(expected != Vec3::ZERO);
            }
            assert!(compared > 100, "{compared} points in contact");
        }
    }
}
