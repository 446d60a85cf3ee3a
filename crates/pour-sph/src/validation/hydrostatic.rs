//! A tank of liquid at rest: does the pressure grow as ρ0 g depth, is the density the
//! rest density, and how long does the liquid take to settle?
//!
//! A square box of width W is filled to depth D with particles on a lattice at the rest
//! spacing s (D/s layers) and left to settle. The free surface of liquid at ρ0 is at
//! H = N s³/W² (volume over area); depth is H − z throughout.
//!
//! The pressure is averaged over time: each particle's pressure and height (by its id,
//! as particles are reordered in memory) are summed at every sample (0.01 s) of the last
//! half of the run, when the tank has settled (`water` at 5 mm settles in 0.56 s of 2 s),
//! and the figures below use those means. One step's pressures are not a measurement of
//! the hydrostatic state: DFSPH's pressure is the multiplier of a solve stopped at a
//! tolerance, and the slope fitted to one step's pressures wanders from step to step
//! (with the fit's old range, a standard deviation of 1.4 % and −0.9 % to +6.3 % over the
//! settled last second of the 5 mm tank), which is how a change of rounding alone once
//! moved it by two points. `last_step_pressure_slope_relative_error` keeps the fit to
//! the last step alone for comparison.
//!
//! Measured:
//! - the pressure slope: the least-squares line p = p0 + k (H − z) through the particles
//!   more than one support radius h from the side walls, the floor and the free surface
//!   (H − z > h), k against ρ0 g. Within h of a boundary a particle's sums are
//!   truncated: at the free surface its density is deficient and its pressure clamped
//!   at zero (the layers below carry it), and at the floor the wall's share stands in
//!   for the missing neighbours and the first layers carry an alternating excess (on a
//!   lattice with the cubic spline's support of 2 s the pressure force on a layer is a
//!   central difference of its neighbours, so alternate layers are only weakly tied).
//!   Either boundary's layers in the fit move the slope by points, not by the physics
//!   of the bulk. `layers` shows every layer;
//! - the floor layer: the mean pressure of the particles whose mean height is below s
//!   (the layer resting on the floor), more than h from the side walls, against ρ0 g h_f
//!   with h_f = H − (their mean height): the pressure the floor layer should have at
//!   the depth of its centres;
//! - density error: mean and max |ρ/ρ0 − 1| over the particles more than one support
//!   radius below the free surface (the surface lacks neighbours in any SPH), and the
//!   mean over all, at the end;
//! - settling time: the first time after which the specific kinetic energy
//!   KE/M stays below `settle_threshold_j_per_kg` for the rest of the run.

use super::tank::{Tank, lattice};
use crate::Result;
use crate::math::{Aabb, Real, Vec3};
use crate::neighbors::{NeighborMethod, NeighborSearch};
use crate::particles::Particles;
use crate::preset::DfsphParams;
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
    /// Start of the time average (s): the last half of the run.
    pub average_from_s: f64,
    /// Samples in the time average.
    pub average_samples: usize,
    /// The fitted slope k of the time-averaged p against depth (Pa/m).
    pub pressure_slope_pa_per_m: f64,
    /// k/(ρ0 g) − 1.
    pub pressure_slope_relative_error: f64,
    /// The fitted pressure at the surface p0 (Pa).
    pub pressure_at_surface_pa: f64,
    /// k/(ρ0 g) − 1 of the same fit to the last step's pressures alone.
    pub last_step_pressure_slope_relative_error: f64,
    /// Standard deviation of the single-step k/(ρ0 g) − 1 over the samples averaged.
    pub single_step_slope_relative_error_sd: f64,
    /// The slope a *linear* pressure p = k (H − z) needs for the solver's pressure force
    /// to hold up the fit's particles in the final arrangement, as k/(ρ0 g) − 1
    /// ([`balance_slope_relative_error`]); `None` for `paper`, whose force is another.
    /// The SPH gradient of a settled arrangement is not the continuum's, so this, not 0,
    /// is what the fitted slope can be expected to reach at this resolution.
    #[serde(default)]
    pub balance_slope_relative_error: Option<f64>,
    /// Particles in the floor layer (mean height below s, away from the side walls).
    pub floor_layer_particles: usize,
    /// H − the floor layer's mean height (m).
    pub floor_layer_depth_m: f64,
    /// The floor layer's mean time-averaged pressure (Pa).
    pub floor_layer_pressure_pa: f64,
    /// ρ0 g × the floor layer's depth (Pa).
    pub floor_layer_expected_pa: f64,
    /// floor layer pressure / (ρ0 g depth) − 1.
    pub floor_layer_pressure_relative_error: f64,
    /// Every layer (by mean height, in steps of s, away from the side walls).
    pub layers: Vec<HydrostaticLayer>,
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
    /// (depth, time-averaged pressure) of each particle away from the side walls, for
    /// the plot: (m, Pa).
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

/// One layer of the settled tank: the particles away from the side walls whose mean
/// height is in [k s, (k + 1) s).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct HydrostaticLayer {
    /// Particles in it.
    pub particles: usize,
    /// H − their mean height (m).
    pub depth_m: f64,
    /// Their mean time-averaged pressure (Pa).
    pub pressure_pa: f64,
    /// pressure / (ρ0 g depth) − 1.
    pub pressure_relative_error: f64,
    /// Their mean time-averaged ρ/ρ0 − 1.
    pub density_error: f64,
}

/// Sums of a least-squares line y = a + k x.
#[derive(Clone, Copy, Debug, Default)]
struct LineFit {
    n: f64,
    sx: f64,
    sy: f64,
    sxx: f64,
    sxy: f64,
}

impl LineFit {
    fn add(&mut self, x: f64, y: f64) {
        self.n += 1.0;
        self.sx += x;
        self.sy += y;
        self.sxx += x * x;
        self.sxy += x * y;
    }

    /// (slope k, intercept a); zeros without two distinct x.
    fn line(&self) -> (f64, f64) {
        let denom = self.n * self.sxx - self.sx * self.sx;
        let k = if denom.abs() > 0.0 {
            (self.n * self.sxy - self.sx * self.sy) / denom
        } else {
            0.0
        };
        let a = if self.n > 0.0 {
            (self.sy - k * self.sx) / self.n
        } else {
            0.0
        };
        (k, a)
    }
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
    let n = positions.len();
    let rho0 = model.rest_density_kg_m3() as f64;
    let g = model.gravity_m_s2() as f64;
    let h = model.support_radius_m() as f64;
    let (s64, w64) = (s as f64, w as f64);
    let surface = n as f64 * s64.powi(3) / (w64 * w64);
    let away_from_sides = |x: Vec3| {
        let (x, y) = (x.x as f64, x.y as f64);
        x > h && x < w64 - h && y > h && y < w64 - h
    };
    // The fit's particles: more than h from the side walls, the floor and the surface.
    let in_fit = |x: Vec3, z: f64| away_from_sides(x) && z > h && surface - z > h;

    let started = std::time::Instant::now();
    let mut tank = Tank::new(model, bounds, 1.5 * nz as Real * s, &positions)?;
    let mass = tank.particles().total_mass();
    let samples = (config.duration_s / 0.01).round().max(1.0) as usize;
    let average_from_s = 0.5 * config.duration_s;
    let mut ke = Vec::with_capacity(samples + 1);
    // Per particle (by id): sums of height, pressure and density over the samples.
    let (mut sum_z, mut sum_p, mut sum_rho) = (vec![0.0f64; n], vec![0.0f64; n], vec![0.0f64; n]);
    let mut slopes = Vec::with_capacity(samples + 1);
    for k in 0..=samples {
        let t = config.duration_s * k as f64 / samples as f64;
        tank.advance_to(t)?;
        let p = tank.particles();
        ke.push((t, p.kinetic_energy() / mass));
        if k == 0 || 2 * k < samples {
            continue;
        }
        let mut fit = LineFit::default();
        for i in 0..p.len() {
            let id = p.id[i] as usize;
            let z = p.position[i].z as f64;
            let pr = p.pressure[i] as f64;
            sum_z[id] += z;
            sum_p[id] += pr;
            sum_rho[id] += p.density[i] as f64;
            if in_fit(p.position[i], z) {
                fit.add(surface - z, pr);
            }
        }
        slopes.push(fit.line().0 / (rho0 * g) - 1.0);
    }
    tank.refresh_density()?;
    let wall_time_s = started.elapsed().as_secs_f64();
    let settle_time_s = ke
        .iter()
        .rposition(|&(_, e)| e >= config.settle_threshold_j_per_kg)
        .map_or(Some(0.0), |k| ke.get(k + 1).map(|p| p.0));

    let p = tank.particles();
    let m = slopes.len().max(1) as f64;
    let slope_mean = slopes.iter().sum::<f64>() / m;
    let slope_sd = (slopes.iter().map(|e| (e - slope_mean).powi(2)).sum::<f64>() / m).sqrt();
    // The time averages, and the layers by mean height.
    let top = p.position.iter().map(|x| x.z).fold(0.0, Real::max) + 0.5 * s;
    let mut layers = vec![(0usize, 0.0f64, 0.0f64, 0.0f64); (top / s).ceil() as usize + 1];
    let mut profile = Vec::new();
    let mut fit = LineFit::default();
    for i in 0..p.len() {
        let id = p.id[i] as usize;
        let (z, pr, rho) = (sum_z[id] / m, sum_p[id] / m, sum_rho[id] / m);
        if !away_from_sides(p.position[i]) {
            continue;
        }
        profile.push((surface - z, pr));
        if in_fit(p.position[i], z) {
            fit.add(surface - z, pr);
        }
        let last = layers.len() - 1;
        let l = &mut layers[((z / s64).max(0.0) as usize).min(last)];
        l.0 += 1;
        l.1 += z;
        l.2 += pr;
        l.3 += rho;
    }
    let layers: Vec<HydrostaticLayer> = layers
        .iter()
        .filter(|l| l.0 > 0)
        .map(|&(count, z, pr, rho)| {
            let c = count as f64;
            let depth = surface - z / c;
            HydrostaticLayer {
                particles: count,
                depth_m: depth,
                pressure_pa: pr / c,
                pressure_relative_error: pr / c / (rho0 * g * depth) - 1.0,
                density_error: rho / c / rho0 - 1.0,
            }
        })
        .collect();
    // The floor layer: mean height below s (the first bin, if any particle is in it).
    let floor = layers
        .first()
        .filter(|l| surface - l.depth_m < s64)
        .copied();
    let (slope, intercept) = fit.line();

    let (mut int_sum, mut int_max, mut int_n, mut all_sum, mut rho_sum) =
        (0.0f64, 0.0f64, 0.0, 0.0, 0.0);
    for i in 0..p.len() {
        let depth = surface - p.position[i].z as f64;
        let err = (p.density[i] as f64 / rho0 - 1.0).abs();
        all_sum += err;
        rho_sum += p.density[i] as f64;
        if depth > h {
            int_sum += err;
            int_max = int_max.max(err);
            int_n += 1.0;
        }
    }
    let count = p.len().max(1) as f64;
    let stats = tank.solver_stats();
    Ok(HydrostaticReport {
        preset: preset_name.to_string(),
        config: *config,
        spacing_m: s64,
        particle_count: p.len(),
        surface_height_m: surface,
        expected_slope_pa_per_m: rho0 * g,
        average_from_s,
        average_samples: slopes.len(),
        pressure_slope_pa_per_m: slope,
        pressure_slope_relative_error: slope / (rho0 * g) - 1.0,
        pressure_at_surface_pa: intercept,
        last_step_pressure_slope_relative_error: slopes.last().copied().unwrap_or(0.0),
        single_step_slope_relative_error_sd: slope_sd,
        balance_slope_relative_error: match model {
            LiquidModel::Dfsph(params) => Some(balance_slope_relative_error(
                p,
                &params,
                |i| in_fit(p.position[i], p.position[i].z as f64),
                surface,
            )),
            LiquidModel::Paper(_) => None,
        },
        floor_layer_particles: floor.map_or(0, |l| l.particles),
        floor_layer_depth_m: floor.map_or(0.0, |l| l.depth_m),
        floor_layer_pressure_pa: floor.map_or(0.0, |l| l.pressure_pa),
        floor_layer_expected_pa: floor.map_or(0.0, |l| rho0 * g * l.depth_m),
        floor_layer_pressure_relative_error: floor.map_or(0.0, |l| l.pressure_relative_error),
        layers,
        interior_mean_density_error: if int_n > 0.0 { int_sum / int_n } else { 0.0 },
        interior_max_density_error: int_max,
        mean_density_error: all_sum / count,
        mean_compression: rho_sum / count / rho0 - 1.0,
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

/// The slope of a linear pressure p = k (H − z) (H = `surface_m`) that holds up the
/// `particles` that `include` picks (by slot) against gravity with the symmetric
/// pressure force of the DFSPH and Tait solvers of `params` (Bender & Koschier 2017
/// eq. 12, Becker & Teschner 2007 eq. 6), a_i = −Σ_j m (p_i/ρ_i² + p_j/ρ_j²) ∇W_ij with
/// their cubic spline and each particle's own density ρ: the mean over them of
/// k_i/(ρ0 g) − 1, with k_i = g / (a_i,z per unit k). On a cubic lattice at h = 2 s it is
/// −1.96 % (the operator's first moment is 1.020); on the 5 mm tank settled by DFSPH,
/// +1.8 % to +2.3 %. Only particles whose whole support is liquid (no wall within h)
/// make sense here.
pub fn balance_slope_relative_error(
    particles: &Particles,
    params: &DfsphParams,
    include: impl Fn(usize) -> bool,
    surface_m: f64,
) -> f64 {
    let (positions, density) = (&particles.position, &particles.density);
    let h = params.support_radius_m();
    let kernel = crate::kernel::CubicSpline::new(h);
    let mut search = NeighborSearch::new(NeighborMethod::Exact, h);
    if positions.is_empty() || !search.update(positions) {
        return f64::NAN;
    }
    let m = particles.mass_kg as f64;
    let rho_g = params.rest_density_kg_m3 as f64 * params.gravity_m_s2 as f64;
    let (mut sum, mut count) = (0.0f64, 0usize);
    for i in (0..positions.len()).filter(|&i| include(i)) {
        let depth_i = surface_m - positions[i].z as f64;
        let rho_i = density[i] as f64;
        // a_i,z for k = 1.
        let mut a_z = 0.0f64;
        search.for_each_neighbor_of(i, positions, |j, r, q2| {
            if j != i {
                let grad_z = kernel.gradient(r, q2.sqrt()).z as f64;
                let (depth_j, rho_j) = (surface_m - positions[j].z as f64, density[j] as f64);
                a_z -= m * (depth_i / (rho_i * rho_i) + depth_j / (rho_j * rho_j)) * grad_z;
            }
        });
        if a_z > 0.0 {
            // k_i a_z = g, so k_i/(ρ0 g) = 1/(ρ0 a_z).
            sum += params.gravity_m_s2 as f64 / a_z / rho_g - 1.0;
            count += 1;
        }
    }
    if count == 0 {
        f64::NAN
    } else {
        sum / count as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_line_fit_recovers_a_line() {
        let mut fit = LineFit::default();
        for k in 0..5 {
            let x = 0.01 * k as f64;
            fit.add(x, 3.0 + 9792.0 * x);
        }
        let (k, a) = fit.line();
        assert!(
            (k - 9792.0).abs() < 1e-6 && (a - 3.0).abs() < 1e-9,
            "{k} {a}"
        );
        assert_eq!(LineFit::default().line(), (0.0, 0.0));
    }

    /// On a cubic lattice at rest density the symmetric pressure force of a linear
    /// pressure is the lattice's first moment Σ V (z_j − z_i) ∂W_ij/∂z_i = 1.0200 times
    /// the continuum's (cubic spline, h = 2 s; summed by hand over the 32 neighbours), so
    /// holding the liquid up takes a slope 1/1.0200 − 1 = −1.96 % off ρ0 g.
    #[test]
    fn the_balance_slope_of_a_lattice_is_its_first_moment() {
        let (s, n) = (0.005f32, 12usize);
        let params = DfsphParams {
            particle_spacing_m: s,
            rest_density_kg_m3: 1000.0,
            ..DfsphParams::water()
        };
        let mut particles = Particles::new(params.particle_mass_kg());
        for x in lattice(Vec3::ZERO, [n, n, n], s) {
            particles.push(x, Vec3::ZERO, params.rest_density_kg_m3);
        }
        let (h, top) = (2.0 * s, (n - 1) as Real * s);
        let inside = |x: Vec3| x.min_element() > h + 1e-6 && x.max_element() < top - h - 1e-6;
        let e = balance_slope_relative_error(
            &particles,
            &params,
            |i| inside(particles.position[i]),
            (n as Real * s) as f64,
        );
        assert!((e - (1.0 / 1.0200 - 1.0)).abs() < 2.0e-4, "{e}");
    }
}
