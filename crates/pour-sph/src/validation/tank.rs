//! A closed-bottom box tank with liquid in it, for the validation cases: a
//! [`Simulation`] whose only solids are the floor and four side walls of the box (plane
//! solids), with the liquid placed at given positions. The same driver as every scene.

use crate::Result;
use crate::boundary::Domain;
use crate::math::{Aabb, Real, Vec3};
use crate::particles::Particles;
use crate::preset::{LiquidModel, Preset};
use crate::scene::{CameraConfig, FixedParticles, Liquid, Scene};
use crate::simulation::{Simulation, SolverStats};

/// Liquid in a box tank.
pub struct Tank {
    sim: Simulation,
}

impl Tank {
    /// A tank `bounds` (m; its bottom is the floor, its sides walls) of liquid `model`,
    /// with particles at rest at `positions`. (`_wall_height_m` is kept for callers:
    /// plane walls reach up without end.)
    pub fn new(
        model: LiquidModel,
        bounds: Aabb,
        _wall_height_m: Real,
        positions: &[Vec3],
    ) -> Result<Self> {
        let domain = Domain { bounds };
        let preset = match model {
            LiquidModel::Paper(_) => Preset::Paper,
            LiquidModel::Dfsph(_) => Preset::Water,
        };
        let scene = Scene {
            name: "tank".into(),
            description: "validation tank".into(),
            duration_s: 86_400.0,
            fps: 1.0,
            neighbors: crate::neighbors::NeighborMethod::Exact,
            time_step_s: None,
            liquid: Liquid {
                preset,
                colour_name: "water".into(),
                colour_rgb: [0.5, 0.6, 0.8],
                params: model,
            },
            solids: crate::scene::solids::domain_solids(&domain),
            fixed_particles: FixedParticles {
                spacing_m: 0.012,
                radius_m: 0.015,
            },
            domain,
            sources: Vec::new(),
            camera: CameraConfig::default(),
        };
        Ok(Self {
            sim: Simulation::with_particles(scene, positions)?,
        })
    }

    /// The simulation.
    pub fn simulation(&self) -> &Simulation {
        &self.sim
    }

    /// The particles.
    pub fn particles(&self) -> &Particles {
        self.sim.particles()
    }

    /// Simulated time (s).
    pub fn time_s(&self) -> f64 {
        self.sim.time_s()
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.sim.stats().steps
    }

    /// Iteration counts of the DFSPH solves (zero for `paper`).
    pub fn solver_stats(&self) -> SolverStats {
        self.sim.stats().solver
    }

    /// Times the guard put a particle back.
    pub fn guard_corrections(&self) -> u64 {
        self.sim.stats().guard_corrections
    }

    /// Boundary particles: none (the walls are density maps or penalty planes).
    pub fn boundary_particle_count(&self) -> usize {
        0
    }

    /// Densities (and pressures) for the current positions.
    pub fn refresh_density(&mut self) -> Result<()> {
        self.sim.refresh_density()
    }

    /// Advances to `t_end` (s) exactly.
    pub fn advance_to(&mut self, t_end: f64) -> Result<()> {
        self.sim.advance_to(t_end)
    }
}

/// Positions of a lattice of spacing `s` (m) filling the box `[min, min + counts·s]`,
/// each particle at the centre of its cell.
pub fn lattice(min: Vec3, counts: [usize; 3], s: Real) -> Vec<Vec3> {
    let mut out = Vec::with_capacity(counts[0] * counts[1] * counts[2]);
    for k in 0..counts[2] {
        for j in 0..counts[1] {
            for i in 0..counts[0] {
                out.push(min + Vec3::new(i as Real + 0.5, j as Real + 0.5, k as Real + 0.5) * s);
            }
        }
    }
    out
}
