//! A known volume poured into each of the four vessels: does it come to rest at the
//! height the vessel's geometry gives for that volume?
//!
//! Each built-in scene is run with the chosen preset and particle count. At the end,
//! over the N particles the vessel holds (each standing for the volume m/ρ0):
//! - the measured surface height: the xy-plane is cut into square bins of two spacings;
//!   the median over the bins within 60 % of the vessel's inner half-width from its axis
//!   (away from liquid running up or down the walls) of the highest particle in each,
//!   plus s/2;
//! - the geometric height: [`crate::vessel::Vessel::fill_height`] of N m/ρ0;
//! - the volume under the measured surface, [`crate::vessel::Vessel::volume_below`],
//!   against N m/ρ0.

use crate::Result;
use crate::math::Real;
use crate::preset::Preset;
use crate::scene::{Overrides, Scene};
use crate::simulation::Simulation;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A fill run to do (for every built-in scene).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FillConfig {
    /// The preset.
    pub preset: Preset,
    /// Particles poured into each vessel.
    pub particles: usize,
    /// Simulated time (s).
    pub duration_s: f64,
}

/// The figures of one vessel.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FillResult {
    /// The built-in scene (and vessel).
    pub scene: String,
    /// Particles poured.
    pub particle_count: usize,
    /// Particles the vessel holds at the end.
    pub held: usize,
    /// Volume of the held particles, N m/ρ0 (m³).
    pub volume_from_mass_m3: f64,
    /// The measured surface height above the inner bottom (m).
    pub measured_depth_m: f64,
    /// The geometric fill height above the inner bottom for that volume (m).
    pub geometric_depth_m: f64,
    /// (measured − geometric)/geometric depth.
    pub depth_relative_error: f64,
    /// The cavity's volume under the measured surface (m³).
    pub volume_under_surface_m3: f64,
    /// (volume under surface − volume from mass)/volume from mass.
    pub volume_relative_error: f64,
    /// Mean density / ρ0 − 1 of the held particles.
    pub mean_compression: f64,
    /// Kinetic energy per mass at the end (J/kg).
    pub final_specific_kinetic_energy_j_per_kg: f64,
    /// Particles inside a wall at the end (must be 0).
    pub particles_in_wall: usize,
    /// Times the geometric guard acted over the run, per particle-step (steps × the
    /// final particle count): the walls alone should hold the liquid.
    #[serde(default)]
    pub guard_corrections_per_particle_step: f64,
    /// Wall-clock time (s).
    pub wall_time_s: f64,
}

/// The figures of all four vessels.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FillReport {
    /// The set-up.
    pub config: FillConfig,
    /// One result per built-in scene.
    pub vessels: Vec<FillResult>,
}

/// Runs every built-in scene of the paper, and the mesh cup ([`MESH_CUP`]).
pub fn run(config: &FillConfig) -> Result<FillReport> {
    let mut vessels = Vec::new();
    for name in crate::scene::PAPER_SCENES.into_iter().chain([MESH_CUP]) {
        vessels.push(run_one(name, config)?);
    }
    Ok(FillReport {
        config: *config,
        vessels,
    })
}

/// The name of the mesh case: the built-in cup mesh at four times its size (36 cm
/// across, so that the presets' 2 cm particles are 18 across), a stream poured in.
pub const MESH_CUP: &str = "mesh-cup";

/// The mesh case's scene.
fn mesh_cup_scene(overrides: &Overrides) -> Result<Scene> {
    let text = r#"
name = "mesh-cup"
description = "A stream poured into a cup given as a triangle mesh"
duration_s = 5.0
[liquid]
preset = "water"
[[solid]]
name = "cup"
shape = "mesh"
file = "meshes/cup.obj"
scale = 4.0
[[source]]
kind = "stream"
position_m = [0.04, 0.0, 0.62]
speed_m_s = 1.5
radius_m = 0.05
count = 2000
"#;
    Scene::from_toml_in(text, "<fill validation: mesh cup>", None, overrides)
}

/// Runs one built-in scene (or [`MESH_CUP`]).
pub fn run_one(name: &str, config: &FillConfig) -> Result<FillResult> {
    let overrides = Overrides {
        particles: Some(config.particles),
        duration_s: Some(config.duration_s),
        preset: Some(config.preset),
        ..Default::default()
    };
    let scene = if name == MESH_CUP {
        mesh_cup_scene(&overrides)?
    } else {
        Scene::built_in(name, &overrides)?
    };
    let model = scene.liquid.params;
    let started = std::time::Instant::now();
    let mut sim = Simulation::new(scene)?;
    sim.advance_to(config.duration_s)?;
    sim.refresh_density()?;
    let wall_time_s = started.elapsed().as_secs_f64();
    // The container: the first solid that holds liquid, measured in its own frame.
    let k = sim
        .solids()
        .iter()
        .position(|s| s.container)
        .ok_or_else(|| crate::Error::invalid(name, "solid", "the fill check needs a container"))?;
    let (vessel, state) = (&sim.solids()[k], sim.solid_states()[k]);
    let inner_half = match &vessel.shape {
        crate::solid::Shape::Vessel(v) => v.shape.inner_half_extent(),
        _ => vessel
            .shape
            .local_bounds()
            .map_or(0.0, |b| 0.5 * b.size().x.min(b.size().y)),
    };
    let p = sim.particles();
    let s = model.rest_spacing_m();
    let rho0 = model.rest_density_kg_m3() as f64;
    let held: Vec<usize> = (0..p.len())
        .filter(|&i| vessel.holds(&state, p.position[i]))
        .collect();
    let volume = held.len() as f64 * p.mass_kg as f64 / rho0;
    let bin = 2.0 * s;
    let mut tops: BTreeMap<(i64, i64), Real> = BTreeMap::new();
    let reach = 0.6 * inner_half;
    for &i in &held {
        let x = state.pose.to_local(p.position[i]);
        if x.x.abs() > reach || x.y.abs() > reach {
            continue;
        }
        let key = ((x.x / bin).floor() as i64, (x.y / bin).floor() as i64);
        let top = tops.entry(key).or_insert(Real::NEG_INFINITY);
        *top = top.max(x.z);
    }
    let mut heights: Vec<Real> = tops.into_values().collect();
    heights.sort_by(|a, b| a.total_cmp(b));
    let surface_z = heights
        .get(heights.len() / 2)
        .map_or(vessel.inner_bottom_z(), |&z| z + 0.5 * s);
    let bottom = vessel.inner_bottom_z() as f64;
    let measured = surface_z as f64 - bottom;
    let geometric = vessel.fill_height(volume) as f64 - bottom;
    let under = vessel.volume_below(surface_z);
    let mass = p.total_mass().max(1e-30);
    let rho_mean =
        held.iter().map(|&i| p.density[i] as f64).sum::<f64>() / held.len().max(1) as f64;
    Ok(FillResult {
        scene: name.to_string(),
        particle_count: p.len(),
        held: held.len(),
        volume_from_mass_m3: volume,
        measured_depth_m: measured,
        geometric_depth_m: geometric,
        depth_relative_error: if geometric > 0.0 {
            measured / geometric - 1.0
        } else {
            0.0
        },
        volume_under_surface_m3: under,
        volume_relative_error: if volume > 0.0 {
            under / volume - 1.0
        } else {
            0.0
        },
        mean_compression: rho_mean / rho0 - 1.0,
        final_specific_kinetic_energy_j_per_kg: p.kinetic_energy() / mass,
        particles_in_wall: p
            .position
            .iter()
            .filter(|&&x| sim.solid_distance(x) < 0.0)
            .count(),
        guard_corrections_per_particle_step: sim.stats().guard_corrections as f64
            / (sim.stats().steps.max(1) as f64 * p.len().max(1) as f64),
        wall_time_s,
    })
}
