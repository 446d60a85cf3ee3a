//! The collapse of a water column (dam break) against Martin & Moyce 1952, "An
//! experimental study of the collapse of liquid columns on a rigid horizontal plane",
//! Phil. Trans. R. Soc. A 244(882): a column of width a and height 2a (a = 0.05715 m)
//! at the closed end of a tank is released at t = 0.
//!
//! - surge front Z = x/a against T = t √(2g/a) (their Table 2), x the front's distance
//!   from the column's back wall;
//! - residual height η = h/(2a) against τ = t √(g/a) (their Table 6), h the liquid's
//!   height at the back wall.
//!
//! The tank is a slab: `thickness` particles in y between two walls (no periodicity),
//! long enough (16 a) that the front's reflection does not reach back during the run.
//! Measured from the particles, with s the spacing:
//! - the front x is the largest x_i + s/2 over particles within 2 s of the floor that
//!   have at least `thickness` such particles within 2 s behind them (so a droplet
//!   thrown ahead does not count);
//! - the height h is the largest z_i + s/2 over particles within 2 s of the back wall
//!   that have at least `thickness` such particles within 2 s below them.

use super::tank::{Tank, lattice};
use super::{PointError, compare};
use crate::math::{Aabb, Real, Vec3};
use crate::preset::LiquidModel;
use crate::{Error, Result};
use serde::{Deserialize, Serialize};

/// The column width a of Martin & Moyce's 2¼-inch column (m).
pub const COLUMN_WIDTH_M: f64 = 0.05715;

/// Martin & Moyce 1952, Table 2 (T, Z), as in `data/martin_moyce_1952_surge_front.csv`.
pub const SURGE_FRONT_CSV: &str = include_str!("../../data/martin_moyce_1952_surge_front.csv");
/// Martin & Moyce 1952, Table 6 (τ, η), as in
/// `data/martin_moyce_1952_residual_height.csv`.
pub const RESIDUAL_HEIGHT_CSV: &str =
    include_str!("../../data/martin_moyce_1952_residual_height.csv");

/// The range of T over which the front is compared (the 0.84 ≤ T ≤ 3.33).
pub const FRONT_T_RANGE: (f64, f64) = (0.84, 3.33);

/// Parses a two-column CSV with `#` comments and one header line.
pub fn parse_csv(text: &str) -> Result<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty()
            || line.starts_with('#')
            || line.chars().next().is_some_and(char::is_alphabetic)
        {
            continue;
        }
        let mut cols = line.split(',').map(|c| c.trim().parse::<f64>());
        match (cols.next(), cols.next()) {
            (Some(Ok(a)), Some(Ok(b))) => out.push((a, b)),
            _ => {
                return Err(Error::Parse {
                    file: "<Martin & Moyce data>".into(),
                    message: format!("line {}: expected two numbers, found `{line}`", k + 1),
                });
            }
        }
    }
    Ok(out)
}

/// A dam-break run to do.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DamBreakConfig {
    /// The liquid (its spacing is replaced by a / `particles_across`).
    pub model: LiquidModel,
    /// Particles across the column's width a.
    pub particles_across: usize,
    /// Particles across the slab's thickness (y).
    pub thickness_particles: usize,
    /// Simulated time (s).
    pub duration_s: f64,
    /// Interval of the recorded series (s).
    pub sample_interval_s: f64,
}

/// One recorded sample.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DamBreakSample {
    /// Time (s).
    pub t_s: f64,
    /// T = t √(2g/a).
    pub big_t: f64,
    /// Z = x/a of the front.
    pub z: f64,
    /// τ = t √(g/a).
    pub tau: f64,
    /// η = h/(2a) at the back wall.
    pub eta: f64,
}

/// The figures of one dam-break run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DamBreakRun {
    /// The preset's name.
    pub preset: String,
    /// Particles across a.
    pub particles_across: usize,
    /// Particle spacing (m).
    pub spacing_m: f64,
    /// Liquid particles.
    pub particle_count: usize,
    /// Boundary particles (DFSPH) or 0.
    pub boundary_particle_count: usize,
    /// The simulated series.
    pub series: Vec<DamBreakSample>,
    /// The front at each experimental T in [0.84, 3.33] within the run.
    pub front: Vec<PointError>,
    /// The residual height at each experimental τ within the run.
    pub residual_height: Vec<PointError>,
    /// Largest |relative error| of the front.
    pub front_max_abs_relative_error: f64,
    /// Whether every front point is within 10 % (with no time shift).
    pub front_all_within_10_percent: bool,
    /// Largest |relative error| of the residual height.
    pub residual_max_abs_relative_error: f64,
    /// Steps taken.
    pub steps: u64,
    /// Mean constant-density iterations per step (DFSPH).
    pub density_iterations_mean: f64,
    /// Mean divergence-free iterations per step (DFSPH).
    pub divergence_iterations_mean: f64,
    /// Guard corrections.
    pub guard_corrections: u64,
    /// Wall-clock time (s).
    pub wall_time_s: f64,
}

/// Runs one dam break.
pub fn run(config: &DamBreakConfig, preset_name: &str) -> Result<DamBreakRun> {
    let a = COLUMN_WIDTH_M as Real;
    let n = config.particles_across.max(2);
    let ny = config.thickness_particles.max(1);
    let s = a / n as Real;
    let model = with_spacing(config.model, s);
    let g = model.gravity_m_s2() as f64;
    let bounds = Aabb {
        min: Vec3::ZERO,
        max: Vec3::new(16.0 * a, ny as Real * s, 6.0 * a),
    };
    let positions = lattice(Vec3::ZERO, [n, ny, 2 * n], s);
    let started = std::time::Instant::now();
    let mut tank = Tank::new(model, bounds, 3.0 * a, &positions)?;
    let samples = (config.duration_s / config.sample_interval_s)
        .round()
        .max(1.0) as usize;
    let mut series = Vec::with_capacity(samples + 1);
    for k in 0..=samples {
        let t = config.duration_s * k as f64 / samples as f64;
        tank.advance_to(t)?;
        let (x, h) = measure(tank.particles().position.as_slice(), s, ny);
        series.push(DamBreakSample {
            t_s: t,
            big_t: t * (2.0 * g / a as f64).sqrt(),
            z: x / a as f64,
            tau: t * (g / a as f64).sqrt(),
            eta: h / (2.0 * a as f64),
        });
    }
    let wall_time_s = started.elapsed().as_secs_f64();
    let front_data: Vec<(f64, f64)> = parse_csv(SURGE_FRONT_CSV)?
        .into_iter()
        .filter(|&(t, _)| t >= FRONT_T_RANGE.0 - 1e-9 && t <= FRONT_T_RANGE.1 + 1e-9)
        .collect();
    let residual_data = parse_csv(RESIDUAL_HEIGHT_CSV)?;
    let sim_front: Vec<(f64, f64)> = series.iter().map(|p| (p.big_t, p.z)).collect();
    let sim_eta: Vec<(f64, f64)> = series.iter().map(|p| (p.tau, p.eta)).collect();
    let front = compare(&front_data, &sim_front);
    let residual_height = compare(&residual_data, &sim_eta);
    let max_abs = |v: &[PointError]| v.iter().map(|p| p.relative_error.abs()).fold(0.0, f64::max);
    let stats = tank.solver_stats();
    Ok(DamBreakRun {
        preset: preset_name.to_string(),
        particles_across: n,
        spacing_m: s as f64,
        particle_count: positions.len(),
        boundary_particle_count: tank.boundary_particle_count(),
        front_max_abs_relative_error: max_abs(&front),
        front_all_within_10_percent: !front.is_empty()
            && front.iter().all(|p| p.relative_error.abs() <= 0.10),
        residual_max_abs_relative_error: max_abs(&residual_height),
        front,
        residual_height,
        series,
        steps: tank.steps(),
        density_iterations_mean: stats.density_iterations_mean(tank.steps()),
        divergence_iterations_mean: stats.divergence_iterations_mean(tank.steps()),
        guard_corrections: tank.guard_corrections(),
        wall_time_s,
    })
}

/// `model` with particle spacing `s` (m): for DFSPH the spacing itself; for `paper` the
/// mass ρ0 s³ and the support radius scaled as the paper's (0.0457 m at 0.0271 m).
pub fn with_spacing(model: LiquidModel, s: Real) -> LiquidModel {
    match model {
        LiquidModel::Dfsph(mut p) => {
            p.particle_spacing_m = s;
            LiquidModel::Dfsph(p)
        }
        LiquidModel::Paper(mut p) => {
            let ratio = p.support_radius_m / p.rest_spacing_m();
            p.particle_mass_kg = p.rest_density_kg_m3 * s * s * s;
            p.support_radius_m = ratio * s;
            LiquidModel::Paper(p)
        }
    }
}

/// (front x, back-wall height h) in metres, as the module documents.
pub fn measure(positions: &[Vec3], s: Real, thickness: usize) -> (f64, f64) {
    let band = 2.0 * s;
    let mut floor: Vec<Real> = positions
        .iter()
        .filter(|x| x.z < band)
        .map(|x| x.x)
        .collect();
    let mut wall: Vec<Real> = positions
        .iter()
        .filter(|x| x.x < band)
        .map(|x| x.z)
        .collect();
    (
        (leading_edge(&mut floor, band, thickness) + 0.5 * s) as f64,
        (leading_edge(&mut wall, band, thickness) + 0.5 * s) as f64,
    )
}

/// The largest value that has at least `support` values (itself included) within
/// `band` below it; 0 for none.
fn leading_edge(values: &mut [Real], band: Real, support: usize) -> Real {
    values.sort_by(|a, b| a.total_cmp(b));
    for k in (0..values.len()).rev() {
        let lo = values[k] - band;
        let count = values[..=k].iter().rev().take_while(|&&v| v >= lo).count();
        if count >= support {
            return values[k];
        }
    }
    0.0
}
