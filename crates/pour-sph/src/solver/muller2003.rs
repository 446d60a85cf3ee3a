//! The `paper` solver: weakly compressible SPH of Müller, Charypar & Gross 2003 with the
//! equation of state P = K(ρ − ρ0) (Song et al. 2012, §3.2), read as the README explains.
//!
//! - density  ρ_i = Σ_j m W_poly6(|x_i − x_j|)  (j = i included)
//! - pressure f_i^p = −Σ_{j≠i} m (P_i + P_j)/(2ρ_j) ∇W_spiky(x_i − x_j)
//! - viscosity f_i^v = μ Σ_{j≠i} m (v_j − v_i)/ρ_j ∇²W_visc(|x_i − x_j|)
//! - surface tension (Müller §3.3): n_i = Σ_j m/ρ_j ∇W_poly6, κ-term ∇²c_i =
//!   Σ_j m/ρ_j ∇²W_poly6, f_i^s = −σ ∇²c_i n_i/|n_i| where |n_i| > l
//! - a_i = (f^p + f^v + f^s)/ρ_i + g + wall response
//!
//! Both passes are gather loops: each particle writes only its own slots.

use crate::boundary::FixedParticles;
use crate::boundary::{Guard, PenaltyBoundary};
use crate::kernel::Muller2003Kernels;
use crate::math::{Real, Vec3};
use crate::neighbors::NeighborSearch;
use crate::particles::Particles;
use crate::preset::{PaperParams, PressureForm};
use crate::solid::{Solid, SolidState};
use crate::solver::{Solver, StabilityLimit, StepContext, StepOutcome, land_on};
use rayon::prelude::*;

/// Particles per rayon task: large enough that scheduling does not show.
const CHUNK: usize = 512;

/// The solver of the `paper` preset.
#[derive(Clone, Debug)]
pub struct Muller2003 {
    /// Its parameters.
    pub params: PaperParams,
    kernels: Muller2003Kernels,
    /// m/ρ of every particle, from the density pass: the force pass reads it instead of
    /// dividing per pair.
    volume: Vec<Real>,
}

impl Muller2003 {
    /// A solver with `params`.
    pub fn new(params: PaperParams) -> Self {
        Self {
            params,
            kernels: Muller2003Kernels::new(params.support_radius_m),
            volume: Vec::new(),
        }
    }

    /// The kernels.
    pub fn kernels(&self) -> &Muller2003Kernels {
        &self.kernels
    }

    /// Densities and pressures of all particles (paper eqs. 5 and 6), and their volumes
    /// m/ρ for [`Self::compute_accelerations`].
    pub fn compute_density_pressure(&mut self, particles: &mut Particles, search: &NeighborSearch) {
        let k = &self.kernels;
        let (m, stiffness, rho0) = (
            particles.mass_kg,
            self.params.gas_stiffness,
            self.params.rest_density_kg_m3,
        );
        let positions = &particles.position;
        // Grows only when the particle count does (an emitter's): no allocation per step.
        self.volume.resize(positions.len(), 0.0);
        particles
            .density
            .par_iter_mut()
            .zip(particles.pressure.par_iter_mut())
            .zip(self.volume.par_iter_mut())
            .enumerate()
            .with_min_len(CHUNK)
            .for_each(|(i, ((rho, p), volume))| {
                let mut sum = 0.0;
                match search.cached_neighbors(i, positions) {
                    Some(list) => {
                        let x_i = positions[i];
                        for &j in list {
                            sum += k.poly6((x_i - positions[j as usize]).length_squared());
                        }
                    }
                    None => {
                        search.for_each_neighbor_of(i, positions, |_, _, q2| sum += k.poly6(q2))
                    }
                }
                *rho = m * sum;
                *p = stiffness * (*rho - rho0);
                *volume = m / *rho;
            });
    }

    /// Accelerations of all particles from pressure, viscosity, surface tension, gravity
    /// and the walls (`boundary` lining `solids`, at `states`). Needs current densities
    /// and pressures ([`Self::compute_density_pressure`] for the same particles).
    pub fn compute_accelerations(
        &self,
        particles: &mut Particles,
        search: &NeighborSearch,
        boundary: &PenaltyBoundary,
        solids: &[Solid],
        states: &[SolidState],
    ) {
        let k = &self.kernels;
        let prm = &self.params;
        debug_assert_eq!(
            self.volume.len(),
            particles.len(),
            "densities of other particles"
        );
        let gravity = Vec3::new(0.0, 0.0, -prm.gravity_m_s2);
        let Particles {
            position,
            velocity,
            acceleration,
            density,
            pressure,
            normal,
            ..
        } = particles;
        let (position, velocity, density, pressure) =
            (&*position, &*velocity, &*density, &*pressure);
        let pass = ForcePass {
            kernels: k,
            params: prm,
            search,
            boundary,
            solids,
            states,
            position,
            velocity,
            density,
            pressure,
            volume: &self.volume,
            gravity,
        };
        // The pressure form chosen once per pass, not per pair.
        match prm.pressure_form {
            PressureForm::MullerSymmetric => pass.run::<true>(acceleration, normal),
            PressureForm::PaperDifference => pass.run::<false>(acceleration, normal),
        }
    }

    /// The time step for the current state: the largest that the preset's bound, the
    /// Courant condition on velocity and sound speed, and the force condition allow.
    pub fn stable_time_step(&self, max_speed: Real, max_accel: Real) -> Real {
        let p = &self.params;
        let h = p.support_radius_m;
        let cfl = p.courant_number * h / (p.sound_speed_m_s() + max_speed).max(1e-6);
        let force = p.courant_number * (h / max_accel.max(1e-6)).sqrt();
        p.max_time_step_s
            .min(0.5 * p.boundary_stability_limit_s())
            .min(cfl)
            .min(force)
    }
}

/// The inputs of [`Muller2003::compute_accelerations`]'s gather.
struct ForcePass<'a> {
    kernels: &'a Muller2003Kernels,
    params: &'a PaperParams,
    search: &'a NeighborSearch,
    boundary: &'a PenaltyBoundary,
    solids: &'a [Solid],
    states: &'a [SolidState],
    position: &'a [Vec3],
    velocity: &'a [Vec3],
    density: &'a [Real],
    pressure: &'a [Real],
    volume: &'a [Real],
    gravity: Vec3,
}

impl ForcePass<'_> {
    /// Accelerations and colour-field normals; `SYMMETRIC` is
    /// [`PressureForm::MullerSymmetric`], else [`PressureForm::PaperDifference`].
    fn run<const SYMMETRIC: bool>(&self, acceleration: &mut [Vec3], normal: &mut [Vec3]) {
        let (prm, gravity) = (self.params, self.gravity);
        let (position, velocity, density, pressure) =
            (self.position, self.velocity, self.density, self.pressure);
        acceleration
            .par_iter_mut()
            .zip(normal.par_iter_mut())
            .enumerate()
            .with_min_len(CHUNK)
            .for_each(|(i, (acc, n_out))| {
                let (x_i, v_i) = (position[i], velocity[i]);
                let own = Own {
                    i,
                    v: v_i,
                    density: density[i],
                    pressure: pressure[i],
                    half_volume: 0.5 * self.volume[i],
                };
                let mut sums = PairSums::default();
                match self.search.cached_neighbors(i, position) {
                    Some(list) => {
                        for &j in list {
                            let r = x_i - position[j as usize];
                            self.pair::<SYMMETRIC>(
                                &own,
                                &mut sums,
                                j as usize,
                                r,
                                r.length_squared(),
                            );
                        }
                    }
                    None => self.search.for_each_neighbor_of(i, position, |j, r, q2| {
                        self.pair::<SYMMETRIC>(&own, &mut sums, j, r, q2)
                    }),
                }
                let rho_i = own.density;
                let PairSums {
                    f_pressure,
                    f_viscosity,
                    n,
                    laplacian,
                } = sums;
                let mut force = f_pressure + f_viscosity * prm.viscosity_pa_s;
                let n_len = n.length();
                if n_len > prm.surface_threshold_per_m {
                    force -= n * (prm.surface_tension_n_m * laplacian / n_len);
                }
                *n_out = n;
                *acc = force / rho_i
                    + gravity
                    + self
                        .boundary
                        .acceleration(self.solids, self.states, x_i, v_i);
            });
    }
}

/// A particle's own values, for [`ForcePass::pair`].
struct Own {
    i: usize,
    v: Vec3,
    density: Real,
    pressure: Real,
    /// m/(2ρ_i).
    half_volume: Real,
}

/// The sums of [`ForcePass::pair`] over a particle's neighbours.
#[derive(Default)]
struct PairSums {
    f_pressure: Vec3,
    f_viscosity: Vec3,
    /// The colour field's gradient.
    n: Vec3,
    /// The colour field's Laplacian.
    laplacian: Real,
}

impl ForcePass<'_> {
    /// Neighbour `j` at `r` = x_i − x_j, `q2` = |r|², of particle `own`: its terms of
    /// the module's sums. Always inlined: as a closure called from two loops it was a
    /// call per pair.
    #[inline(always)]
    fn pair<const SYMMETRIC: bool>(
        &self,
        own: &Own,
        sums: &mut PairSums,
        j: usize,
        r: Vec3,
        q2: Real,
    ) {
        let k = self.kernels;
        let volume_j = self.volume[j];
        sums.laplacian += volume_j * k.poly6_laplacian(q2);
        if j == own.i {
            return;
        }
        let q = q2.sqrt();
        let grad = k.spiky_gradient(r, q);
        // m (P_i + P_j)/(2ρ_j) or m (P_i − P_j)/(2ρ_i).
        let pair = if SYMMETRIC {
            0.5 * volume_j * (own.pressure + self.pressure[j])
        } else {
            own.half_volume * (own.pressure - self.pressure[j])
        };
        sums.f_pressure -= grad * pair;
        sums.f_viscosity += (self.velocity[j] - own.v) * (volume_j * k.viscosity_laplacian(q));
        sums.n += k.poly6_gradient(r, q2) * volume_j;
    }
}

/// The `paper` preset's step (§4 (4), ① to ⑥): [`Muller2003`]'s densities, pressures and
/// forces, the penalty response of the fixed particles lining the solids, the paper's
/// time step and its leapfrog, then the guard.
#[derive(Clone, Debug)]
pub struct PaperSolver {
    forces: Muller2003,
    walls: PenaltyBoundary,
}

impl PaperSolver {
    /// The solver of `params` for `solids`, each lined with fixed particles as its
    /// entry of `linings` says
    /// (`particle_radius_m`: a liquid particle's radius, for the contact distance).
    pub fn new(
        params: PaperParams,
        linings: &[FixedParticles],
        particle_radius_m: Real,
        solids: &[Solid],
    ) -> Self {
        Self {
            forces: Muller2003::new(params),
            walls: PenaltyBoundary::new(
                solids,
                linings,
                particle_radius_m,
                params.boundary_stiffness,
                params.boundary_damping,
            ),
        }
    }
}

impl Solver for PaperSolver {
    fn refresh_density(&mut self, particles: &mut Particles, search: &NeighborSearch) {
        self.forces.compute_density_pressure(particles, search);
    }

    fn step(&mut self, ctx: StepContext<'_>) -> StepOutcome {
        let StepContext {
            particles: p,
            search,
            solids,
            states,
            next_states,
            time_s,
            fixed_dt_s,
            solid_speed_m_s,
            remaining_s,
        } = ctx;
        self.forces.compute_density_pressure(p, search);
        self.forces
            .compute_accelerations(p, search, &self.walls, solids, states);
        let stable = paper_time_step(
            &self.forces,
            p,
            solid_speed_m_s,
            fixed_dt_s.map(|dt| dt as Real),
        );
        let (dt_s, last) = land_on(stable, remaining_s);
        let guard = Guard::at(solids, next_states, time_s + dt_s);
        let guard_corrections = leapfrog(p, dt_s as Real, |x_prev, x, v| guard.apply(x_prev, x, v));
        StepOutcome {
            dt_s,
            last,
            guard_corrections,
            solve: None,
        }
    }

    fn stability_limits(&self) -> Vec<StabilityLimit> {
        let p = &self.forces.params;
        let h = p.support_radius_m as f64;
        vec![
            // Explicit viscosity: Δt < h² ρ0 / (8 μ).
            StabilityLimit {
                parameter: "viscosity_pa_s",
                value: p.viscosity_pa_s,
                max_dt_s: h * h * p.rest_density_kg_m3 as f64
                    / (8.0 * p.viscosity_pa_s.max(1e-12) as f64),
                why: "for the explicit viscosity",
                lower: "the viscosity",
            },
            // Pressure waves: Δt < 0.4 h / c with c = √K.
            StabilityLimit {
                parameter: "gas_stiffness",
                value: p.gas_stiffness,
                max_dt_s: 0.4 * h / (p.gas_stiffness.max(1e-12) as f64).sqrt(),
                why: "(sound speed √K)",
                lower: "the stiffness",
            },
        ]
    }

    fn reads_neighbor_lists_twice(&self) -> bool {
        // The density pass and the force pass (8–18 % faster with cached lists).
        true
    }

    fn penalty_walls(&self) -> Option<&PenaltyBoundary> {
        Some(&self.walls)
    }
}

/// The `paper` step's stable Δt (s): `fixed` if the scene sets one, else the solver's
/// Courant and force conditions on the current speeds and accelerations.
fn paper_time_step(
    solver: &Muller2003,
    p: &Particles,
    solid_speed_m_s: Real,
    fixed: Option<Real>,
) -> f64 {
    fixed.unwrap_or_else(|| {
        solver.stable_time_step(p.max_speed().max(solid_speed_m_s), p.max_acceleration())
    }) as f64
}

/// Leapfrog (paper eq. 9): v(t+½) = v(t−½) + Δt a(t); x(t+Δt) = x(t) + Δt v(t+½);
/// v(t) = (v(t−½) + v(t+½))/2; then `confine(x_prev, &mut x, &mut v(t+½))`, the guard.
/// Returns how often the guard acted.
fn leapfrog(
    p: &mut Particles,
    dt: Real,
    confine: impl Fn(Vec3, &mut Vec3, &mut Vec3) -> bool + Sync,
) -> u64 {
    p.position
        .par_iter_mut()
        .zip(p.velocity.par_iter_mut())
        .zip(p.velocity_half.par_iter_mut())
        .zip(p.acceleration.par_iter())
        .with_min_len(2048)
        .map(|(((x, v), v_half), a)| {
            // Each particle's own position before the move: no copy of the array.
            let x_prev = *x;
            let half_new = *v_half + *a * dt;
            *x += half_new * dt;
            let mut v_new = half_new;
            let acted = confine(x_prev, x, &mut v_new);
            *v = 0.5 * (*v_half + v_new);
            *v_half = v_new;
            acted as u64
        })
        .sum()
}
