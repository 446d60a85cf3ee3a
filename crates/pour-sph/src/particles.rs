//! Structure-of-arrays particle storage: one array per quantity, as the paper's
//! `struct particle` (§4) lists them.

use crate::math::{Real, Vec3};

/// The liquid's particles. All particles of one liquid share one mass.
#[derive(Clone, Debug, Default)]
pub struct Particles {
    /// Mass of every particle (kg).
    pub mass_kg: Real,
    /// Positions x(t) (m).
    pub position: Vec<Vec3>,
    /// Full-step velocities v(t) (m/s): the mean of the two half steps around t; used by
    /// viscosity, the boundary damping and the output.
    pub velocity: Vec<Vec3>,
    /// Half-step velocities v(t + Δt/2) of the leapfrog scheme (m/s).
    pub velocity_half: Vec<Vec3>,
    /// Accelerations a(t) (m/s²).
    pub acceleration: Vec<Vec3>,
    /// Densities ρ (kg/m³).
    pub density: Vec<Real>,
    /// Pressures P (Pa).
    pub pressure: Vec<Real>,
    /// Colour-field gradients n = ∇c (1/m), the surface normal where |n| is large.
    pub normal: Vec<Vec3>,
    /// Each particle's number in order of creation: particles are reordered in memory
    /// for speed, and frames are written in this order so they stay comparable.
    pub id: Vec<u32>,
}

/// Scratch buffers for [`Particles::permute`], kept so that reordering does not allocate.
#[derive(Clone, Debug, Default)]
pub struct PermuteScratch {
    vectors: Vec<Vec3>,
    scalars: Vec<Real>,
    ids: Vec<u32>,
}

impl PermuteScratch {
    /// The scalar buffer, for other per-particle state that moves with the particles.
    pub fn scalars_mut(&mut self) -> &mut Vec<Real> {
        &mut self.scalars
    }
}

/// `values[s] ← values[order[s]]`, through `scratch`.
pub fn permute_into<T: Copy>(values: &mut Vec<T>, order: &[u32], scratch: &mut Vec<T>) {
    scratch.clear();
    scratch.extend(order.iter().map(|&k| values[k as usize]));
    std::mem::swap(values, scratch);
}

impl Particles {
    /// No particles, of mass `mass_kg` each.
    pub fn new(mass_kg: Real) -> Self {
        Self {
            mass_kg,
            ..Default::default()
        }
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Room for `additional` more particles, so that emitting them does not reallocate.
    pub fn reserve(&mut self, additional: usize) {
        self.position.reserve(additional);
        self.velocity.reserve(additional);
        self.velocity_half.reserve(additional);
        self.acceleration.reserve(additional);
        self.density.reserve(additional);
        self.pressure.reserve(additional);
        self.normal.reserve(additional);
        self.id.reserve(additional);
    }

    /// Puts particle `order[s]` in slot `s`, for every per-particle array. `order` must be
    /// a permutation of `0..len`.
    pub fn permute(&mut self, order: &[u32], scratch: &mut PermuteScratch) {
        for v in [
            &mut self.position,
            &mut self.velocity,
            &mut self.velocity_half,
            &mut self.acceleration,
            &mut self.normal,
        ] {
            permute_into(v, order, &mut scratch.vectors);
        }
        permute_into(&mut self.density, order, &mut scratch.scalars);
        permute_into(&mut self.pressure, order, &mut scratch.scalars);
        if self.id.len() == order.len() {
            permute_into(&mut self.id, order, &mut scratch.ids);
        }
    }

    /// The slot of each particle by id (`slot[id]`), for writing in creation order;
    /// the slots in order if the ids are not those of [`Self::push`].
    pub fn slots_by_id(&self) -> Vec<u32> {
        let n = self.len();
        let valid = self.id.len() == n && self.id.iter().all(|&id| (id as usize) < n);
        if !valid {
            return (0..n as u32).collect();
        }
        let mut slot = vec![0u32; n];
        for (i, &id) in self.id.iter().enumerate() {
            slot[id as usize] = i as u32;
        }
        slot
    }

    /// Adds a particle at `x` with velocity `v`, at rest density `rho0`.
    pub fn push(&mut self, x: Vec3, v: Vec3, rho0: Real) {
        self.position.push(x);
        self.velocity.push(v);
        self.velocity_half.push(v);
        self.acceleration.push(Vec3::ZERO);
        self.density.push(rho0);
        self.pressure.push(0.0);
        self.normal.push(Vec3::ZERO);
        self.id.push(self.id.len() as u32);
    }

    /// Largest speed (m/s); exact in parallel (a max does not depend on the order).
    pub fn max_speed(&self) -> Real {
        use rayon::prelude::*;
        self.velocity
            .par_iter()
            .map(|v| v.length())
            .reduce(|| 0.0, Real::max)
    }

    /// Largest acceleration (m/s²).
    pub fn max_acceleration(&self) -> Real {
        use rayon::prelude::*;
        self.acceleration
            .par_iter()
            .map(|a| a.length())
            .reduce(|| 0.0, Real::max)
    }

    /// Total mass (kg).
    pub fn total_mass(&self) -> f64 {
        self.mass_kg as f64 * self.len() as f64
    }

    /// Total kinetic energy ½ Σ m v² (J), summed independently of the thread count.
    pub fn kinetic_energy(&self) -> f64 {
        let m = self.mass_kg as f64;
        crate::math::deterministic_sum(self.len(), |i| {
            0.5 * m * self.velocity[i].length_squared() as f64
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn permuting_moves_every_array_and_keeps_ids() {
        let mut p = Particles::new(0.02);
        for k in 0..5 {
            p.push(Vec3::splat(k as f32), Vec3::X * k as f32, 1000.0 + k as f32);
        }
        let order = [4u32, 2, 0, 1, 3];
        p.permute(&order, &mut PermuteScratch::default());
        for (s, &k) in order.iter().enumerate() {
            assert_eq!(p.id[s], k);
            assert_eq!(p.position[s], Vec3::splat(k as f32));
            assert_eq!(p.velocity_half[s], Vec3::X * k as f32);
            assert_eq!(p.density[s], 1000.0 + k as f32);
        }
        // Written by id, the particles come out in creation order.
        let slots = p.slots_by_id();
        for (id, &slot) in slots.iter().enumerate() {
            assert_eq!(p.id[slot as usize], id as u32);
        }
    }
}
