//! Weakly compressible SPH with the Tait equation of state, after Becker & Teschner 2007,
//! "Weakly compressible SPH for free surface flows" (SCA 2007): the `water-wcsph` preset.
//!
//! The pressure follows the density explicitly (eq. 7, after Monaghan 1994),
//!
//!   p_i = B ((ρ_i/ρ0)^γ − 1),   B = ρ0 c² / γ,   γ = 7,
//!
//! with the density clamped below at ρ0, so a free surface is not pulled together
//! (p ≥ 0, as SPlisHSPlasH's WCSPH does), and the symmetric pressure force (eq. 6)
//!
//!   a_i = −Σ_j m_j (p_i/ρ_i² + p_j/ρ_j²) ∇W_ij − Σ_b ρ0 V_b (p_i/ρ_i²) ∇W_ib,
//!
//! the last sum over the Akinci 2012 boundary particles with the particle's own
//! pressure, as in the DFSPH presets. The speed of sound c bounds the compression: a flow
//! at speed v compresses by about (v/c)², so c = 10 v_max keeps it near 1 % (§4).
//! The step is the Courant condition Δt ≤ λ s / (c + |v|max) (eq. 11, with the smoothing
//! length s = h/2 of the cubic spline), integrated by symplectic Euler (v, then x).
//! Everything else — density summation, viscosity, surface tension, XSPH, walls, guard —
//! is the DFSPH presets' ([`crate::solver::dfsph_bender2015`]), whose pairs and passes
//! [`TaitSolver`] reuses ([`crate::solver::Dfsph::explicit_step`]).

use crate::boundary::Guard;
use crate::boundary::koschier2017::DensityMaps;
use crate::math::Real;
use crate::neighbors::NeighborSearch;
use crate::particles::Particles;
use crate::preset::DfsphParams;
use crate::solid::{Solid, SolidState};
use crate::solver::{
    DfsphSolver, SolveReport, Solver, StabilityLimit, StepContext, StepOutcome, land_on,
};

/// The Tait equation of state of one liquid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaitEos {
    /// Stiffness B = ρ0 c²/γ (Pa).
    pub stiffness_pa: Real,
    /// Exponent γ.
    pub exponent: Real,
    /// Rest density ρ0 (kg/m³).
    pub rest_density_kg_m3: Real,
    /// Speed of sound c (m/s).
    pub sound_speed_m_s: Real,
}

impl TaitEos {
    /// The equation of `params` (its `sound_speed_m_s`, `tait_exponent`, ρ0).
    pub fn new(params: &DfsphParams) -> Self {
        let (c, gamma, rho0) = (
            params.sound_speed_m_s,
            params.tait_exponent,
            params.rest_density_kg_m3,
        );
        Self {
            stiffness_pa: rho0 * c * c / gamma,
            exponent: gamma,
            rest_density_kg_m3: rho0,
            sound_speed_m_s: c,
        }
    }

    /// Pressure (Pa) at the normalised density ρ̂ = ρ/ρ0, clamped at ρ̂ ≥ 1 (so p ≥ 0).
    #[inline]
    pub fn pressure_pa(&self, density_hat: Real) -> Real {
        self.stiffness_pa * (density_hat.max(1.0).powf(self.exponent) - 1.0)
    }

    /// The Courant step λ s / (c + |v|max) (s), `s` the particle spacing (m).
    pub fn courant_time_step_s(
        &self,
        courant_number: Real,
        spacing_m: Real,
        max_speed: Real,
    ) -> Real {
        courant_number * spacing_m / (self.sound_speed_m_s + max_speed.max(0.0))
    }
}

/// The `water-wcsph` preset's step: the Tait equation with the DFSPH presets' pairs,
/// forces and density-map walls ([`DfsphSolver`]'s, whose solves it does not use).
#[derive(Clone, Debug)]
pub struct TaitSolver {
    base: DfsphSolver,
    eos: TaitEos,
}

impl TaitSolver {
    /// The solver of `params` for `solids` at `states`.
    pub fn new(params: DfsphParams, solids: &[Solid], states: &[SolidState]) -> Self {
        Self {
            eos: TaitEos::new(&params),
            base: DfsphSolver::new(params, solids, states),
        }
    }
}

impl Solver for TaitSolver {
    fn refresh_density(&mut self, particles: &mut Particles, search: &NeighborSearch) {
        self.base.refresh_density(particles, search);
    }

    /// Densities for the current positions, the Courant step (eq. 11, within the
    /// preset's bounds, shortened to land on the interval's end), one explicit step of
    /// the equation and the guard against the solids where they are at its end.
    fn step(&mut self, ctx: StepContext<'_>) -> StepOutcome {
        self.base.refresh_density(ctx.particles, ctx.search);
        let eos = self.eos;
        let passes = self.base.passes_mut();
        let p = passes.params;
        let stable = ctx.fixed_dt_s.unwrap_or_else(|| {
            p.adaptive_step_s(eos.courant_time_step_s(
                p.courant_number,
                p.particle_spacing_m,
                ctx.particles.max_speed().max(ctx.solid_speed_m_s),
            )) as f64
        });
        let (dt_s, last) = land_on(stable, ctx.remaining_s);
        let guard = Guard::at(ctx.solids, ctx.next_states, ctx.time_s + dt_s);
        let (density_error, guard_corrections) = passes.explicit_step(
            ctx.particles,
            dt_s as Real,
            |rho_hat| eos.pressure_pa(rho_hat),
            |x_prev, x, v| guard.apply(x_prev, x, v),
        );
        StepOutcome {
            dt_s,
            last,
            guard_corrections,
            solve: Some(SolveReport {
                density_error,
                iteration_limit: p.max_iterations,
                ..Default::default()
            }),
        }
    }

    fn stability_limits(&self) -> Vec<StabilityLimit> {
        self.base.stability_limits()
    }

    fn set_solid_states(&mut self, states: &[SolidState]) {
        self.base.set_solid_states(states);
    }

    fn density_maps(&self) -> Option<&DensityMaps> {
        self.base.density_maps()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pressure_is_zero_at_rest_and_grows_as_rho0_c2_per_compression() {
        let eos = TaitEos::new(&DfsphParams::water_wcsph());
        assert_eq!(eos.pressure_pa(1.0), 0.0);
        assert_eq!(
            eos.pressure_pa(0.9),
            0.0,
            "no tension below the rest density"
        );
        // dp/dρ = c² at ρ0: a 0.1 % compression gives ≈ ρ0 c² · 0.001.
        let p = eos.pressure_pa(1.001) as f64;
        let expected = 998.2 * 40.0f64.powi(2) * 0.001;
        assert!((p / expected - 1.0).abs() < 0.005, "{p} vs {expected}");
    }

    #[test]
    fn the_courant_step_shrinks_with_the_sound_speed() {
        let eos = TaitEos::new(&DfsphParams::water_wcsph());
        let dt = eos.courant_time_step_s(0.4, 0.02, 0.0);
        assert!((dt - 0.4 * 0.02 / 40.0).abs() < 1e-9);
        assert!(eos.courant_time_step_s(0.4, 0.02, 10.0) < dt);
    }
}
