//! The dam break in salva3d 0.11: its DFSPH solver (Bender & Koschier 2015, 2017) with
//! the cubic spline, on the same liquid particles and the same wall samples as pour's
//! `water` run, with the tolerances and iteration limits set to pour's.
//!
//! What is matched, and how (salva's names on the left):
//!
//! - kernel radius 2 s: `LiquidWorld::new(_, particle_radius = s/2, smoothing_factor = 2)`
//!   gives h = radius · factor · 2 = 2 s;
//! - particle mass ρ0 s³: salva gives each particle the volume 0.8 (2r)³ (SPlisHSPlasH's
//!   habit); the bench overwrites `Fluid::volumes` with s³, so both have m = ρ0 s³;
//! - constant-density solve: salva's error is the mean over the particles of
//!   (ρ*/ρ0 − 1)⁺, the same as pour's, and `max_density_error` is compared with it as a
//!   fraction (its doc says "in percents", its code does not scale it): 0.001 = pour's
//!   0.1 %; `min_pressure_iter` 2, `max_pressure_iter` 100 (pour's 2 and 100; both count
//!   velocity updates);
//! - divergence-free solve: salva's error is the mean of (Dρ/Dt)⁺/ρ0 (1/s) over the
//!   particles with at least 20 neighbours, as pour's, but its threshold is
//!   `max_divergence_error` · 0.01 / Δt of the previous step (a percentage per step, as
//!   SPlisHSPlasH). Before every step the bench sets it to 100 · η_v · Δt_previous, so
//!   the threshold is pour's η_v = 0.001 /s exactly; `min_divergence_iter` 2,
//!   `max_divergence_iter` 50 (pour: 2, and half the density limit);
//! - time step: salva 0.11 takes the step it is given (its CFL code is commented out,
//!   `TimestepManager::compute_substep`), so the bench computes pour's CFL rule
//!   Δt = λ s / |v|max (λ = 0.4, within [10 µs, 5 ms]) from salva's own velocities at the
//!   start of each step, landed on the end of the span in equal steps as pour does;
//! - non-pressure forces: XSPH with ε = 0.05 (salva's `XSPHViscosity` is the same
//!   formula as pour's, ε Σ_j (m/ρ_j)(v_j − v_i) W_ij / Δt) and Akinci 2013 surface
//!   tension (`Akinci2013SurfaceTension`, no adhesion). Salva's cohesion term carries
//!   ρ0 V_j where pour's carries V_j, so its coefficient is pour's γ = σ/(ρ0 h²) divided
//!   by ρ0 (the cohesion matches; salva's curvature term is then 1000× weaker than
//!   pour's, both far below gravity). Pour's explicit Morris viscosity (ν = 10⁻⁶ m²/s)
//!   has no counterpart in salva and is left out there; in pour it is a few flops in the
//!   XSPH pair loop.
//!
//! Not matchable: salva computes the boundary volumes of Akinci 2012 eq. 4,
//! V_b = 1/Σ_k W_bk, every step, without pour's factor γ ≈ 0.70 (so its walls weigh more
//! in the density); it has no warm start of the pressure solve and no geometric guard;
//! and it does not report its iteration counts.

use anyhow::{Context, bail};
use glam::Vec3;
use nalgebra::Vector3;
use pour_sph::kernel::CubicSpline;
use pour_sph::neighbors::{NeighborMethod, NeighborSearch};
use pour_sph::preset::DfsphParams;
use rayon::prelude::*;
use salva3d::LiquidWorld;
use salva3d::object::interaction_groups::InteractionGroups;
use salva3d::object::{Boundary, BoundaryHandle, Fluid, FluidHandle};
use salva3d::solver::{Akinci2013SurfaceTension, DFSPHSolver, DfsphParameters, XSPHViscosity};

/// A salva3d world holding the dam break, stepped with pour's CFL rule.
pub struct SalvaDam {
    world: LiquidWorld,
    fluid: FluidHandle,
    boundary: BoundaryHandle,
    params: DfsphParams,
    time_s: f64,
    steps: u64,
    dt_sum_s: f64,
}

fn to_na(x: Vec3) -> Vector3<f32> {
    Vector3::new(x.x, x.y, x.z)
}

fn to_glam(x: &Vector3<f32>) -> Vec3 {
    Vec3::new(x.x, x.y, x.z)
}

impl SalvaDam {
    /// The liquid at `liquid` (m, at rest) and the wall samples `walls` (m), with pour's
    /// DFSPH parameters `params` (spacing, ρ0, gravity, tolerances, CFL).
    pub fn new(params: DfsphParams, liquid: &[Vec3], walls: &[Vec3]) -> Self {
        let s = params.particle_spacing_m;
        let solver_params = DfsphParameters {
            min_pressure_iter: params.min_iterations as usize,
            max_pressure_iter: params.max_iterations as usize,
            max_density_error: params.max_density_error,
            min_divergence_iter: params.min_divergence_iterations as usize,
            max_divergence_iter: (params.max_iterations / 2).max(1) as usize,
            // Salva's threshold is this percentage of ρ0 per step (· 0.01 / Δt_previous in
            // 1/s): pour's per-step tolerance as it is.
            max_divergence_error: 100.0 * params.max_divergence_error,
        };
        let solver =
            DFSPHSolver::<salva3d::kernel::CubicSplineKernel>::with_parameters(solver_params);
        let mut world = LiquidWorld::new(solver, 0.5 * s, 2.0, 1.0);
        let rho0 = params.rest_density_kg_m3;
        let mut fluid = Fluid::new(
            liquid.iter().map(|&x| to_na(x)).collect(),
            0.5 * s,
            rho0,
            InteractionGroups::default(),
        );
        fluid.volumes.fill(s * s * s);
        let h = params.support_radius_m();
        let gamma_m_s2 = params.surface_tension_n_m / (rho0 * h * h);
        fluid
            .nonpressure_forces
            .push(Box::new(XSPHViscosity::new(params.xsph_coefficient, 0.0)));
        fluid
            .nonpressure_forces
            .push(Box::new(Akinci2013SurfaceTension::new(
                gamma_m_s2 / rho0,
                0.0,
            )));
        let fluid = world.add_fluid(fluid);
        let boundary = world.add_boundary(Boundary::new(
            walls.iter().map(|&x| to_na(x)).collect(),
            InteractionGroups::default(),
        ));
        Self {
            world,
            fluid,
            boundary,
            params,
            time_s: 0.0,
            steps: 0,
            dt_sum_s: 0.0,
        }
    }

    fn fluid(&self) -> anyhow::Result<&Fluid> {
        self.world
            .fluids()
            .get(self.fluid)
            .context("salva lost the fluid")
    }

    /// Simulated time (s).
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Pour's CFL step ([`pour_sph::preset::DfsphParams::cfl_step_s`]) from salva's
    /// velocities.
    fn cfl_time_step_s(&self) -> anyhow::Result<f64> {
        let p = &self.params;
        let max_speed = self
            .fluid()?
            .velocities
            .par_iter()
            .map(|v| v.norm())
            .reduce(|| 0.0, f32::max);
        Ok(p.cfl_step_s(max_speed) as f64)
    }

    /// Advances to `t_end_s` (s), one salva step per CFL step.
    pub fn advance_to(&mut self, t_end_s: f64) -> anyhow::Result<()> {
        let gravity = Vector3::new(0.0, 0.0, -self.params.gravity_m_s2);
        while self.time_s < t_end_s - 1e-12 {
            let remaining = t_end_s - self.time_s;
            let (dt, last) = land_on(self.cfl_time_step_s()?, remaining);
            self.world.step(dt as f32, &gravity);
            self.time_s = if last { t_end_s } else { self.time_s + dt };
            self.dt_sum_s += dt;
            self.steps += 1;
            if self
                .fluid()?
                .positions
                .par_iter()
                .any(|x| !x.iter().all(|c| c.is_finite()))
            {
                bail!(
                    "salva diverged at step {} (t = {} s)",
                    self.steps,
                    self.time_s
                );
            }
        }
        Ok(())
    }

    /// Mean (ρ_i/ρ0 − 1)⁺ over the liquid at its current positions, by salva's density
    /// sum: ρ_i = Σ_j m W_ij + Σ_b ρ0 V_b W_ib with salva's boundary volumes V_b (those of
    /// its last step), the same cubic spline, the particle itself included.
    pub fn density_error(&self) -> anyhow::Result<f64> {
        let fluid = self.fluid()?;
        let boundary = self
            .world
            .boundaries()
            .get(self.boundary)
            .context("salva lost the boundary")?;
        let liquid: Vec<Vec3> = fluid.positions.iter().map(to_glam).collect();
        let walls: Vec<Vec3> = boundary.positions.iter().map(to_glam).collect();
        let volume_m3 = self.params.particle_spacing_m.powi(3);
        mean_density_excess(
            &liquid,
            volume_m3,
            &walls,
            &boundary.volumes,
            self.params.support_radius_m(),
        )
    }
}

/// A step of about `dt` (s) shortened so that `remaining` (s) is met in whole equal
/// steps, and whether it is the last (the rule of pour's simulation and tank).
pub fn land_on(dt: f64, remaining: f64) -> (f64, bool) {
    if !remaining.is_finite() || remaining > 1.0e6 * dt {
        return (dt, false);
    }
    let steps = (remaining / dt).ceil().max(1.0);
    (remaining / steps, steps <= 1.0)
}

/// Mean (ρ̂_i − 1)⁺ with ρ̂_i = Σ_j V W_ij + Σ_b V_b W_ib (cubic spline of support `h_m`,
/// liquid volume `volume_m3` each, wall volumes `wall_volumes_m3`).
pub fn mean_density_excess(
    liquid: &[Vec3],
    volume_m3: f32,
    walls: &[Vec3],
    wall_volumes_m3: &[f32],
    h_m: f32,
) -> anyhow::Result<f64> {
    if liquid.is_empty() {
        return Ok(0.0);
    }
    let kernel = CubicSpline::new(h_m);
    let mut liquid_search = NeighborSearch::new(NeighborMethod::Exact, h_m);
    let mut wall_search = NeighborSearch::new(NeighborMethod::Exact, h_m);
    if !liquid_search.update(liquid) || !wall_search.update(walls) {
        bail!("positions not finite or spread too far for the density check");
    }
    let sum: f64 = (0..liquid.len())
        .into_par_iter()
        .map(|i| {
            let mut rho_hat = 0.0f32;
            liquid_search.for_each_neighbor_of(i, liquid, |_, _, q2| {
                rho_hat += volume_m3 * kernel.value(q2.sqrt());
            });
            wall_search.for_each_neighbor(liquid[i], walls, |b, _, q2| {
                rho_hat += wall_volumes_m3[b] * kernel.value(q2.sqrt());
            });
            (rho_hat - 1.0).max(0.0) as f64
        })
        .sum();
    Ok(sum / liquid.len() as f64)
}
