//! A cup of water tilted and held: does it keep what its geometry says?
//!
//! The built-in cylindrical cup (`meshes/cup.obj`) is filled with water at rest to just
//! below its rim, tilted about the centre of its outside bottom to an angle θ over
//! `tilt_s`, and held there for `hold_s` while the water that spills runs off. At the
//! end the volume it holds (N m/ρ0 of the particles it holds, [`crate::readout`]) is
//! compared with the geometric answer: the cavity's volume below the horizontal plane
//! through the lowest point of the rim (the cavity's opening: the inner edge of the lip,
//! over which the water leaves), computed from the mesh on a fine lattice (cells of
//! 1/90 of the cup's width), independent of the particles.

use crate::Result;
use crate::math::{Real, Vec3};
use crate::scene::{Overrides, Scene};
use crate::simulation::Simulation;
use crate::solid::Solid;
use glam::Quat;
use serde::{Deserialize, Serialize};

/// The tilt runs to do.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TiltConfig {
    /// Tilt angles (degrees).
    pub angles_deg: Vec<f64>,
    /// Particle spacing (m).
    pub spacing_m: Real,
    /// Time to tilt (s).
    pub tilt_s: f64,
    /// Time held at the angle (s).
    pub hold_s: f64,
}

impl TiltConfig {
    /// The full case: 30°, 45° and 60°, particles of 4 mm.
    pub fn full() -> Self {
        Self {
            angles_deg: vec![30.0, 45.0, 60.0],
            spacing_m: 0.004,
            tilt_s: 1.0,
            hold_s: 2.0,
        }
    }

    /// The quick version: 45°, particles of 6 mm, shorter hold.
    pub fn quick() -> Self {
        Self {
            angles_deg: vec![45.0],
            spacing_m: 0.006,
            tilt_s: 0.8,
            hold_s: 1.2,
        }
    }
}

/// One angle's figures.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TiltResult {
    /// The angle (degrees).
    pub angle_deg: f64,
    /// Particles at the start.
    pub particle_count: usize,
    /// Volume at the start (m³).
    pub initial_m3: f64,
    /// Volume the cup holds at the end (m³).
    pub held_m3: f64,
    /// The geometric volume below the rim's lowest point (m³).
    pub geometric_m3: f64,
    /// held / geometric − 1.
    pub relative_error: f64,
    /// Times the geometric guard acted, over the run.
    pub guard_corrections: u64,
    /// Kinetic energy per mass of the held liquid at the end (J/kg): near zero at rest.
    pub final_specific_kinetic_energy_j_per_kg: f64,
    /// Wall-clock time (s).
    pub wall_time_s: f64,
}

/// All angles.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TiltReport {
    /// The set-up.
    pub config: TiltConfig,
    /// One result per angle.
    pub angles: Vec<TiltResult>,
}

/// The scene of one run: the cup, its motion and its water.
pub fn scene(angle_deg: f64, config: &TiltConfig) -> Result<Scene> {
    let text = format!(
        r#"
name = "tilt-{angle_deg}"
duration_s = {duration}
fps = 10
[liquid]
preset = "water"
[liquid.params]
particle_spacing_m = {s}
[[solid]]
name = "cup"
shape = "mesh"
file = "meshes/cup.obj"
[solid.motion]
kind = "tilt"
pivot_m = [0.0, 0.0, 0.0]
axis = [0.0, 1.0, 0.0]
angles_deg = [[0.0, 0.0], [{tilt}, {angle_deg}]]
[[source]]
kind = "fill"
solid = "cup"
level_m = {level}
[domain]
half_width_m = 0.3
height_m = 0.3
"#,
        duration = config.tilt_s + config.hold_s,
        s = config.spacing_m,
        tilt = config.tilt_s,
        // Full to one spacing below the rim (the lip is 6 mm below the top of the
        // cavity's hull at most): the cup spills at every angle tried.
        level = 0.094 - 1.5 * config.spacing_m,
    );
    Scene::from_toml_in(&text, "<tilt validation>", None, &Overrides::default())
}

/// The cavity's volume (m³) below the horizontal plane through the lowest point of its
/// opening, for `solid` turned by `turn` (its own frame; the volume does not depend on
/// where it is).
pub fn volume_below_rim(solid: &Solid, turn: Quat) -> f64 {
    let Some(b) = solid.shape.local_bounds() else {
        return 0.0;
    };
    let size = b.size();
    let cell = size.x.min(size.y) / 90.0;
    let n = |len: Real| ((len / cell).ceil() as usize).max(1);
    let (nx, ny, nz) = (n(size.x), n(size.y), n(size.z));
    let d = Vec3::new(
        size.x / nx as Real,
        size.y / ny as Real,
        size.z / nz as Real,
    );
    let at = |i: usize, j: usize, z: Real| {
        Vec3::new(
            b.min.x + (i as Real + 0.5) * d.x,
            b.min.y + (j as Real + 0.5) * d.y,
            z,
        )
    };
    // The opening: the cavity's points just below the top of the hull.
    let top = b.max.z - 0.25 * d.z;
    let mut plane = Real::INFINITY;
    for j in 0..ny {
        for i in 0..nx {
            let p = at(i, j, top);
            if solid.shape.holds(p) {
                plane = plane.min((turn * p).z);
            }
        }
    }
    if !plane.is_finite() {
        return 0.0;
    }
    use rayon::prelude::*;
    let count: usize = (0..nz)
        .into_par_iter()
        .map(|k| {
            let z = b.min.z + (k as Real + 0.5) * d.z;
            let mut c = 0;
            for j in 0..ny {
                for i in 0..nx {
                    let p = at(i, j, z);
                    if (turn * p).z <= plane && solid.shape.holds(p) {
                        c += 1;
                    }
                }
            }
            c
        })
        .sum();
    count as f64 * (d.x * d.y * d.z) as f64
}

/// Runs one angle.
pub fn run_one(angle_deg: f64, config: &TiltConfig) -> Result<TiltResult> {
    let scene = scene(angle_deg, config)?;
    let duration = scene.duration_s;
    let started = std::time::Instant::now();
    let mut sim = Simulation::new(scene)?;
    let initial = sim.readout();
    sim.advance_to(duration)?;
    let wall_time_s = started.elapsed().as_secs_f64();
    let r = sim.readout();
    let k = sim.solid_index("cup")?;
    let cup = &sim.solids()[k];
    let turn = sim.solid_states()[k].pose.orientation;
    let geometric = volume_below_rim(cup, turn);
    let held = r
        .containers
        .iter()
        .find(|c| c.name == "cup")
        .map_or(0.0, |c| c.held_m3);
    let p = sim.particles();
    let state = sim.solid_states()[k];
    let (mut ke, mut mass) = (0.0, 0.0);
    for i in 0..p.len() {
        if cup.holds(&state, p.position[i]) {
            ke += 0.5 * p.mass_kg as f64 * p.velocity[i].length_squared() as f64;
            mass += p.mass_kg as f64;
        }
    }
    Ok(TiltResult {
        angle_deg,
        particle_count: p.len(),
        initial_m3: initial.total_m3,
        held_m3: held,
        geometric_m3: geometric,
        relative_error: if geometric > 0.0 {
            held / geometric - 1.0
        } else {
            0.0
        },
        guard_corrections: sim.stats().guard_corrections,
        final_specific_kinetic_energy_j_per_kg: ke / mass.max(1e-30),
        wall_time_s,
    })
}

/// Runs every angle of `config`.
pub fn run(config: &TiltConfig) -> Result<TiltReport> {
    let angles = config
        .angles_deg
        .iter()
        .map(|&a| run_one(a, config))
        .collect::<Result<Vec<_>>>()?;
    Ok(TiltReport {
        config: config.clone(),
        angles,
    })
}
