//! Pressure and force solvers, one file per method and paper, behind one trait.
//!
//! A [`Solver`] owns what its step needs from one step to the next — its kernels, its
//! walls (a boundary method of [`crate::boundary`]) and any state it carries — and
//! advances the particles by one step of the length it chooses. The simulation drives
//! any solver the same way ([`crate::simulation::Simulation::step`]); [`for_model`] picks
//! one for a liquid model. Adding a pressure solver is a file with a type that implements
//! [`Solver`], a variant of [`crate::preset::PressureSolver`] and an arm in [`for_model`].

pub mod akinci2013_surface_tension;
pub mod dfsph_bender2015;
pub mod morris1997_viscosity;
pub mod muller2003;
pub mod tait_becker2007;

pub use akinci2013_surface_tension::Akinci2013SurfaceTension;
pub use dfsph_bender2015::{Dfsph, DfsphSolver};
pub use morris1997_viscosity::Morris1997Viscosity;
pub use muller2003::{Muller2003, PaperSolver};
pub use tait_becker2007::{TaitEos, TaitSolver};

use crate::boundary::FixedParticles;
use crate::boundary::PenaltyBoundary;
use crate::boundary::koschier2017::DensityMaps;
use crate::math::Real;
use crate::neighbors::NeighborSearch;
use crate::particles::Particles;
use crate::preset::{LiquidModel, PressureSolver};
use crate::solid::{Solid, SolidState};
use serde::{Deserialize, Serialize};

/// What a solver's step is given.
#[derive(Debug)]
pub struct StepContext<'a> {
    /// The particles, with the neighbour search updated for their positions.
    pub particles: &'a mut Particles,
    /// The neighbour search.
    pub search: &'a NeighborSearch,
    /// The solids.
    pub solids: &'a [Solid],
    /// The solids' poses and velocities at the start of the step.
    pub states: &'a [SolidState],
    /// Filled by [`crate::boundary::Guard::at`] with the solids' states at the step's
    /// end, where the guard checks the particles.
    pub next_states: &'a mut [SolidState],
    /// Simulated time at the start of the step (s).
    pub time_s: f64,
    /// The scene's fixed time step (s), if it sets one.
    pub fixed_dt_s: Option<f64>,
    /// The fastest any solid's material moves at the start of the step (m/s,
    /// [`crate::solid::SolidState::max_material_speed_m_s`]): the Courant condition
    /// counts it with the particles' speeds, so that no step carries a wall past a
    /// particle's neighbourhood (with fixed steps, a container jerked up at 30 m/s
    /// went through the liquid it held).
    pub solid_speed_m_s: Real,
    /// Time left to the end of the interval being advanced (s): the step is shortened
    /// so that whole equal steps land on it ([`land_on`]).
    pub remaining_s: f64,
}

/// What one step did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepOutcome {
    /// The step's length (s).
    pub dt_s: f64,
    /// Whether it landed on the end of the interval.
    pub last: bool,
    /// Particles the geometric guard had to put back.
    pub guard_corrections: u64,
    /// The pressure solve's figures; `None` for a solver without one (`paper`).
    pub solve: Option<SolveReport>,
}

/// What one step's pressure solve did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SolveReport {
    /// Iterations of the divergence-free solve.
    pub divergence_iterations: u32,
    /// Iterations of the constant-density solve.
    pub density_iterations: u32,
    /// The solver's iteration limit for the constant-density solve.
    pub iteration_limit: u32,
    /// Mean predicted density error (ρ̂* − 1)⁺ after the constant-density solve (the
    /// mean density error (ρ̂ − 1)⁺ for an explicit solver).
    pub density_error: f64,
    /// Mean divergence error (Dρ̂/Dt)⁺ after the divergence-free solve (1/s).
    pub divergence_error_per_s: f64,
}

/// A stability limit of an explicit term on the time step, to name the likely cause of
/// a run that blew up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StabilityLimit {
    /// The parameter (under `liquid.params`).
    pub parameter: &'static str,
    /// Its value.
    pub value: Real,
    /// The largest stable step it allows (s).
    pub max_dt_s: f64,
    /// Where the limit comes from, in words.
    pub why: &'static str,
    /// What to lower, in words.
    pub lower: &'static str,
}

/// The state a solver hands from one step to the next, for checkpoints: two per-particle
/// arrays (in the particles' memory order; empty if it keeps none) and the last step's
/// length.
pub type CarriedState<'a> = ([&'a [Real]; 2], Option<f64>);

/// A boxed copy of a solver, for copying a simulation (`Simulation: Clone`): every
/// solver that is `Clone` has it.
pub trait SolverClone {
    /// A copy of the solver with all its state.
    fn clone_box(&self) -> Box<dyn Solver>;
}

impl<T: Solver + Clone + 'static> SolverClone for T {
    fn clone_box(&self) -> Box<dyn Solver> {
        Box::new(self.clone())
    }
}

impl Clone for Box<dyn Solver> {
    fn clone(&self) -> Self {
        self.clone_box()
    }
}

/// A pressure solver with its walls: one step of the liquid. A solver is `Clone` (derive
/// it), so that a simulation can be copied.
pub trait Solver: SolverClone + std::fmt::Debug + Send + Sync {
    /// Densities (and pressures) for the current positions, `search` updated for them.
    fn refresh_density(&mut self, particles: &mut Particles, search: &NeighborSearch);

    /// One step, not past `ctx.remaining_s`: forces, the solve, the move and the guard.
    fn step(&mut self, ctx: StepContext<'_>) -> StepOutcome;

    /// The stability limits of the explicit terms, for the message of a run that blew up.
    fn stability_limits(&self) -> Vec<StabilityLimit>;

    /// The shortest step it takes (s). A request to advance by less is met by moving the
    /// clock alone ([`crate::simulation::Simulation::step`]). An explicit step takes any
    /// length (0); an incompressible solve, which corrects the density error within one
    /// step, needs more than a sliver.
    fn min_step_s(&self) -> f64 {
        0.0
    }

    /// Whether the solver reads the neighbour search's lists more than once per step
    /// (then caching them pays; a solver that keeps its own pairs does not need them).
    fn reads_neighbor_lists_twice(&self) -> bool {
        false
    }

    /// The solids moved to `states` (one per solid, in the solids' order).
    fn set_solid_states(&mut self, _states: &[SolidState]) {}

    /// The particles were put in memory order `order` (slot `s` took particle
    /// `order[s]`; slots past the last step's count are particles emitted since):
    /// per-particle state the solver carries must follow.
    fn permute(&mut self, _order: &[u32], _scratch: &mut Vec<Real>) {}

    /// The state carried from step to step ([`CarriedState`]).
    fn carried_state(&self) -> CarriedState<'_> {
        ([&[], &[]], None)
    }

    /// Restores [`Self::carried_state`] from a checkpoint.
    fn restore_carried_state(&mut self, _arrays: [Vec<Real>; 2], _last_dt_s: Option<f64>) {}

    /// The fixed particles of a penalty boundary, if the solver's walls are those.
    fn penalty_walls(&self) -> Option<&PenaltyBoundary> {
        None
    }

    /// The density maps, if the solver's walls are those.
    fn density_maps(&self) -> Option<&DensityMaps> {
        None
    }
}

/// The solver of liquid `model` for `solids` at `states` (`linings`, one per solid,
/// line them for a penalty boundary).
pub fn for_model(
    model: &LiquidModel,
    linings: &[FixedParticles],
    solids: &[Solid],
    states: &[SolidState],
) -> Box<dyn Solver> {
    match *model {
        LiquidModel::Paper(params) => Box::new(PaperSolver::new(
            params,
            linings,
            model.particle_radius_m(),
            solids,
        )),
        LiquidModel::Dfsph(params) => match params.pressure_solver {
            PressureSolver::Dfsph => Box::new(DfsphSolver::new(params, solids, states)),
            PressureSolver::Tait => Box::new(TaitSolver::new(params, solids, states)),
        },
    }
}

/// A step of about `dt` (s), shortened so that `remaining` (s) is met in whole equal
/// steps; and whether it is the last one (so frames fall on exact times).
pub fn land_on(dt: f64, remaining: f64) -> (f64, bool) {
    if !remaining.is_finite() || remaining > 1.0e6 * dt {
        return (dt, false);
    }
    let steps = (remaining / dt).ceil().max(1.0);
    (remaining / steps, steps <= 1.0)
}
