//! Divergence-free SPH of Bender & Koschier 2015, "Divergence-free smoothed particle
//! hydrodynamics" (SCA 2015), and 2017, "Divergence-free SPH for incompressible and
//! viscous fluids" (IEEE TVCG 23(3)): the `water` and `wine` presets' solver.
//!
//! With the rest volume V = m/ρ0, the normalised density ρ̂_i = ρ_i/ρ0 =
//! Σ_j V W_ij + ρ̂_B(x_i) (fluid j; ρ̂_B the walls' share, from a boundary method of
//! [`crate::boundary`]: density maps, [`crate::boundary::koschier2017`], or Akinci
//! boundary particles, where ρ̂_B = Σ_b V_b W_ib) and its rate
//! Dρ̂_i/Dt = Σ_j V (v_i − v_j)·∇W_ij + (v_i − v_B)·∇ρ̂_B (v_B the wall's velocity), a
//! stiffness κ_i changes the velocities by
//!
//!   Δv_i = −Δt [Σ_j V (κ_i + κ_j) ∇W_ij + κ_i ∇ρ̂_B]
//!
//! (pressure p_i = ρ0 κ_i; the boundary with the one term of Akinci 2012 eq. 10, as
//! SPlisHSPlasH's DFSPH does; the doubled term of full pressure mirroring, κ_b = κ_i in
//! the symmetric form, made our hydrostatic tank gain energy). The one term is the
//! walls' own pressure, −Δt ∫ γ(y) κ_b(y) ∇W(x_i − y) dy; mirrored, κ_b = κ_i, it is
//! the κ_i ∇ρ̂_B above. With density maps the walls' pressure is instead extrapolated
//! from the particle as in a liquid at rest, κ_b(y) = κ_i + g·(y − x_i) (Adami, Hu &
//! Adams 2012, "A generalized wall boundary condition for SPH", JCP 231, eq. 27, for a
//! wall at rest; Band et al. 2018 extrapolate by MLS), which adds −Δt Mᵀg, with M the
//! maps' first moment ([`crate::boundary::koschier2017`]): it does not depend on κ and
//! is applied with gravity, to particles inside the liquid (a drop or a film is not at
//! rest). Mirrored, the layer on a floor carried +21 % of ρ0 g h in our hydrostatic tank
//! (the wall pushed as if the liquid under it were at the layer's own pressure);
//! extrapolated, +1.0 %. With G_f = Σ_j V ∇W_ij and G_b = Σ_b V_b ∇W_ib the factor (2017,
//! eq. 11; 2015, eq. 8, for equal masses) is
//!
//!   α_i = 1 / (|G_f + G_b|² + Σ_j |V ∇W_ij|²)
//!
//! makes one Jacobi step cancel particle i's own error:
//! - divergence-free solve (2017 §4.2): κ_i = (1/Δt) max(Dρ̂_i/Dt, 0) α_i, until the
//!   mean of Dρ̂/Dt is below η_v;
//! - constant-density solve (2017 §4.3): κ_i = (1/Δt²) max(ρ̂*_i − 1, 0) α_i with the
//!   predicted ρ̂*_i = ρ̂_i + Δt Dρ̂_i/Dt, until the mean of ρ̂* − 1 is below η.
//!
//! One step (2017 Algorithm 1, in the order of SPlisHSPlasH: one neighbour search per
//! step): densities and α; divergence-free solve; non-pressure accelerations (gravity,
//! the walls' pressure rise, Morris 1997 viscosity, Akinci 2013 surface tension, XSPH);
//! CFL time step Δt ≤ λ s/|v|max (2017 §4.4); v* = v + Δt a; constant-density solve on v*; x += Δt v*;
//! the geometric guard. Both solves are warm-started with half of the previous step's κ
//! where the particle's error has the same sign (2017 §4.2–4.3 warm-start with the
//! previous values; the half damps what a changed neighbourhood makes stale): 5–8 %
//! fewer divergence-free iterations in our tank and dam break.
//!
//! Every pass is a gather (each particle writes only its own slots) and reductions are
//! fixed-chunk sums taken in order (as [`crate::math::deterministic_sum`]), so results do
//! not depend on the thread count. The per-particle arrays, the neighbour lists included,
//! grow only when particles are added, so a running simulation does not allocate.

use crate::boundary::Guard;
use crate::boundary::koschier2017::DensityMaps;
use crate::kernel::CubicSpline;
use crate::math::{Real, Vec3};
use crate::neighbors::NeighborSearch;
use crate::particles::Particles;
use crate::preset::DfsphParams;
use crate::solid::{Solid, SolidState};
use crate::solver::{
    Akinci2013SurfaceTension, CarriedState, Morris1997Viscosity, SolveReport, Solver,
    StabilityLimit, StepContext, StepOutcome, land_on,
};
use glam::Vec3A;
use rayon::prelude::*;

mod density;
mod pairs;
use pairs::{BLOCK, BlockPairs, PairStore, PairView, with_pair_view};

/// Particles per rayon task.
const CHUNK: usize = 256;

/// The most particles a DFSPH (or Tait) simulation holds: a stored pair keeps its
/// neighbour's index in 23 bits. Scenes are checked against it.
pub const MAX_PARTICLES: usize = pairs::Pair::MAX_INDEX as usize + 1;

/// Particles per partial sum of the error means.
const SUM_CHUNK: usize = 4096;

/// Fewer fluid and boundary neighbours than this (itself included) and a particle is
/// left out of the divergence-free solve: it is at a free surface or flying, where a
/// divergence is expansion into air (SPlisHSPlasH uses 20 in 3D with h = 2 s).
const MIN_NEIGHBOURS_FOR_DIVERGENCE: u32 = 20;

/// Particles in a full neighbourhood at rest (4π/3 (h/s)³ for h = 2s): what a wall's
/// whole density share stands for in neighbour counts.
const FULL_NEIGHBOURHOOD: Real = 33.5;

/// The inputs of the non-pressure accelerations (viscosity, XSPH, surface tension,
/// gravity), one gather per particle.
struct NonPressure<'a, P> {
    kernel: &'a CubicSpline,
    pairs: &'a P,
    velocity: &'a [Vec3A],
    density: &'a [Real],
    /// m/ρ of each particle.
    volume: &'a [Real],
    normal: &'a [Vec3],
    surface_tension: Akinci2013SurfaceTension,
    viscosity: Morris1997Viscosity,
    gravity: Vec3,
    /// ε/Δt of XSPH (1/s).
    xsph: Real,
    mass: Real,
    /// 1/V = ρ0/m: ∇W_ij is the stored V ∇W_ij times this.
    inv_v: Real,
}

impl<P: PairView> NonPressure<'_, P> {
    /// The accelerations into `out`, with the viscosity, XSPH and surface-tension terms
    /// where `VISC`, `XSPH` and `ST` are set.
    fn run<const VISC: bool, const XSPH: bool, const ST: bool>(&self, out: &mut [Vec3]) {
        let (k, velocity, density, volume) =
            (self.kernel, self.velocity, self.density, self.volume);
        let (visc, st, normal, m, xsph) = (
            self.viscosity,
            self.surface_tension,
            self.normal,
            self.mass,
            self.xsph,
        );
        // SSE vectors throughout (lane by lane the same arithmetic as on `Vec3`s, so the
        // same bits; a third of the instructions).
        out.par_iter_mut()
            .enumerate()
            .with_min_len(CHUNK)
            .for_each(|(i, acc)| {
                let (v_i, rho_i, n_i) = (velocity[i], density[i], Vec3A::from(normal[i]));
                let mut a = Vec3A::from(self.gravity);
                self.pairs.for_each(i, |j, r, q2, grad| {
                    let len = q2.sqrt();
                    let volume_j = volume[j];
                    let v_ij = v_i - velocity[j];
                    if VISC {
                        a += visc.pair_acceleration(v_ij, r, q2, volume_j, grad * self.inv_v);
                    }
                    if XSPH {
                        a -= v_ij * (xsph * volume_j * k.value(len));
                    }
                    if ST {
                        let n_j = Vec3A::from(normal[j]);
                        a += st.pair_acceleration(r, len, m, rho_i, density[j], n_i, n_j);
                    }
                });
                *acc = Vec3::from(a);
            });
    }
}

/// The DFSPH solver with its per-particle work arrays.
#[derive(Clone, Debug)]
pub struct Dfsph {
    /// Its parameters.
    pub params: DfsphParams,
    kernel: CubicSpline,
    surface_tension: Akinci2013SurfaceTension,
    viscosity: Morris1997Viscosity,
    /// α_i (m²).
    alpha: Vec<Real>,
    /// ρ̂_i at the current positions.
    density_hat: Vec<Real>,
    /// m/ρ_i at the current positions (m³), for the non-pressure forces.
    volume: Vec<Real>,
    /// Fluid and boundary neighbours, itself included.
    neighbour_count: Vec<u32>,
    /// Fluid neighbours j ≠ i of each particle (with V ∇W_ij or not, as
    /// [`DfsphParams::pair_storage`] says), in blocks of [`BLOCK`] particles: the
    /// solves' iterations read these instead of searching again.
    pairs: PairStore,
    /// ∇ρ̂_B, the gradient of the walls' density share (1/m).
    boundary_gradient: Vec<Vec3>,
    /// v_B·∇ρ̂_B, the walls' own share of the density rate (1/s).
    boundary_flux: Vec<Real>,
    /// ρ̂_B, the walls' share of the normalised density.
    boundary_share: Vec<Real>,
    /// ∫ γ (κ_b − κ_i) ∇W, the walls' pressure beyond the particle's own (m/s²):
    /// [`crate::boundary::BoundarySample::pressure_rise`].
    boundary_rise: Vec<Vec3>,
    /// The walls' share of a particle at rest against them ([`crate::boundary::FluidBoundary::rest_contact_share`]).
    contact_share: Real,
    /// The current iteration's push off the walls alone, κ̃_w (as `kappa_step`).
    kappa_wall: Vec<Real>,
    /// The share of a particle's excess wall share one step removes: 1 for DFSPH's
    /// iterated solve; 0 for the explicit Tait step (only the approach is stopped),
    /// whose steps are so short that removing it at once would throw particles off at
    /// tens of m/s.
    wall_relaxation: Real,
    /// The current iteration's κ̃ = κ Δt² (density) or κ Δt (divergence).
    kappa_step: Vec<Real>,
    /// The constant-density solve's κ of the last step, summed over iterations (m²/s²):
    /// the pressure over ρ0, and the warm start.
    kappa_density: Vec<Real>,
    /// The divergence-free solve's κ̃ = κΔt of this step, summed over iterations (m²/s).
    kappa_divergence: Vec<Real>,
    partial_sums: Vec<f64>,
    /// The velocities during a solve, as 16-byte SSE vectors (the pair passes gather
    /// one aligned load per neighbour): loaded from the particles when a solve starts
    /// and stored back when it ends ([`Self::load_velocities`]).
    velocity_a: Vec<Vec3A>,
    /// The last step taken (s): the divergence-free solve's tolerance is per step, and
    /// runs before this step's length is known.
    last_dt_s: Option<f64>,
}

impl Dfsph {
    /// A solver with `params`.
    pub fn new(params: DfsphParams) -> Self {
        let h = params.support_radius_m();
        Self {
            params,
            kernel: CubicSpline::new(h),
            surface_tension: Akinci2013SurfaceTension::new(
                params.surface_tension_n_m,
                params.rest_density_kg_m3,
                h,
            ),
            viscosity: Morris1997Viscosity::new(params.kinematic_viscosity_m2_s, h),
            alpha: Vec::new(),
            density_hat: Vec::new(),
            volume: Vec::new(),
            neighbour_count: Vec::new(),
            pairs: PairStore::default(),
            boundary_gradient: Vec::new(),
            boundary_flux: Vec::new(),
            boundary_share: Vec::new(),
            boundary_rise: Vec::new(),
            contact_share: Real::INFINITY,
            kappa_wall: Vec::new(),
            wall_relaxation: 1.0,
            kappa_step: Vec::new(),
            kappa_density: Vec::new(),
            kappa_divergence: Vec::new(),
            last_dt_s: None,
            partial_sums: Vec::new(),
            velocity_a: Vec::new(),
        }
    }

    /// The rest volume V = m/ρ0 of a particle (m³), the factor of the stored gradients.
    fn rest_volume(&self) -> Real {
        self.params.particle_mass_kg() / self.params.rest_density_kg_m3
    }

    /// The kernel.
    pub fn kernel(&self) -> &CubicSpline {
        &self.kernel
    }

    /// Reorders the state kept from step to step (the warm start of the pressure solve)
    /// with the particles: slot `s` takes particle `order[s]`.
    pub fn permute(&mut self, order: &[u32], scratch: &mut Vec<Real>) {
        for warm in [&mut self.kappa_density, &mut self.kappa_divergence] {
            // Particles emitted since the last step sit at the end, after the slots the
            // warm starts were computed for: they start with none (zero), and every
            // value moves with its particle. (Skipping the permutation here attached
            // the warm starts to other particles when a reorder followed an emission.)
            if warm.is_empty() || warm.len() > order.len() {
                continue;
            }
            warm.resize(order.len(), 0.0);
            crate::particles::permute_into(warm, order, scratch);
        }
    }

    /// The state one step hands to the next (the warm starts of both solves), for
    /// checkpoints: everything else is recomputed from the particles every step.
    fn warm_starts(&self) -> [&Vec<Real>; 2] {
        [&self.kappa_density, &self.kappa_divergence]
    }

    fn resize(&mut self, n: usize) {
        if self.alpha.len() != n {
            self.alpha.resize(n, 0.0);
            self.density_hat.resize(n, 1.0);
            self.volume.resize(n, 0.0);
            self.neighbour_count.resize(n, 0);
            self.boundary_gradient.resize(n, Vec3::ZERO);
            self.boundary_flux.resize(n, 0.0);
            self.boundary_share.resize(n, 0.0);
            self.boundary_rise.resize(n, Vec3::ZERO);
            self.kappa_wall.resize(n, 0.0);
            self.kappa_step.resize(n, 0.0);
            self.kappa_density.resize(n, 0.0);
            self.kappa_divergence.resize(n, 0.0);
            self.velocity_a.resize(n, Vec3A::ZERO);
        }
    }

    /// Copies the particles' velocities into [`Self::velocity_a`] for a solve's passes.
    fn load_velocities(&mut self, particles: &Particles) {
        self.velocity_a
            .par_iter_mut()
            .zip(particles.velocity.par_iter())
            .with_min_len(2048)
            .for_each(|(a, v)| *a = Vec3A::from(*v));
    }

    /// Copies [`Self::velocity_a`] back into the particles' velocities (bit for bit:
    /// the passes' arithmetic on x, y, z is the same as on a `Vec3`).
    fn store_velocities(&self, particles: &mut Particles) {
        particles
            .velocity
            .par_iter_mut()
            .zip(self.velocity_a.par_iter())
            .with_min_len(2048)
            .for_each(|(v, a)| *v = Vec3::from(*a));
    }

    /// The CFL time step (s, [`DfsphParams::cfl_step_s`]).
    pub fn cfl_time_step(&self, particles: &Particles, solid_speed_m_s: Real) -> Real {
        self.params
            .cfl_step_s(particles.max_speed().max(solid_speed_m_s))
    }

    /// The mean of the sources computed by `source` (each particle's own value), with
    /// κ̃_i = source_i · α_i written for the next velocity pass.
    /// Reads the velocities of [`Self::velocity_a`].
    fn source_pass(&mut self, particles: &Particles, dt: Real, density: bool) -> f64 {
        let velocity = &self.velocity_a;
        let (alpha, rho_hat, count) = (&self.alpha, &self.density_hat, &self.neighbour_count);
        let (b_grad, b_flux, b_share) = (
            &self.boundary_gradient,
            &self.boundary_flux,
            &self.boundary_share,
        );
        let contact = self.contact_share;
        let relax = self.wall_relaxation;
        // An iterated solve keeps the walls' constraint everywhere; an explicit step
        // (no relaxation) only where the liquid is thin (see below).
        let everywhere = relax > 0.0;
        assert!(
            self.pairs.blocks() >= self.kappa_step.len().div_ceil(BLOCK),
            "pairs not stored"
        );
        let (kernel, v) = (&self.kernel, self.rest_volume());
        // One task item per pair block, its particles in a plain loop (the per-particle
        // closure of a particle iterator was not inlined: 125 instructions per particle).
        with_pair_view!(&self.pairs, &particles.position, kernel, v, |pairs| self
            .kappa_step
            .par_chunks_mut(BLOCK)
            .zip(self.kappa_wall.par_chunks_mut(BLOCK))
            .enumerate()
            .for_each(|(b, (kappa, kappa_w))| {
                let block = pairs.block(b);
                for (slot, (kappa, kappa_w)) in kappa.iter_mut().zip(kappa_w).enumerate() {
                    let i = b * BLOCK + slot;
                    let v_i = velocity[i];
                    let wall_rate = v_i.dot(Vec3A::from(b_grad[i])) - b_flux[i];
                    // Σ_j (v_i − v_j)·V∇W_ij summed per axis, the axes added at the end: one SSE
                    // multiply and add per pair instead of a dot product's shuffles (rounds
                    // differently from a sum of dot products).
                    let mut rate_by_axis = Vec3A::ZERO;
                    block.for_each_gradient(slot, |j, grad| {
                        rate_by_axis += (v_i - velocity[j]) * grad;
                    });
                    let rate = wall_rate + rate_by_axis.element_sum();
                    let source = if density {
                        (rho_hat[i] + dt * rate - 1.0).max(0.0)
                    } else if count[i] < MIN_NEIGHBOURS_FOR_DIVERGENCE {
                        0.0
                    } else {
                        rate.max(0.0)
                    };
                    // κ̃ = source·α; a particle with α = 0 has no neighbours to push, and
                    // the error below is recovered as κ̃/α over the others.
                    *kappa = source * alpha[i];
                    // The walls' own constraint: their share may not exceed that of a
                    // particle at rest against them, so that a particle with too few
                    // neighbours to be compressed (a lone drop) is kept off them too. It
                    // moves the particle alone (not its neighbours), by what the liquid's
                    // constraint does not already ask.
                    // With the explicit Tait step only where the liquid is too thin to be
                    // compressed against the wall (a drop, a film): a Jacobi push over its
                    // short step would throw a lattice's corner particles (where the walls'
                    // share is rightly above a flat wall's) out at tens of m/s.
                    let thin =
                        everywhere || block.count(slot) < MIN_NEIGHBOURS_FOR_DIVERGENCE as usize;
                    let excess = if thin {
                        b_share[i] - contact
                    } else {
                        Real::NEG_INFINITY
                    };
                    let wall_source = if density {
                        excess * relax + dt * wall_rate
                    } else if excess >= 0.0 {
                        wall_rate
                    } else {
                        0.0
                    };
                    let g2 = b_grad[i].length_squared();
                    *kappa_w = if wall_source > source && g2 > 1.0e-6 {
                        (wall_source - source) / g2
                    } else {
                        0.0
                    };
                }
            }));
        let n = particles.len();
        if n == 0 {
            return 0.0;
        }
        // The mean in fixed chunks summed in order (as `deterministic_sum`), into a kept
        // buffer so that iterating does not allocate.
        let (kappa, kappa_w, b_grad) =
            (&self.kappa_step, &self.kappa_wall, &self.boundary_gradient);
        self.partial_sums.resize(n.div_ceil(SUM_CHUNK), 0.0);
        self.partial_sums
            .par_iter_mut()
            .enumerate()
            .for_each(|(c, out)| {
                *out = (c * SUM_CHUNK..((c + 1) * SUM_CHUNK).min(n))
                    .map(|i| {
                        let wall = (kappa_w[i] * b_grad[i].length_squared()) as f64;
                        if alpha[i] > 0.0 {
                            (kappa[i] / alpha[i]) as f64 + wall
                        } else {
                            wall
                        }
                    })
                    .sum();
            });
        self.partial_sums.iter().sum::<f64>() / n as f64
    }

    /// v_i −= (1/Δt)[Σ_j V (κ̃_i + κ̃_j) ∇W_ij + Σ_b V_b κ̃_i ∇W_ib] for the density
    /// solve (κ̃ = κΔt²), or without the 1/Δt for the divergence solve (κ̃ = κΔt).
    /// Adds κ̃ to the running sum of the solve (`density` or divergence). Updates the
    /// velocities of [`Self::velocity_a`].
    fn velocity_pass(&mut self, positions: &[Vec3], scale: Real, density: bool) {
        let (kappa, kappa_w) = (&self.kappa_step, &self.kappa_wall);
        let b_grad = &self.boundary_gradient;
        let (kernel, v) = (&self.kernel, self.rest_volume());
        let sums = if density {
            &mut self.kappa_density
        } else {
            &mut self.kappa_divergence
        };
        assert!(
            self.pairs.blocks() >= kappa.len().div_ceil(BLOCK),
            "pairs not stored"
        );
        // One task item per pair block, as in the source pass.
        with_pair_view!(&self.pairs, positions, kernel, v, |pairs| self
            .velocity_a
            .par_chunks_mut(BLOCK)
            .zip(sums.par_chunks_mut(BLOCK))
            .enumerate()
            .for_each(|(b, (v, kappa_sum))| {
                let block = pairs.block(b);
                for (slot, (v_i, kappa_sum)) in v.iter_mut().zip(kappa_sum).enumerate() {
                    let i = b * BLOCK + slot;
                    let k_i = kappa[i];
                    let mut dv = Vec3A::from(b_grad[i]) * (k_i + kappa_w[i]);
                    block.for_each_gradient(slot, |j, grad| {
                        dv += grad * (k_i + kappa[j]);
                    });
                    *v_i -= dv * scale;
                    *kappa_sum += k_i;
                }
            }));
    }

    /// Applies half of the last step's summed κ of the constant-density solve
    /// (`density`, over this step's `dt`) or of the divergence-free solve (`dt` unused)
    /// to the particles whose error has the same sign now, and restarts that sum.
    fn warm_start(&mut self, particles: &Particles, dt: Real, density: bool) {
        let _ = self.source_pass(particles, dt, density);
        // κ (m²/s²) × Δt² for the density solve; κ̃ = κΔt is kept as is for divergence.
        let (previous, scale, velocity_scale) = if density {
            (&mut self.kappa_density, dt * dt, 1.0 / dt)
        } else {
            (&mut self.kappa_divergence, 1.0, 1.0)
        };
        self.kappa_step
            .par_iter_mut()
            .zip(previous.par_iter_mut())
            .with_min_len(2048)
            .for_each(|(k_step, k_prev)| {
                *k_step = if *k_step > 0.0 && *k_prev > 0.0 {
                    0.5 * *k_prev * scale
                } else {
                    0.0
                };
                *k_prev = 0.0;
            });
        // The warm start carries the liquid's pressure only; the walls' push is
        // recomputed by the first iteration.
        self.kappa_wall.iter_mut().for_each(|k| *k = 0.0);
        self.velocity_pass(&particles.position, velocity_scale, density);
    }

    /// The divergence-free solve (2017 §4.2, Algorithm 2) on the current velocities,
    /// until the mean density change over a step of `dt_s`, |Dρ/Dt|·Δt/ρ0, is at most
    /// `max_divergence_error` (SPlisHSPlasH's convention: the step is the last one taken,
    /// as the solve runs before this step's CFL condition is known); returns
    /// (iterations, mean divergence error in 1/s).
    /// Needs [`Self::compute_density_and_factor`] for the current positions.
    pub fn divergence_solve(&mut self, particles: &mut Particles, dt_s: f64) -> (u32, f64) {
        self.resize(particles.len());
        let p = self.params;
        let tolerance_per_s = p.max_divergence_error as f64 / dt_s.max(1e-9);
        let max = (p.max_iterations / 2).max(1);
        self.load_velocities(particles);
        // Warm start (2017 §4.2): half of last step's κ̃, where the liquid diverges now.
        self.warm_start(particles, 0.0, false);
        let mut error = self.source_pass(particles, 0.0, false);
        let mut iterations = 0;
        while (error > tolerance_per_s || iterations < p.min_divergence_iterations)
            && iterations < max
        {
            self.velocity_pass(&particles.position, 1.0, false);
            iterations += 1;
            error = self.source_pass(particles, 0.0, false);
        }
        self.store_velocities(particles);
        (iterations, error)
    }

    /// Non-pressure accelerations into `particles.acceleration`: gravity, viscosity,
    /// surface tension and XSPH (as an acceleration over `dt`). Needs
    /// [`Self::compute_density_and_factor`] for the current positions: its stored pairs
    /// are the neighbours here (in the search's order, so the sums are the same as a
    /// search's), and the search need not keep lists of its own.
    pub fn compute_non_pressure(&mut self, particles: &mut Particles, dt: Real) {
        // The velocities as SSE vectors, as the solves read them.
        self.load_velocities(particles);
        let velocity = &self.velocity_a;
        let k = &self.kernel;
        let p = &self.params;
        let m = p.particle_mass_kg();
        let h = k.h;
        let st = self.surface_tension;
        let Particles {
            position,
            acceleration,
            density,
            normal,
            ..
        } = particles;
        let (position, density) = (&*position, &*density);
        let volume = &self.volume;
        let inv_v = p.rest_density_kg_m3 / m;
        with_pair_view!(&self.pairs, position, k, self.rest_volume(), |pairs| {
            if st.active() {
                normal
                    .par_iter_mut()
                    .enumerate()
                    .with_min_len(CHUNK)
                    .for_each(|(i, n_i)| {
                        let mut n = Vec3A::ZERO;
                        // (m/ρ_j) ∇W_ij from V ∇W_ij.
                        pairs.for_each_gradient(i, |j, grad| {
                            n += grad * (volume[j] * inv_v);
                        });
                        *n_i = Vec3::from(n * h);
                    });
            }
            let forces = NonPressure {
                kernel: k,
                pairs,
                velocity,
                density,
                volume,
                normal,
                surface_tension: st,
                viscosity: self.viscosity,
                gravity: Vec3::new(0.0, 0.0, -p.gravity_m_s2),
                xsph: p.xsph_coefficient / dt.max(1.0e-9),
                mass: m,
                inv_v,
            };
            // The terms that are on, chosen once per pass rather than per pair.
            match (
                forces.viscosity.kinematic_viscosity_m2_s > 0.0,
                forces.xsph > 0.0,
                st.active(),
            ) {
                (true, true, true) => forces.run::<true, true, true>(acceleration),
                (true, true, false) => forces.run::<true, true, false>(acceleration),
                (true, false, true) => forces.run::<true, false, true>(acceleration),
                (true, false, false) => forces.run::<true, false, false>(acceleration),
                (false, true, true) => forces.run::<false, true, true>(acceleration),
                (false, true, false) => forces.run::<false, true, false>(acceleration),
                (false, false, true) => forces.run::<false, false, true>(acceleration),
                (false, false, false) => forces.run::<false, false, false>(acceleration),
            }
        })
    }

    /// The rest of a step once the divergence-free solve is done and `dt` (s) chosen:
    /// non-pressure forces, v* = v + Δt a, the constant-density solve (2017 §4.3,
    /// Algorithm 3) with a warm start, x += Δt v*, and `guard(x_prev, &mut x, &mut v)`.
    /// Fills `particles.pressure` (Pa). Returns (iterations, mean density error, guard
    /// corrections).
    pub fn advance(
        &mut self,
        particles: &mut Particles,
        dt: Real,
        guard: impl Fn(Vec3, &mut Vec3, &mut Vec3) -> bool + Sync,
    ) -> (u32, f64, u64) {
        self.resize(particles.len());
        self.apply_non_pressure(particles, dt, true);

        let p = self.params;
        let (inv_dt, dt2) = (1.0 / dt, dt * dt);
        self.load_velocities(particles);
        // Warm start: half of last step's κ, where the liquid is compressed now.
        self.warm_start(particles, dt, true);

        let mut error = self.source_pass(particles, dt, true);
        let mut iterations = 0;
        while (error > p.max_density_error as f64 || iterations < p.min_iterations)
            && iterations < p.max_iterations
        {
            self.velocity_pass(&particles.position, inv_dt, true);
            iterations += 1;
            error = self.source_pass(particles, dt, true);
        }
        self.store_velocities(particles);
        let rho0 = p.rest_density_kg_m3;
        // The pressure: both solves' κ as accelerations over this step.
        particles
            .pressure
            .par_iter_mut()
            .zip(self.kappa_density.par_iter_mut())
            .zip(self.kappa_divergence.par_iter())
            .with_min_len(2048)
            .for_each(|((pressure, kappa), kappa_v)| {
                *kappa /= dt2;
                *pressure = rho0 * (*kappa + *kappa_v * inv_dt);
            });

        let corrections = self.move_and_guard(particles, dt, guard);
        (iterations, error, corrections)
    }

    /// v += Δt a with the non-pressure accelerations a of [`Self::compute_non_pressure`],
    /// and with `wall_rise` the walls' hydrostatic pressure rise, v −= Δt Mᵀg (module
    /// docs), on the particles inside the liquid (as many neighbours as the
    /// divergence-free solve asks; not a drop or a film, which are not hydrostatic).
    fn apply_non_pressure(&mut self, particles: &mut Particles, dt: Real, wall_rise: bool) {
        self.compute_non_pressure(particles, dt);
        let (rise, count) = (&self.boundary_rise, &self.neighbour_count);
        particles
            .velocity
            .par_iter_mut()
            .zip(particles.acceleration.par_iter())
            .enumerate()
            .with_min_len(2048)
            .for_each(|(i, (v, a))| {
                *v += *a * dt;
                if wall_rise && count[i] >= MIN_NEIGHBOURS_FOR_DIVERGENCE {
                    *v -= rise[i] * dt;
                }
            });
    }

    /// x += Δt v, then `guard(x_prev, &mut x, &mut v)`; returns the guard's corrections.
    fn move_and_guard(
        &mut self,
        particles: &mut Particles,
        dt: Real,
        guard: impl Fn(Vec3, &mut Vec3, &mut Vec3) -> bool + Sync,
    ) -> u64 {
        particles
            .position
            .par_iter_mut()
            .zip(particles.velocity.par_iter_mut())
            .zip(particles.velocity_half.par_iter_mut())
            .with_min_len(2048)
            .map(|((x, v), v_half)| {
                // Each particle's own position before the move: no copy of the array.
                let x_prev = *x;
                *x += *v * dt;
                let acted = guard(x_prev, x, v);
                *v_half = *v;
                acted as u64
            })
            .sum()
    }

    /// One explicit step of an equation of state once densities are computed for the
    /// current positions ([`crate::solver::tait_becker2007`]): non-pressure forces,
    /// v += Δt (a + a_p) with p_i = `pressure_of(ρ̂_i)` (Pa), x += Δt v, the guard. Fills
    /// `particles.pressure` (Pa). Returns (mean density error (ρ̂ − 1)⁺, guard
    /// corrections). The walls' pressure stays the particle's own (mirrored): with the
    /// extrapolated rise the Tait tank (1 cm) did not settle in 0.8 s (KE/M 5.5·10⁻³
    /// J/kg against 9·10⁻⁵) though its floor layer fell from +109 % to +50 %.
    pub fn explicit_step(
        &mut self,
        particles: &mut Particles,
        dt: Real,
        pressure_of: impl Fn(Real) -> Real + Sync,
        guard: impl Fn(Vec3, &mut Vec3, &mut Vec3) -> bool + Sync,
    ) -> (f64, u64) {
        self.resize(particles.len());
        self.wall_relaxation = 0.0;
        self.load_velocities(particles);
        let error = self.source_pass(particles, dt, true);
        self.wall_relaxation = 1.0;
        self.apply_non_pressure(particles, dt, false);
        // κ_i = p_i/(ρ0 ρ̂_i²) makes the velocity pass's Σ_j V (κ_i + κ_j) ∇W_ij
        // + κ_i Σ_b V_b ∇W_ib the symmetric pressure acceleration; κ̃ = κ Δt² as there.
        let rho0 = self.params.rest_density_kg_m3;
        let dt2 = dt * dt;
        self.kappa_step
            .par_iter_mut()
            .zip(particles.pressure.par_iter_mut())
            .zip(self.density_hat.par_iter())
            .with_min_len(2048)
            .for_each(|((kappa, pressure), &rho_hat)| {
                let p = pressure_of(rho_hat);
                *pressure = p;
                *kappa = p / (rho0 * rho_hat.max(1.0e-3).powi(2)) * dt2;
            });
        self.load_velocities(particles);
        self.velocity_pass(&particles.position, 1.0 / dt, true);
        self.store_velocities(particles);
        let corrections = self.move_and_guard(particles, dt, guard);
        (error, corrections)
    }

    /// The explicit terms' stability limits (the viscosity's and the surface tension's).
    pub fn stability_limits(&self) -> Vec<StabilityLimit> {
        let p = &self.params;
        let h = p.support_radius_m() as f64;
        vec![
            StabilityLimit {
                parameter: "kinematic_viscosity_m2_s",
                value: p.kinematic_viscosity_m2_s,
                max_dt_s: h * h / (8.0 * p.kinematic_viscosity_m2_s.max(1e-12) as f64),
                why: "for the explicit viscosity",
                lower: "the viscosity",
            },
            StabilityLimit {
                parameter: "surface_tension_n_m",
                value: p.surface_tension_n_m,
                max_dt_s: p.capillary_time_step_s(),
                why: "for capillary waves (Brackbill 1992)",
                lower: "the surface tension",
            },
        ]
    }
}

/// The `water` and `wine` presets' step: [`Dfsph`] with the density maps of the solids
/// ([`crate::boundary::koschier2017`]) as its walls.
#[derive(Clone, Debug)]
pub struct DfsphSolver {
    dfsph: Dfsph,
    maps: DensityMaps,
}

impl DfsphSolver {
    /// The solver of `params` for `solids` at `states`.
    pub fn new(params: DfsphParams, solids: &[Solid], states: &[SolidState]) -> Self {
        let dfsph = Dfsph::new(params);
        let maps = DensityMaps::new(
            solids,
            states,
            dfsph.kernel(),
            params.particle_spacing_m,
            Vec3::new(0.0, 0.0, -params.gravity_m_s2),
        );
        Self { dfsph, maps }
    }

    /// The solver's passes and state.
    pub fn dfsph(&self) -> &Dfsph {
        &self.dfsph
    }

    /// [`Self::dfsph`], to step another way with the same pairs and walls.
    pub(crate) fn passes_mut(&mut self) -> &mut Dfsph {
        &mut self.dfsph
    }
}

/// The shortest DFSPH step per metre of particle spacing (s/m), [`Solver::min_step_s`].
pub const MIN_STEP_S_PER_M: f64 = 0.01;

impl Solver for DfsphSolver {
    fn refresh_density(&mut self, particles: &mut Particles, search: &NeighborSearch) {
        self.dfsph
            .compute_density_and_factor(particles, search, &self.maps);
    }

    /// [`MIN_STEP_S_PER_M`] × the spacing: the constant-density solve removes a density
    /// error ε within the step, so a step Δt moves particles at about ε s/Δt. At 0.1 %
    /// (its tolerance) and Δt = s × 0.01 s/m that is 0.1 m/s; a 1 ns step of the 4 mm
    /// `cup-to-cup` threw a particle at 3 km/s, 10 µs raised the fastest from 0.29 to
    /// 0.38 m/s, 30 µs left it as it was. Never more than its own longest step
    /// (`max_time_step_s`), so that a liquid set to step shorter is not skipped.
    fn min_step_s(&self) -> f64 {
        let p = &self.dfsph.params;
        (MIN_STEP_S_PER_M * p.particle_spacing_m as f64).min(p.max_time_step_s as f64)
    }

    /// Densities and factors for the current positions, the divergence-free solve
    /// (with the last step's length: its tolerance is per step), the CFL step
    /// (shortened to land on the interval's end), the rest of the step
    /// ([`Dfsph::advance`]) and the guard against the solids where they are at its end.
    fn step(&mut self, ctx: StepContext<'_>) -> StepOutcome {
        let StepContext {
            particles,
            search,
            solids,
            next_states,
            time_s,
            fixed_dt_s,
            solid_speed_m_s,
            remaining_s,
            ..
        } = ctx;
        let d = &mut self.dfsph;
        d.compute_density_and_factor(particles, search, &self.maps);
        let previous_dt = match (d.last_dt_s, fixed_dt_s) {
            (Some(dt), _) | (None, Some(dt)) => dt,
            (None, None) => d.cfl_time_step(particles, solid_speed_m_s) as f64,
        };
        let (divergence_iterations, divergence_error_per_s) =
            d.divergence_solve(particles, previous_dt);
        let stable =
            fixed_dt_s.unwrap_or_else(|| d.cfl_time_step(particles, solid_speed_m_s) as f64);
        let (dt_s, last) = land_on(stable, remaining_s);
        d.last_dt_s = Some(dt_s);
        let guard = Guard::at(solids, next_states, time_s + dt_s);
        let (density_iterations, density_error, guard_corrections) =
            d.advance(particles, dt_s as Real, |x_prev, x, v| {
                guard.apply(x_prev, x, v)
            });
        StepOutcome {
            dt_s,
            last,
            guard_corrections,
            solve: Some(SolveReport {
                divergence_iterations,
                density_iterations,
                iteration_limit: d.params.max_iterations,
                density_error,
                divergence_error_per_s,
            }),
        }
    }

    fn stability_limits(&self) -> Vec<StabilityLimit> {
        self.dfsph.stability_limits()
    }

    fn set_solid_states(&mut self, states: &[SolidState]) {
        self.maps.set_states(states);
    }

    fn permute(&mut self, order: &[u32], scratch: &mut Vec<Real>) {
        self.dfsph.permute(order, scratch);
    }

    fn carried_state(&self) -> CarriedState<'_> {
        let [a, b] = self.dfsph.warm_starts();
        ([a.as_slice(), b.as_slice()], self.dfsph.last_dt_s)
    }

    fn restore_carried_state(&mut self, arrays: [Vec<Real>; 2], last_dt_s: Option<f64>) {
        let [a, b] = arrays;
        (self.dfsph.kappa_density, self.dfsph.kappa_divergence) = (a, b);
        self.dfsph.last_dt_s = last_dt_s;
    }

    fn density_maps(&self) -> Option<&DensityMaps> {
        Some(&self.maps)
    }
}

#[cfg(test)]
mod permute_tests {
    use super::*;

    /// Regression: a reorder on a step that emitted particles (more particles than warm
    /// starts) must move every warm start with its particle, the new ones starting at 0.
    #[test]
    fn warm_starts_follow_their_particles_after_an_emission() {
        let mut d = Dfsph::new(crate::preset::DfsphParams::water());
        d.kappa_density = vec![10.0, 11.0, 12.0];
        d.kappa_divergence = vec![20.0, 21.0, 22.0];
        // Five particles now (two emitted), put in the order 4, 2, 0, 3, 1.
        let order = [4u32, 2, 0, 3, 1];
        d.permute(&order, &mut Vec::new());
        assert_eq!(d.kappa_density, vec![0.0, 12.0, 10.0, 0.0, 11.0]);
        assert_eq!(d.kappa_divergence, vec![0.0, 22.0, 20.0, 0.0, 21.0]);
    }
}

#[cfg(test)]
mod pair_storage_tests {
    use super::pairs::PairItem;
    use super::*;
    use crate::neighbors::NeighborMethod;
    use crate::preset::PairStorage;

    /// `pair_storage` decides the form the density pass keeps (so the scene-level test
    /// that both forms give the same bytes compares two forms, not one twice), and the
    /// indices kept are the stored pairs' neighbours.
    #[test]
    fn the_density_pass_keeps_the_pairs_in_the_form_asked_for() {
        let params = DfsphParams::water();
        let s = params.particle_spacing_m;
        let mut particles = Particles::new(params.particle_mass_kg());
        for k in 0..6 * 6 * 6 {
            let (x, y, z) = ((k % 6) as Real, ((k / 6) % 6) as Real, (k / 36) as Real);
            let jitter = 0.05 * s * ((k * 7 % 11) as Real / 11.0);
            let at = Vec3::new(x * s + jitter, y * s, z * s - jitter);
            particles.push(at, Vec3::ZERO, params.rest_density_kg_m3);
        }
        let kernel = CubicSpline::new(params.support_radius_m());
        let mut search = NeighborSearch::new(NeighborMethod::Exact, kernel.h);
        assert!(search.update(&particles.position));
        let maps = DensityMaps::new(&[], &[], &kernel, s, Vec3::new(0.0, 0.0, -9.81));
        let mut neighbours = Vec::new();
        for storage in [PairStorage::Gradients, PairStorage::Indices] {
            let mut d = Dfsph::new(DfsphParams {
                pair_storage: storage,
                ..params
            });
            d.compute_density_and_factor(&mut particles, &search, &maps);
            let js: Vec<Vec<usize>> = match &d.pairs {
                PairStore::Gradients(b) if storage == PairStorage::Gradients => (0..particles
                    .len())
                    .map(|i| b[i / BLOCK].of(i % BLOCK).iter().map(|p| p.j()).collect())
                    .collect(),
                PairStore::Indices(b) if storage == PairStorage::Indices => (0..particles.len())
                    .map(|i| b[i / BLOCK].of(i % BLOCK).iter().map(|p| p.j()).collect())
                    .collect(),
                PairStore::Gradients(_) => panic!("{storage:?} asked, gradients kept"),
                PairStore::Indices(_) => panic!("{storage:?} asked, indices kept"),
            };
            assert!(js.iter().any(|j| j.len() > 20));
            neighbours.push(js);
        }
        assert_eq!(neighbours[0], neighbours[1]);
    }
}
