//! A closed-bottom box tank with liquid in it, for the validation cases: the same solvers
//! as a [`crate::simulation::Simulation`], with the box as the only wall.
//!
//! For the `paper` preset the box's floor and sides respond with the paper's penalty
//! (eq. 8), for the DFSPH presets they are sampled with Akinci 2012 boundary particles up
//! to `wall_height_m`; both keep the geometric guard of
//! [`PenaltyBoundary::confine`]. The guard's vessel is a small cup placed below the
//! tank's floor, which no particle can reach.

use crate::boundary::{AkinciBoundary, Domain, PenaltyBoundary};
use crate::math::{Aabb, Real, Vec3};
use crate::neighbors::{NeighborMethod, NeighborSearch};
use crate::particles::Particles;
use crate::preset::LiquidModel;
use crate::simulation::{SolverStats, leapfrog, neighbor_search_for, paper_time_step};
use crate::solver::{Dfsph, Muller2003};
use crate::vessel::{Vessel, VesselShape};
use crate::{Error, Result};
use rayon::prelude::*;

enum TankSolver {
    Paper(Muller2003),
    Dfsph(Box<Dfsph>, AkinciBoundary),
}

/// Liquid in a box tank.
pub struct Tank {
    particles: Particles,
    search: NeighborSearch,
    solver: TankSolver,
    walls: PenaltyBoundary,
    time_s: f64,
    steps: u64,
    stats: SolverStats,
    guard_corrections: u64,
}

impl Tank {
    /// A tank `bounds` (m; its bottom is the floor) of liquid `model`, with particles at
    /// rest at `positions`. Akinci walls reach `wall_height_m` above the floor.
    pub fn new(
        model: LiquidModel,
        bounds: Aabb,
        wall_height_m: Real,
        positions: &[Vec3],
    ) -> Result<Self> {
        let rho0 = model.rest_density_kg_m3();
        let mut particles = Particles::new(model.particle_mass_kg());
        particles.reserve(positions.len());
        for &x in positions {
            particles.push(x, Vec3::ZERO, rho0);
        }
        // The guard's vessel: a cup below the floor, out of reach.
        let cup = Vessel {
            shape: VesselShape::Cube {
                width_m: 0.02,
                height_m: 0.02,
            },
            position_m: Vec3::new(bounds.center().x, bounds.center().y, bounds.min.z - 1.0),
            wall_thickness_m: 0.004,
        };
        let (stiffness, damping) = match &model {
            LiquidModel::Paper(p) => (p.boundary_stiffness, p.boundary_damping),
            LiquidModel::Dfsph(_) => (0.0, 0.0),
        };
        let walls = PenaltyBoundary::new(
            cup,
            Domain { bounds },
            0.004,
            0.002,
            model.particle_radius_m(),
            stiffness,
            damping,
        );
        let mut search = neighbor_search_for(&model, NeighborMethod::Exact);
        if !search.update(&particles.position) {
            return Err(Error::invalid(
                "<validation>",
                "positions",
                "the liquid's positions are not finite or spread too far",
            ));
        }
        let solver = match model {
            LiquidModel::Paper(p) => TankSolver::Paper(Muller2003::new(p)),
            LiquidModel::Dfsph(p) => {
                let dfsph = Dfsph::new(p);
                let box_walls = AkinciBoundary::for_box(
                    bounds,
                    wall_height_m,
                    p.particle_spacing_m,
                    dfsph.kernel(),
                );
                TankSolver::Dfsph(Box::new(dfsph), box_walls)
            }
        };
        Ok(Self {
            particles,
            search,
            solver,
            walls,
            time_s: 0.0,
            steps: 0,
            stats: SolverStats::default(),
            guard_corrections: 0,
        })
    }

    /// The particles.
    pub fn particles(&self) -> &Particles {
        &self.particles
    }

    /// Simulated time (s).
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Iteration counts of the DFSPH solves (zero for `paper`).
    pub fn solver_stats(&self) -> SolverStats {
        self.stats
    }

    /// Times the guard put a particle back.
    pub fn guard_corrections(&self) -> u64 {
        self.guard_corrections
    }

    /// Boundary particles (DFSPH) or 0.
    pub fn boundary_particle_count(&self) -> usize {
        match &self.solver {
            TankSolver::Dfsph(_, b) => b.len(),
            TankSolver::Paper(_) => 0,
        }
    }

    /// Densities (and pressures) for the current positions.
    pub fn refresh_density(&mut self) -> Result<()> {
        if !self.search.update(&self.particles.position) {
            return Err(self.diverged());
        }
        match &mut self.solver {
            TankSolver::Paper(s) => s.compute_density_pressure(&mut self.particles, &self.search),
            TankSolver::Dfsph(s, b) => {
                s.compute_density_and_factor(&mut self.particles, &self.search, b)
            }
        }
        Ok(())
    }

    fn diverged(&self) -> Error {
        Error::Diverged {
            step: self.steps,
            time_s: self.time_s,
            message: "positions are not finite or spread beyond the grid".into(),
        }
    }

    /// Advances to `t_end` (s) exactly.
    pub fn advance_to(&mut self, t_end: f64) -> Result<()> {
        while self.time_s < t_end - 1e-12 {
            self.step(t_end)?;
        }
        Ok(())
    }

    fn step(&mut self, t_end: f64) -> Result<()> {
        if !self.search.update(&self.particles.position) {
            return Err(self.diverged());
        }
        let remaining = t_end - self.time_s;
        let p = &mut self.particles;
        let walls = &self.walls;
        let dt = match &mut self.solver {
            TankSolver::Paper(solver) => {
                solver.compute_density_pressure(p, &self.search);
                solver.compute_accelerations(p, &self.search, walls);
                let dt = land(paper_time_step(solver, p, None), remaining);
                self.guard_corrections +=
                    leapfrog(p, dt as Real, |x_prev, x, v| walls.confine(x_prev, x, v));
                dt
            }
            TankSolver::Dfsph(solver, boundary) => {
                let (dt, _, report) = solver.step(
                    p,
                    &self.search,
                    boundary,
                    None,
                    remaining,
                    |x_prev, x, v| walls.confine(x_prev, x, v),
                );
                self.stats.record(&report, solver.params.max_iterations);
                self.guard_corrections += report.guard_corrections;
                dt
            }
        };
        self.time_s = if dt >= remaining - 1e-12 {
            t_end
        } else {
            self.time_s + dt
        };
        self.steps += 1;
        let bad = self.particles.position.par_iter().any(|x| !x.is_finite());
        if bad { Err(self.diverged()) } else { Ok(()) }
    }
}

/// A step of about `dt` (s), shortened to meet `remaining` (s) in whole equal steps.
fn land(dt: f64, remaining: f64) -> f64 {
    crate::solver::land_on(dt, remaining).0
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
