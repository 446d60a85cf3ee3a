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
