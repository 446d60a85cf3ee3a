//! The simulation: owns the state and advances it (the paper's §4 (4), steps ① to ⑥).
//!
//! One step: emit due particles; neighbour search; density and pressure (①, ②);
//! pressure, viscosity and surface-tension forces, gravity and the walls (③, ④); the
//! leapfrog update of velocity and position (⑤, eq. 9); the geometric guard behind the
//! wall response (⑥). The time step is adaptive (Courant and force conditions under the
//! preset's bound) or fixed, and steps are shortened so that frames fall on exact times.
//!
//! The step itself is the solver's ([`crate::solver::Solver`]): the `paper` preset's
//! (above), DFSPH's ([`crate::solver::dfsph_bender2015`]: densities and factors,
//! divergence-free solve, non-pressure forces, CFL step, constant-density solve,
//! positions, the same guard) or the Tait equation's; the simulation emits, searches,
//! reorders, moves the solids and checks the state around it, the same for all.

use crate::boundary::PenaltyBoundary;
use crate::boundary::koschier2017::DensityMaps;
use crate::emitter::{StreamEmitter, block_positions, fill_positions};
use crate::math::{Real, Vec3, deterministic_sum};
use crate::neighbors::{NeighborSearch, NeighborStats, compare_with_exact};
use crate::particles::{Particles, PermuteScratch};
use crate::scene::{Scene, Source};
use crate::solid::{Motion, Pose, RigidVelocity, Solid, SolidState};
use crate::solver::{SolveReport, Solver, StepContext};
use crate::{Error, Result};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

mod checkpoint;
mod settle;

pub use settle::{
    SETTLE_MAX_S, SETTLE_MIN_STEPS, SETTLE_VELOCITY_KEPT, SETTLED_SPEED_M_S, Settling,
};

/// Figures gathered while running.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RunStats {
    /// Steps taken.
    pub steps: u64,
    /// Smallest time step taken (s); infinite before the first step (`null` in JSON,
    /// which has no infinity).
    #[serde(with = "infinity_as_null")]
    pub min_time_step_s: f64,
    /// Largest time step taken (s).
    pub max_time_step_s: f64,
    /// Times the geometric guard had to put a particle back (the penalty alone let it
    /// into a wall or out of the domain).
    pub guard_corrections: u64,
    /// Largest relative density error max|ρ − ρ0|/ρ0 seen at any step.
    pub max_density_error_seen: f64,
    /// The pressure solver's iteration counts (DFSPH presets; zero for `paper`).
    pub solver: SolverStats,
}

/// A figure that is infinite until set, as JSON's `null` (JSON has no infinity; written
/// as a number, serde_json would write `null` and refuse to read it back).
mod infinity_as_null {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(value: &f64, s: S) -> Result<S::Ok, S::Error> {
        if value.is_finite() {
            s.serialize_f64(*value)
        } else {
            s.serialize_none()
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::INFINITY))
    }
}

/// Iteration counts of an iterative pressure solver, over all steps of a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SolverStats {
    /// Constant-density iterations, summed over steps.
    pub density_iterations_total: u64,
    /// Most constant-density iterations in one step.
    pub density_iterations_max: u32,
    /// Constant-density iterations of the last step.
    pub density_iterations_last: u32,
    /// Divergence-free iterations, summed over steps.
    pub divergence_iterations_total: u64,
    /// Most divergence-free iterations in one step.
    pub divergence_iterations_max: u32,
    /// Divergence-free iterations of the last step.
    pub divergence_iterations_last: u32,
    /// Steps whose constant-density solve stopped at the iteration limit.
    pub density_solves_at_limit: u64,
    /// Mean predicted density error (ρ* − ρ0)⁺/ρ0 after the last constant-density solve.
    pub last_density_error: f64,
    /// Largest such error after any step.
    pub max_density_error_after_solve: f64,
    /// Mean divergence error after the last divergence-free solve (1/s).
    pub last_divergence_error_per_s: f64,
}

impl SolverStats {
    /// Adds one step's pressure-solve report (a step that reached the constant-density
    /// iteration limit is counted).
    pub fn record(&mut self, report: &SolveReport) {
        let (iter, err) = (report.density_iterations, report.density_error);
        let limit = report.iteration_limit;
        let div_iter = report.divergence_iterations;
        self.density_iterations_total += iter as u64;
        self.density_iterations_max = self.density_iterations_max.max(iter);
        self.density_iterations_last = iter;
        self.density_solves_at_limit += (iter >= limit) as u64;
        self.divergence_iterations_total += div_iter as u64;
        self.divergence_iterations_max = self.divergence_iterations_max.max(div_iter);
        self.divergence_iterations_last = div_iter;
        self.last_density_error = err;
        self.max_density_error_after_solve = self.max_density_error_after_solve.max(err);
        self.last_divergence_error_per_s = report.divergence_error_per_s;
    }

    /// Mean constant-density iterations per step over `steps` steps.
    pub fn density_iterations_mean(&self, steps: u64) -> f64 {
        self.density_iterations_total as f64 / steps.max(1) as f64
    }

    /// Mean divergence-free iterations per step over `steps` steps.
    pub fn divergence_iterations_mean(&self, steps: u64) -> f64 {
        self.divergence_iterations_total as f64 / steps.max(1) as f64
    }
}

/// Relative density error of the particles: (max, mean) of |ρ − ρ0|/ρ0.
pub fn density_error(particles: &Particles, rho0: Real) -> (f64, f64) {
    let n = particles.len();
    if n == 0 {
        return (0.0, 0.0);
    }
    let err = |i: usize| ((particles.density[i] - rho0).abs() / rho0) as f64;
    let max = (0..n).into_par_iter().map(err).reduce(|| 0.0, f64::max);
    let mean = deterministic_sum(n, err) / n as f64;
    (max, mean)
}

/// Steps between two reorderings of the particles in memory.
const REORDER_EVERY_STEPS: u64 = 16;

/// How a simulation keeps its particles ordered in memory (results are the same up to
/// rounding in sums; each order is deterministic).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ParticleOrder {
    /// The order particles were created in, never changed.
    Creation,
    /// The neighbour grid's cell order (x-rows, then planes) every 16 steps.
    #[default]
    Cells,
    /// Z-order (Morton) over cells of edge h every 16 steps.
    Morton,
}

/// Makes a solver for a scene's solids at their states at time zero
/// ([`Simulation::with_solver`]).
pub type SolverFactory<'a> = Box<dyn FnOnce(&[Solid], &[SolidState]) -> Box<dyn Solver> + 'a>;

/// A running simulation of one scene. A clone is an independent copy of the run in its
/// state now: both go on bit for bit alike.
#[derive(Clone, Debug)]
pub struct Simulation {
    scene: Scene,
    particles: Particles,
    solver: Box<dyn Solver>,
    rest_density: Real,
    search: NeighborSearch,
    solids: Vec<Solid>,
    /// The solids' poses and velocities now, and at the end of the step being taken.
    states: Vec<SolidState>,
    next_states: Vec<SolidState>,
    emitters: Vec<StreamEmitter>,
    permute_scratch: PermuteScratch,
    reorder_order: Vec<u32>,
    morton_keys: Vec<(u64, u32)>,
    particle_order: ParticleOrder,
    time_s: f64,
    stats: RunStats,
    watchdog: Watchdog,
    settling: Settling,
}

/// What a stable run of a scene can do, to stop one that is not (instead of writing
/// frames of particles kilometres away and saying "done").
#[derive(Clone, Copy, Debug)]
struct Watchdog {
    /// No particle of a stable run moves faster (m/s): four times the speed of a fall
    /// from the domain's top plus the fastest source, and 1 m/s.
    max_speed_m_s: Real,
    /// No particle leaves this box: the domain's floor and side walls, a support radius
    /// out. Its top is open (liquid may splash above it and fall back), so the box has
    /// no top; the speed bounds how high a stable splash goes.
    bounds: crate::math::Aabb,
}

impl Watchdog {
    fn of(scene: &Scene) -> Self {
        let model = &scene.liquid.params;
        let g = model.gravity_m_s2();
        // Containers that move carry their liquid at their own speed.
        let solid_speed = scene
            .build_solids()
            .map(|solids| {
                solids
                    .iter()
                    .filter(|s| !s.motion.is_static())
                    .map(|s| s.max_speed_m_s(scene.duration_s))
                    .fold(0.0, Real::max)
            })
            .unwrap_or(0.0);
        let b = scene.domain.bounds;
        let fall = (2.0 * g * (b.max.z - b.min.z)).max(0.0).sqrt();
        let source = scene
            .sources
            .iter()
            .map(|s| match s {
                Source::Block { velocity_m_s, .. } => velocity_m_s.length(),
                Source::Stream(spec) => spec.speed_m_s,
                Source::Fill { .. } => 0.0,
            })
            .fold(solid_speed, Real::max);
        let h = Vec3::splat(model.support_radius_m());
        Self {
            max_speed_m_s: 4.0 * (fall + source) + 1.0,
            bounds: crate::math::Aabb {
                min: b.min - h,
                max: Vec3::new(b.max.x + h.x, b.max.y + h.y, Real::INFINITY),
            },
        }
    }
}

impl Simulation {
    /// Sets up `scene`: blocks placed, emitters ready, walls lined, time zero. The scene
    /// is checked first ([`Scene::validate`]): a scene built or changed in code that a
    /// scene file could not hold is refused with the field that is wrong.
    ///
    /// ```
    /// use pour_sph::scene::{Overrides, Scene};
    /// use pour_sph::simulation::Simulation;
    ///
    /// let overrides = Overrides { particles: Some(300), ..Default::default() };
    /// let mut sim = Simulation::new(Scene::built_in("cube", &overrides)?)?;
    /// sim.advance_to(0.05)?;
    /// let p = sim.particles();
    /// assert_eq!(p.len(), 300);
    /// // The liquid falls: every particle is below where the block started.
    /// assert!(p.velocity.iter().all(|v| v.z < 0.0));
    /// # Ok::<(), pour_sph::Error>(())
    /// ```
    pub fn new(scene: Scene) -> Result<Self> {
        scene.validate()?;
        Self::new_checked(scene, &[], None, true)
    }

    /// [`Self::new`] with a solver of one's own instead of the preset's: `make` gets the
    /// scene's solids and their states at time zero. The liquid's particles (mass,
    /// spacing) still come from the scene's preset.
    pub fn with_solver(scene: Scene, make: SolverFactory<'_>) -> Result<Self> {
        scene.validate()?;
        Self::new_checked(scene, &[], Some(make), true)
    }

    /// A simulation of a scene built in code (not checked as a scene file) with liquid
    /// at rest at `positions` besides its sources: the validation tanks.
    pub(crate) fn with_particles(scene: Scene, positions: &[Vec3]) -> Result<Self> {
        Self::new_checked(scene, positions, None, true)
    }

    /// [`Self::new`] for a scene known to be checked; with `settle`, its fills settle
    /// before time zero ([`settle`]).
    fn new_checked(
        scene: Scene,
        at_rest: &[Vec3],
        make_solver: Option<SolverFactory<'_>>,
        settle: bool,
    ) -> Result<Self> {
        let model = scene.liquid.params;
        let rho0 = model.rest_density_kg_m3();
        let solids = scene.build_solids()?;
        let states: Vec<SolidState> = solids.iter().map(|s| s.state_at(0.0)).collect();
        let mut particles = Particles::new(model.particle_mass_kg());
        particles.reserve(scene.particle_count() + at_rest.len());
        for &x in at_rest {
            particles.push(x, Vec3::ZERO, rho0);
        }
        let spacing = model.rest_spacing_m();
        let mut emitters = Vec::new();
        // The container of each particle a fill placed, by id.
        let mut fill_of: Vec<Option<usize>> = Vec::new();
        for source in &scene.sources {
            match source {
                &Source::Block {
                    center_m,
                    count,
                    spacing_m,
                    velocity_m_s,
                } => {
                    for x in block_positions(center_m, count, spacing_m) {
                        particles.push(x, velocity_m_s, rho0);
                    }
                }
                Source::Stream(spec) => {
                    emitters.push(StreamEmitter::new(*spec, spacing));
                }
                Source::Fill { solid, count } => {
                    if let Some((k, (_, state))) = solids
                        .iter()
                        .zip(&states)
                        .enumerate()
                        .find(|(_, (s, _))| &s.name == solid)
                    {
                        // At rest with its container (which may already move).
                        fill_of.resize(particles.len(), None);
                        for x in fill_positions(&solids, k, *count, spacing) {
                            fill_of.push(Some(k));
                            particles.push(x, state.velocity.at(&state.pose, x), rho0);
                        }
                    }
                }
            }
        }
        let solver = match make_solver {
            Some(make) => make(&solids, &states),
            None => crate::solver::for_model(&model, &scene.linings(), &solids, &states),
        };
        // A solver that reads each particle's neighbours in two passes gains from lists
        // cached once per step (8–18 % for `paper`); one that keeps its own pairs would
        // only pay their memory (≈ 140 MB at 10⁶ particles).
        let mut search = NeighborSearch::new(scene.neighbors, model.support_radius_m());
        if solver.reads_neighbor_lists_twice() {
            search = search.with_cached_lists();
        }
        search.update(&particles.position);
        fill_of.resize(particles.len(), None);
        let mut sim = Self {
            solver,
            rest_density: rho0,
            permute_scratch: PermuteScratch::default(),
            reorder_order: Vec::with_capacity(scene.particle_count()),
            morton_keys: Vec::new(),
            particle_order: ParticleOrder::default(),
            watchdog: Watchdog::of(&scene),
            next_states: states.clone(),
            states,
            solids,
            scene,
            particles,
            search,
            emitters,
            time_s: 0.0,
            stats: RunStats {
                min_time_step_s: f64::INFINITY,
                ..Default::default()
            },
            settling: Settling::default(),
        };
        if settle {
            sim.settling = sim.settle_fills(&fill_of)?;
        }
        Ok(sim)
    }

    /// How the fills settled before time zero ([`Settling`]; zeros without fills).
    pub fn settling(&self) -> Settling {
        self.settling
    }

    /// The solids.
    pub fn solids(&self) -> &[Solid] {
        &self.solids
    }

    /// The solids' poses and velocities now (in the order of [`Self::solids`]).
    pub fn solid_states(&self) -> &[SolidState] {
        &self.states
    }

    /// The index of the solid named `name`.
    pub fn solid_index(&self, name: &str) -> Result<usize> {
        self.solids
            .iter()
            .position(|s| s.name == name)
            .ok_or_else(|| {
                let names: Vec<&str> = self.solids.iter().map(|s| s.name.as_str()).collect();
                Error::invalid(
                    "<simulation>",
                    "solid",
                    format!("no solid `{name}`: the solids are {}", names.join(", ")),
                )
            })
    }

    /// Moves solid `name` from now on from `pose` with constant `velocity` (a controller
    /// drives it between steps). Its walls move with it; the liquid follows.
    pub fn set_solid_motion(
        &mut self,
        name: &str,
        pose: Pose,
        velocity: RigidVelocity,
    ) -> Result<()> {
        let k = self.solid_index(name)?;
        within("position", pose.position_m, MAX_CONTROL_M)?;
        within("velocity", velocity.linear_m_s, MAX_CONTROL_M)?;
        within("angular_velocity", velocity.angular_rad_s, MAX_CONTROL_M)?;
        let q = unit("quaternion", pose.orientation.to_array())?;
        let pose = Pose {
            orientation: glam::Quat::from_array(q),
            ..pose
        };
        self.solids[k].motion = Motion::Controlled {
            from_s: self.time_s,
            pose,
            velocity,
        };
        self.refresh_solids();
        Ok(())
    }

    /// Tilts solid `name` from now on: `angle_deg` from its base pose about its tilt
    /// axis, changing at `rate_deg_s`. The base pose, pivot and axis are those of its
    /// scene's tilt motion (the base is its placement), or of the last tilt set; with
    /// `pivot_and_axis` given, a new tilt starts about them from the pose it has now
    /// (pass angle 0 to start without a jump).
    pub fn set_solid_tilt(
        &mut self,
        name: &str,
        angle_deg: f64,
        rate_deg_s: f64,
        pivot_and_axis: Option<(Vec3, Vec3)>,
    ) -> Result<()> {
        let k = self.solid_index(name)?;
        let solid = &self.solids[k];
        let known = match &solid.motion {
            Motion::Tilt { pivot_m, axis, .. } => Some((solid.placement, *pivot_m, *axis)),
            Motion::ControlledTilt {
                base,
                pivot_m,
                axis,
                ..
            } => Some((*base, *pivot_m, *axis)),
            _ => None,
        };
        let chosen = match pivot_and_axis {
            Some((pivot_m, axis)) => Some((self.states[k].pose, pivot_m, axis)),
            None => known,
        };
        let Some((base, pivot_m, axis)) = chosen else {
            return Err(Error::invalid(
                "<simulation>",
                "solid",
                format!("`{name}` has no tilt motion in its scene: give the pivot and the axis"),
            ));
        };
        for (field, value) in [("angle_deg", angle_deg), ("rate_deg_s", rate_deg_s)] {
            if value.is_nan() || value.abs() > MAX_CONTROL_DEG {
                return Err(Error::invalid(
                    "<simulation>",
                    field,
                    format!("{value}: expected degrees within ±{MAX_CONTROL_DEG:e}"),
                ));
            }
        }
        within("pivot", pivot_m, MAX_CONTROL_M)?;
        let [x, y, z] = unit("axis", axis.to_array())?;
        self.solids[k].motion = Motion::ControlledTilt {
            base,
            pivot_m,
            axis: Vec3::new(x, y, z),
            from_s: self.time_s,
            angle_rad: angle_deg.to_radians(),
            rate_rad_s: rate_deg_s.to_radians(),
        };
        self.refresh_solids();
        Ok(())
    }

    /// The solids' states at the current time, after a change of motion; the watchdog
    /// allows the speeds a controller now gives them.
    fn refresh_solids(&mut self) {
        let reach = self.scene.domain.bounds.size().length();
        for solid in &self.solids {
            let v = solid.state_at(self.time_s).velocity;
            let speed = v.linear_m_s.length() + v.angular_rad_s.length() * reach;
            self.watchdog.max_speed_m_s = self.watchdog.max_speed_m_s.max(4.0 * speed + 1.0);
        }
        for (solid, state) in self.solids.iter().zip(self.states.iter_mut()) {
            *state = solid.state_at(self.time_s);
        }
        self.solver.set_solid_states(&self.states);
    }

    /// Signed distance from `p` to the nearest solid's material now (m), negative inside
    /// it; a lower bound away from the surfaces, as surface reconstruction needs.
    pub fn solid_distance(&self, p: Vec3) -> Real {
        solid_distance(&self.solids, &self.states, p)
    }

    /// Chooses how the particles are kept ordered in memory from the next step on (for
    /// benchmarks; the default is the fastest measured, docs/performance.md).
    pub fn set_particle_order(&mut self, order: ParticleOrder) {
        self.particle_order = order;
    }

    /// Puts the particles in memory order `order` (slot `s` takes particle `order[s]`;
    /// a permutation of `0..len`, else nothing is done and `false` returned), with every
    /// per-particle array. For benchmarks that need a shuffled memory order; frames are
    /// written by particle id, so outputs do not change.
    pub fn permute_particles(&mut self, order: &[u32]) -> bool {
        let n = self.particles.len();
        let mut seen = vec![false; n];
        let is_permutation = order.len() == n
            && order
                .iter()
                .all(|&i| (i as usize) < n && !std::mem::replace(&mut seen[i as usize], true));
        if !is_permutation {
            return false;
        }
        self.particles.permute(order, &mut self.permute_scratch);
        self.solver
            .permute(order, self.permute_scratch.scalars_mut());
        true
    }

    /// The scene.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The particles.
    pub fn particles(&self) -> &Particles {
        &self.particles
    }

    /// Simulated time (s).
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// Figures gathered so far.
    pub fn stats(&self) -> RunStats {
        self.stats
    }

    /// The fixed particles of the `paper` preset; `None` for the DFSPH presets.
    pub fn penalty_walls(&self) -> Option<&PenaltyBoundary> {
        self.solver.penalty_walls()
    }

    /// The density maps of a DFSPH preset; `None` for `paper`.
    pub fn density_maps(&self) -> Option<&DensityMaps> {
        self.solver.density_maps()
    }

    /// Emission slots the stream emitters skipped because liquid was there.
    pub fn blocked_emissions(&self) -> u64 {
        self.emitters.iter().map(StreamEmitter::blocked).sum()
    }

    /// Whether every source has delivered all its particles.
    pub fn sources_done(&self) -> bool {
        self.emitters.iter().all(StreamEmitter::done)
    }

    /// How the neighbour search of this run differs from the exact one, now.
    pub fn neighbor_stats(&mut self) -> NeighborStats {
        self.search.update(&self.particles.position);
        compare_with_exact(&self.search, &self.particles.position)
    }

    /// Densities and pressures for the current positions (also computed by every step;
    /// call this to read them for a state that was just emitted into).
    pub fn refresh_density(&mut self) -> Result<()> {
        if !self.search.update(&self.particles.position) {
            return Err(self.diverged("positions are not finite or spread beyond the grid"));
        }
        self.solver
            .refresh_density(&mut self.particles, &self.search);
        Ok(())
    }

    /// The parameter most likely to blame for an unstable run, in words: an explicit
    /// viscosity or pressure term whose stability limit the time steps exceeded.
    fn likely_cause(&self) -> String {
        let dt = self.stats.max_time_step_s.max(0.0);
        let step_hint = if self.scene.time_step_s.is_some() {
            "lower time_step_s"
        } else {
            "lower liquid.params.max_time_step_s"
        };
        let limits = self.solver.stability_limits();
        let r = crate::scene::rounded;
        match limits.into_iter().find(|l| dt > l.max_dt_s) {
            Some(l) => format!(
                "Likely cause: liquid.params.{} = {} needs steps below {} s {}, and the steps were up to {} s: lower {} or {step_hint}",
                l.parameter,
                crate::scene::user_number(l.value as f64),
                r(l.max_dt_s),
                l.why,
                r(dt),
                l.lower
            ),
            None => format!(
                "Likely cause: the time step ({} s) is too large for the forces: {step_hint}",
                r(dt)
            ),
        }
    }

    fn diverged(&self, message: impl Into<String>) -> Error {
        Error::Diverged {
            step: self.stats.steps,
            time_s: self.time_s,
            message: message.into(),
        }
    }

    /// Advances to time `t_end` (s) exactly, in as many steps as stability needs.
    pub fn advance_to(&mut self, t_end: f64) -> Result<()> {
        while self.time_s < t_end - 1e-12 {
            self.step(t_end)?;
        }
        Ok(())
    }

    /// The shortest step taken (s): the solver's ([`Solver::min_step_s`]), and never more
    /// than the scene's fixed `time_step_s`. A request to advance by less moves the
    /// clock alone.
    pub fn min_step_s(&self) -> f64 {
        let solver = self.solver.min_step_s();
        match self.scene.time_step_s {
            Some(dt) => solver.min(f64::from(dt)),
            None => solver,
        }
    }

    /// Puts the particles in the grid's cell order, so that neighbours are near each
    /// other in memory: a pass over a million shuffled particles is 4× slower than in
    /// cell order (docs/performance.md). Every per-particle array moves together;
    /// frames are written by particle id, so the output order does not change.
    fn reorder(&mut self) -> Result<()> {
        self.reorder_order.clear();
        match self.particle_order {
            ParticleOrder::Creation => return Ok(()),
            ParticleOrder::Cells => self
                .reorder_order
                .extend_from_slice(self.search.spatial_order()),
            // Grid cells are h/2: groups of 2 are cells of edge h.
            ParticleOrder::Morton => {
                self.search
                    .morton_order(2, &mut self.morton_keys, &mut self.reorder_order)
            }
        }
        if self.reorder_order.len() != self.particles.len() {
            return Ok(());
        }
        self.particles
            .permute(&self.reorder_order, &mut self.permute_scratch);
        self.solver
            .permute(&self.reorder_order, self.permute_scratch.scalars_mut());
        if !self.search.update(&self.particles.position) {
            return Err(self.diverged("positions are not finite or spread beyond the grid"));
        }
        Ok(())
    }

    /// One step, not past `t_end`. Nothing happens when `t_end` is not after the current
    /// time (the clock never goes back). When it is less than the solver's shortest step
    /// ahead ([`Self::min_step_s`]: a float32 time, or a rounding), the clock moves to
    /// `t_end` and the liquid and the solids stay as they are, for a step that short would
    /// throw the liquid (found in review: a 1.5 ns step of `cup-to-cup` ended the run).
    pub fn step(&mut self, t_end: f64) -> Result<()> {
        let remaining = t_end - self.time_s;
        // Not after now (or NaN): nothing to do.
        if remaining.is_nan() || remaining <= 0.0 {
            return Ok(());
        }
        if remaining < self.min_step_s() {
            self.time_s = t_end;
            return Ok(());
        }
        let rho0 = self.rest_density;
        for e in &mut self.emitters {
            e.emit(self.time_s, &mut self.particles, &self.search, rho0);
        }
        if !self.search.update(&self.particles.position) {
            return Err(self.diverged("positions are not finite or spread beyond the grid"));
        }
        if self.stats.steps.is_multiple_of(REORDER_EVERY_STEPS) {
            self.reorder()?;
        }
        let outcome = self.solver.step(StepContext {
            particles: &mut self.particles,
            search: &self.search,
            solids: &self.solids,
            states: &self.states,
            next_states: &mut self.next_states,
            time_s: self.time_s,
            fixed_dt_s: self.scene.time_step_s.map(f64::from),
            solid_speed_m_s: self
                .states
                .iter()
                .map(SolidState::max_material_speed_m_s)
                .fold(0.0, Real::max),
            remaining_s: t_end - self.time_s,
        });
        if let Some(report) = &outcome.solve {
            self.stats.solver.record(report);
        }
        self.stats.guard_corrections += outcome.guard_corrections;
        // The guard left the solids' states at the step's end in `next_states`.
        std::mem::swap(&mut self.states, &mut self.next_states);
        self.solver.set_solid_states(&self.states);
        let (dt, last) = (outcome.dt_s, outcome.last);
        // The last step of an interval lands on its end exactly, so frames are at exact
        // times and no sliver step follows.
        self.time_s = if last { t_end } else { self.time_s + dt };
        self.stats.steps += 1;
        self.stats.min_time_step_s = self.stats.min_time_step_s.min(dt);
        self.stats.max_time_step_s = self.stats.max_time_step_s.max(dt);
        self.check_state()
    }

    fn check_state(&mut self) -> Result<()> {
        let p = &self.particles;
        let dog = self.watchdog;
        let limit2 = dog.max_speed_m_s * dog.max_speed_m_s;
        // One pass for every way a particle shows the run is lost: a non-finite state, a
        // speed no stable run of the scene reaches, a place behind the floor or a wall.
        let finite = |i: usize| {
            p.position[i].is_finite() && p.velocity_half[i].is_finite() && p.density[i].is_finite()
        };
        let bad = (0..p.len())
            .into_par_iter()
            .with_min_len(4096)
            .find_first(|&i| {
                let x = p.position[i];
                !finite(i)
                    || p.velocity_half[i].length_squared() > limit2
                    || x.cmplt(dog.bounds.min).any()
                    || x.cmpgt(dog.bounds.max).any()
            });
        if let Some(i) = bad {
            let (x, v) = (p.position[i], p.velocity_half[i].length());
            if !finite(i) {
                return Err(self.diverged(format!(
                    "particle {i} has a non-finite state (x = {:?}, v = {:?}, ρ = {}): the time step is too large for the forces",
                    x, p.velocity_half[i], p.density[i]
                )));
            }
            let what = if v * v > limit2 {
                format!(
                    "particle {i} moves at {} m/s, far above the {} m/s this scene can produce (four times a fall from the domain's top plus the sources' speed)",
                    crate::scene::user_number(v as f64),
                    crate::scene::user_number(dog.max_speed_m_s as f64)
                )
            } else {
                format!("particle {i} went through the domain's floor or side walls (at {x:.3} m)")
            };
            return Err(self.diverged(format!(
                "{what}: the run is unstable. {}",
                self.likely_cause()
            )));
        }
        // The max only: a mean would need a deterministic (allocating) sum every step.
        let rho0 = self.rest_density;
        let max_err = p
            .density
            .par_iter()
            .with_min_len(4096)
            .map(|&rho| ((rho - rho0).abs() / rho0) as f64)
            .reduce(|| 0.0, f64::max);
        self.stats.max_density_error_seen = self.stats.max_density_error_seen.max(max_err);
        Ok(())
    }
}

/// The largest coordinate (m) and speed (m/s, rad/s) a controller may give a solid: the
/// engine's f32 positions keep millimetres only within some ten kilometres (found in
/// review: a pivot at 1e30 m moved a cup to the origin).
pub const MAX_CONTROL_M: Real = 1.0e4;
/// The largest tilt angle (degrees) or rate (degrees per second) a controller may set.
pub const MAX_CONTROL_DEG: f64 = 1.0e6;

/// `Ok` if every component of `v` is finite and within ±`limit`, else an error naming
/// `field`.
fn within(field: &str, v: Vec3, limit: Real) -> Result<()> {
    // `max_element` passes over NaN, so finiteness is asked first.
    if v.is_finite() && v.abs().max_element() <= limit {
        Ok(())
    } else {
        Err(Error::invalid(
            "<simulation>",
            field,
            format!("{v}: expected finite components within ±{limit:e}"),
        ))
    }
}

/// `v` scaled to length 1, through its largest component first, so that a quaternion
/// or an axis of any finite size is taken (found in review: the square of a 3e19
/// quaternion overflowed and the solid turned to NaN); an error naming `field` if it is
/// not finite or zero.
fn unit<const N: usize>(field: &str, v: [Real; N]) -> Result<[Real; N]> {
    let largest = v.iter().fold(0.0, |m: Real, c| m.max(c.abs()));
    if !largest.is_finite() || largest == 0.0 || v.iter().any(|c| c.is_nan()) {
        return Err(Error::invalid(
            "<simulation>",
            field,
            format!("{v:?}: expected finite components, not all zero"),
        ));
    }
    let scaled = v.map(|c| c / largest);
    let length = scaled.iter().map(|c| c * c).sum::<Real>().sqrt();
    Ok(scaled.map(|c| c / length))
}

/// Signed distance from `p` to the nearest of `solids` at `states` (m).
pub fn solid_distance(solids: &[Solid], states: &[SolidState], p: Vec3) -> Real {
    solids
        .iter()
        .zip(states)
        .map(|(s, st)| s.shape.material_sdf(st.pose.to_local(p)))
        .fold(Real::INFINITY, Real::min)
}
