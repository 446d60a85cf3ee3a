//! Surface tension of Akinci, Akinci & Teschner 2013, "Versatile surface tension and
//! adhesion for SPH fluids" (ACM TOG 32(6)): a cohesion force between neighbours and a
//! curvature force that minimises the surface, both scaled by K_ij = 2ρ0/(ρ_i + ρ_j),
//! which strengthens them where a particle lacks neighbours (at the surface):
//!
//! - normals (eq. 6): n_i = h Σ_j (m_j/ρ_j) ∇W(x_i − x_j)
//! - cohesion (eq. 1): F_i ← −γ m_i m_j C(|x_ij|) x_ij/|x_ij|
//! - curvature (eq. 7): F_i ← −γ m_i (n_i − n_j)
//! - a_i = Σ_j K_ij (cohesion + curvature)/m_i (eq. 8)
//!
//! Akinci's γ is a tuning coefficient without a stated unit. We make both terms
//! dimensionless, m_j C → (m_j/ρ0) C and n as above, so that γ is an acceleration, and set
//! γ = σ/(ρ0 h²) from the surface tension σ (N/m): the capillary acceleration at the
//! scale of the kernel. This mapping is our approximation, not calibrated against a
//! capillary experiment; at the particle sizes of the built-in scenes (Bond numbers
//! ρ0 g h²/σ ≈ 200) surface tension is a small effect either way.

use crate::kernel::Akinci2013Cohesion;
use crate::math::Real;
use glam::Vec3A;

/// The surface-tension model for one liquid and one support radius.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Akinci2013SurfaceTension {
    /// γ = σ/(ρ0 h²) (m/s²).
    pub gamma_m_s2: Real,
    /// Support radius h (m).
    pub h: Real,
    rest_density: Real,
    cohesion: Akinci2013Cohesion,
}

impl Akinci2013SurfaceTension {
    /// For surface tension `sigma_n_m` (N/m), rest density `rho0` (kg/m³) and support
    /// radius `h` (m).
    pub fn new(sigma_n_m: Real, rho0: Real, h: Real) -> Self {
        Self {
            gamma_m_s2: sigma_n_m / (rho0 * h * h),
            h,
            rest_density: rho0,
            cohesion: Akinci2013Cohesion::new(h),
        }
    }

    /// Whether the model does anything (σ > 0).
    pub fn active(&self) -> bool {
        self.gamma_m_s2 > 0.0
    }

    /// The acceleration of particle i from neighbour j ≠ i: `r` = x_i − x_j of length
    /// `len`, `mass_j` (kg), densities (kg/m³), normals of eq. 6; vectors as SSE vectors
    /// (their fourth lanes are not read into x, y, z).
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub fn pair_acceleration(
        &self,
        r: Vec3A,
        len: Real,
        mass_j: Real,
        rho_i: Real,
        rho_j: Real,
        n_i: Vec3A,
        n_j: Vec3A,
    ) -> Vec3A {
        if len <= 1.0e-9 {
            return Vec3A::ZERO;
        }
        let k_ij = 2.0 * self.rest_density / (rho_i + rho_j);
        let cohesion = r * (mass_j / self.rest_density * self.cohesion.value(len) / len);
        let curvature = n_i - n_j;
        -(cohesion + curvature) * (self.gamma_m_s2 * k_ij)
    }
}
