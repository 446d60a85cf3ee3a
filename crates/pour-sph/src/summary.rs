//! `summary.json`: what a run did, with everything needed to check it again.

use crate::neighbors::NeighborStats;
use crate::scene::Scene;
use crate::simulation::{RunStats, Simulation, density_error};
use serde::{Deserialize, Serialize};

/// The summary of a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    /// The program and its version.
    pub program: String,
    /// The scene as run, every default filled in (vessel shape and dimensions included).
    pub scene: Scene,
    /// Particles at the end.
    pub particle_count: usize,
    /// Fixed particles lining the solids (`paper`).
    pub fixed_particle_count: usize,
    /// Boundary particles (none: the DFSPH presets' walls are density maps).
    pub boundary_particle_count: usize,
    /// Boundary particles per liquid particle (none, as above).
    #[serde(default)]
    pub boundary_particles_per_liquid_particle: f64,
    /// Grid nodes of the solids' density maps (DFSPH presets; 52 bytes each).
    #[serde(default)]
    pub density_map_nodes: usize,
    /// The geometric guard's corrections per particle and step: the share of the work
    /// the safety net did that the walls should have done.
    #[serde(default)]
    pub guard_corrections_per_particle_step: f64,
    /// Mean constant-density iterations per step (DFSPH presets; 0 for `paper`).
    pub density_iterations_mean: f64,
    /// Mean divergence-free iterations per step (DFSPH presets; 0 for `paper`).
    pub divergence_iterations_mean: f64,
    /// Frames written (the initial one included).
    pub frames: usize,
    /// Figures gathered while running (steps, time steps, guard corrections).
    pub run: RunStats,
    /// How the fills settled before time zero (zeros without fills).
    #[serde(default)]
    pub settling: crate::simulation::Settling,
    /// Simulated time (s).
    pub simulated_time_s: f64,
    /// Wall-clock time of the simulation (s).
    pub wall_time_s: f64,
    /// Total mass at the start, sources' full count included (kg).
    pub total_mass_first_kg: f64,
    /// Total mass at the end (kg).
    pub total_mass_last_kg: f64,
    /// Particles held by no container at the end (spilled, or never arrived).
    pub particles_outside_vessel: usize,
    /// Particles inside a solid's material at the end (always 0 unless something is
    /// wrong).
    pub particles_in_wall: usize,
    /// max |ρ − ρ0|/ρ0 at the end. Surface particles lack neighbours, so their
    /// densities fall short of ρ0 in any SPH (a third of it at a corner, an error of
    /// 67 %) without the liquid being compressed: see `max_compression`.
    pub max_density_error: f64,
    /// max (ρ − ρ0)⁺/ρ0 at the end: how far the densest particle is compressed, the
    /// incompressibility error.
    #[serde(default)]
    pub max_compression: f64,
    /// mean |ρ − ρ0|/ρ0 at the end.
    pub mean_density_error: f64,
    /// Mean density at the end (kg/m³).
    pub mean_density_kg_m3: f64,
    /// Kinetic energy at the end (J).
    pub kinetic_energy_j: f64,
    /// Emission slots skipped because liquid was there.
    pub blocked_emissions: u64,
    /// The neighbour search of the run compared with the exact one, at the end.
    pub neighbor_search: NeighborStats,
    /// The camera of the run's pictures, every field resolved (set by the program that
    /// renders; `None` when nothing was rendered and no camera was chosen).
    #[serde(default)]
    pub camera: Option<CameraRecord>,
    /// The file formats the run wrote its frames in (`vtu`, `ply`, `obj`, `bgeo`).
    #[serde(default)]
    pub formats: Vec<String>,
    /// Wall-clock time per stage of the program that ran it (s): `simulate`, `surface`,
    /// `render`, `encode`, `files` and `total`.
    #[serde(default)]
    pub stage_times_s: std::collections::BTreeMap<String, f64>,
    /// The read-outs of the last frame: volume held by each container, its fill height,
    /// the volume spilled (`readouts.csv` has every frame's).
    #[serde(default)]
    pub readouts: Option<crate::readout::Readout>,
}

/// A camera as a file records it: where it is, what it looks at, its field of view.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CameraRecord {
    /// Eye position (m).
    pub position_m: [f32; 3],
    /// A point it looks at (m).
    pub target_m: [f32; 3],
    /// The image's up direction (unit).
    pub up: [f32; 3],
    /// Vertical field of view (degrees).
    pub fov_deg: f32,
    /// Image width (pixels).
    pub width_px: u32,
    /// Image height (pixels).
    pub height_px: u32,
}

impl RunSummary {
    /// The summary of `sim` now; `frames` written, `wall_time_s` spent.
    pub fn of(sim: &mut Simulation, frames: usize, wall_time_s: f64) -> Self {
        let neighbor_search = sim.neighbor_stats();
        let scene = sim.scene().clone();
        let p = sim.particles();
        let rho0 = scene.liquid.params.rest_density_kg_m3();
        let (max_err, mean_err) = density_error(p, rho0);
        let (solids, states) = (sim.solids(), sim.solid_states());
        let outside = p
            .position
            .iter()
            .filter(|&&x| !solids.iter().zip(states).any(|(s, st)| s.holds(st, x)))
            .count();
        let in_wall = p
            .position
            .iter()
            .filter(|&&x| crate::simulation::solid_distance(solids, states, x) < 0.0)
            .count();
        let n = p.len().max(1) as f64;
        Self {
            program: format!("pour {}", env!("CARGO_PKG_VERSION")),
            particle_count: p.len(),
            fixed_particle_count: sim.penalty_walls().map_or(0, |w| w.fixed_count()),
            boundary_particle_count: 0,
            boundary_particles_per_liquid_particle: 0.0,
            density_map_nodes: sim.density_maps().map_or(0, |m| m.node_count()),
            guard_corrections_per_particle_step: sim.stats().guard_corrections as f64
                / (sim.stats().steps.max(1) as f64 * p.len().max(1) as f64),
            density_iterations_mean: sim
                .stats()
                .solver
                .density_iterations_mean(sim.stats().steps),
            divergence_iterations_mean: sim
                .stats()
                .solver
                .divergence_iterations_mean(sim.stats().steps),
            frames,
            run: {
                let mut run = sim.stats();
                // No step taken: no smallest step (and JSON has no infinity).
                if run.steps == 0 {
                    run.min_time_step_s = 0.0;
                }
                run
            },
            settling: sim.settling(),
            simulated_time_s: sim.time_s(),
            wall_time_s,
            total_mass_first_kg: scene.particle_count() as f64 * p.mass_kg as f64,
            total_mass_last_kg: p.total_mass(),
            particles_outside_vessel: outside,
            particles_in_wall: in_wall,
            max_density_error: max_err,
            max_compression: p
                .density
                .iter()
                .map(|&rho| ((rho - rho0).max(0.0) / rho0) as f64)
                .fold(0.0, f64::max),
            mean_density_error: mean_err,
            mean_density_kg_m3: p.density.iter().map(|&d| d as f64).sum::<f64>() / n,
            kinetic_energy_j: p.kinetic_energy(),
            blocked_emissions: sim.blocked_emissions(),
            neighbor_search,
            scene,
            camera: None,
            formats: Vec::new(),
            stage_times_s: Default::default(),
            readouts: None,
        }
    }
}
