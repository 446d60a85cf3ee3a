//! A tank of liquid at rest: does the pressure grow as ρ0 g depth, is the density the
//! rest density, and how long does the liquid take to settle?
//!
//! A square box of width W is filled to depth D with particles on a lattice at the rest
//! spacing s (D/s layers) and left to settle. The free surface of liquid at ρ0 is at
//! H = N s³/W² (volume over area). Measured at the end:
//! - the pressure slope: the least-squares line p = p0 + k (H − z) through the particles
//!   more than one support radius from the side walls and the floor, k against ρ0 g
//!   (the layer at the walls carries the wall's share of the pressure, see
//!   [`crate::solver::dfsph_bender2015`]; `profile` shows every particle);
//! - density error: mean and max |ρ/ρ0 − 1| over the particles more than one support
//!   radius below the free surface (the surface lacks neighbours in any SPH), and the
//!   mean over all;
//! - settling time: the first time after which the specific kinetic energy
//!   KE/M stays below `settle_threshold_j_per_kg` for the rest of the run.

use super::tank::{Tank, lattice};
use crate::Result;
use crate::math::{Aabb, Real, Vec3};
use crate::preset::LiquidModel;
use serde::{Deserialize, Serialize};

/// A hydrostatic run to do.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct HydrostaticConfig {
    /// The liquid, at its own spacing.
    pub model: LiquidModel,
    /// Inner width of the square tank (m).
    pub width_m: f64,
    /// Depth of the liquid (m).
    pub depth_m: f64,
    /// Simulated time (s).
    pub duration_s: f64,
    /// Threshold of KE/M (J/kg) for "settled".
    pub settle_threshold_j_per_kg: f64,
}

/// The figures of a hydrostatic run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HydrostaticReport {
    /// The preset's name.
    pub preset: String,
    /// The run's set-up.
    pub config: HydrostaticConfig,
    /// Particle spacing (m).
    pub spacing_m: f64,
    /// Liquid particles.
    pub particle_count: usize,
    /// The surface height of liquid at rest density, N s³/W² (m).
    pub surface_height_m: f64,
    /// ρ0 g (Pa/m).
    pub expected_slope_pa_per_m: f64,
    /// The fitted slope k of p against depth (Pa/m).
    pub pressure_slope_pa_per_m: f64,
    /// k/(ρ0 g) − 1.
    pub pressure_slope_relative_error: f64,
    /// The fitted pressure at the surface p0 (Pa).
    pub pressure_at_surface_pa: f64,
    /// Mean |ρ/ρ0 − 1| below the surface layer.
    pub interior_mean_density_error: f64,
    /// Max |ρ/ρ0 − 1| below the surface layer.
    pub interior_max_density_error: f64,
    /// Mean |ρ/ρ0 − 1| over all particles.
    pub mean_density_error: f64,
    /// Mean ρ over all particles / ρ0 − 1 (compression is positive).
    pub mean_compression: f64,
    /// Height of the highest particle + s/2 at the end (m).
    pub top_height_m: f64,
    /// When KE/M stayed below the threshold (s); `None` if it never did.
    pub settle_time_s: Option<f64>,
    /// KE/M at the end (J/kg).
    pub final_specific_kinetic_energy_j_per_kg: f64,
    /// (depth, pressure) samples of the end state for the plot: (m, Pa).
    pub profile: Vec<(f64, f64)>,
    /// (t, KE/M) over the run: (s, J/kg).
    pub kinetic_energy_series: Vec<(f64, f64)>,
    /// Steps taken.
    pub steps: u64,
    /// Mean constant-density iterations per step (DFSPH).
    pub density_iterations_mean: f64,
    /// Mean divergence-free iterations per step (DFSPH).
    pub divergence_iterations_mean: f64,
    /// Wall-clock time (s).
    pub wall_time_s: f64,
}

/// Runs the tank to `duration_s` and measures it.
pub fn run(config: &HydrostaticConfig, preset_name: &str) -> Result<HydrostaticReport> {
    let model = config.model;
    let s = model.rest_spacing_m();
    let nx = ((config.width_m / s as f64).round() as usize).max(2);
    let nz = ((config.depth_m / s as f64).round() as usize).max(2);
    let w = nx as Real * s;
    let bounds = Aabb {
        min: Vec3::ZERO,
        max: Vec3::new(w, w, 3.0 * nz as Real * s),
    };
    let positions = lattice(Vec3::ZERO, [nx, nx, nz], s);
    let started = std::time::Instant::now();
    let mut tank = Tank::new(model, bounds, 1.5 * nz as Real * s, &positions)?;
    let mass = tank.particles().total_mass();
    let samples = (config.duration_s / 0.01).round().max(1.0) as usize;
    let mut ke = Vec::with_capacity(samples + 1);
    for k in 0..=samples {
        let t = config.duration_s * k as f64 / samples as f64;
        tank.advance_to(t)?;
        ke.push((t, tank.particles().kinetic_energy() / mass));
    }
    tank.refresh_density()?;
    let wall_time_s = started.elapsed().as_secs_f64();
    let settle_time_s = ke
        .iter()
        .rposition(|&(_, e)| e >= config.settle_threshold_j_per_kg)
        .map_or(Some(0.0), |k| ke.get(k + 1).map(|p| p.0));

    let p = tank.particles();
    let rho0 = model.rest_density_kg_m3() as f64;
    let g = model.gravity_m_s2() as f64;
    let h = model.support_radius_m() as f64;
    let surface = positions.len() as f64 * (s as f64).powi(3) / (w as f64 * w as f64);
    let interior_xy = |x: Vec3| {
        let (x, y, w) = (x.x as f64, x.y as f64, w as f64);
        x > h && x < w - h && y > h && y < w - h
    };
    let mut profile = Vec::new();
    let (mut sx, mut sy, mut sxx, mut sxy, mut count) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let (mut int_sum, mut int_max, mut int_n, mut all_sum, mut rho_sum) =
        (0.0f64, 0.0f64, 0.0, 0.0, 0.0);
    for i in 0..p.len() {
        let x = p.position[i];
        let depth = surface - x.z as f64;
        let err = (p.density[i] as f64 / rho0 - 1.0).abs();
        all_sum += err;
        rho_sum += p.density[i] as f64;
        if depth > h {
            int_sum += err;
            int_max = int_max.max(err);
            int_n += 1.0;
        }
        if interior_xy(x) {
            let pr = p.pressure[i] as f64;
            profile.push((depth, pr));
            if (x.z as f64) < h {
                continue;
            }
            sx += depth;
            sy += pr;
            sxx += depth * depth;
            sxy += depth * pr;
            count += 1.0;
        }
    }
    let denom = count * sxx - sx * sx;
    let slope = if denom.abs() > 0.0 {
        (count * sxy - sx * sy) / denom
    } else {
        0.0
    };
    let intercept = if count > 0.0 {
        (sy - slope * sx) / count
    } else {
        0.0
    };
    let n = p.len().max(1) as f64;
    let top = p.position.iter().map(|x| x.z).fold(0.0, Real::max) + 0.5 * s;
    let stats = tank.solver_stats();
    Ok(HydrostaticReport {
        preset: preset_name.to_string(),
        config: *config,
        spacing_m: s as f64,
        particle_count: p.len(),
        surface_height_m: surface,
        expected_slope_pa_per_m: rho0 * g,
        pressure_slope_pa_per_m: slope,
        pressure_slope_relative_error: slope / (rho0 * g) - 1.0,
        pressure_at_surface_pa: intercept,
        interior_mean_density_error: if int_n > 0.0 { int_sum / int_n } else { 0.0 },
        interior_max_density_error: int_max,
        mean_density_error: all_sum / n,
        mean_compression: rho_sum / n / rho0 - 1.0,
        top_height_m: top as f64,
        settle_time_s,
        final_specific_kinetic_energy_j_per_kg: ke.last().map_or(0.0, |p| p.1),
        profile,
        kinetic_energy_series: ke,
        steps: tank.steps(),
        density_iterations_mean: stats.density_iterations_mean(tank.steps()),
        divergence_iterations_mean: stats.divergence_iterations_mean(tank.steps()),
        wall_time_s,
    })
}
