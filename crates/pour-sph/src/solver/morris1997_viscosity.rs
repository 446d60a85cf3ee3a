//! Viscosity of Morris, Fox & Zhu 1997, "Modeling low Reynolds number incompressible
//! flows using SPH" (J. Comput. Phys. 136), eq. (30), in the form of Monaghan 2005
//! ("Smoothed particle hydrodynamics", Rep. Prog. Phys. 68) for 3D:
//!
//!   a_i = 2(d + 2) ν Σ_j (m_j/ρ_j) (v_ij · x_ij)/(|x_ij|² + 0.01 h²) ∇W(x_ij),  d = 3,
//!
//! with v_ij = v_i − v_j and x_ij = x_i − x_j: an SPH Laplacian of the velocity that
//! conserves momentum, with the physical kinematic viscosity ν (m²/s). And XSPH of
//! Monaghan 1989 ("On the problem of penetration in particle methods", J. Comput. Phys.
//! 82): Δv_i = ε Σ_j (m_j/ρ_j)(v_j − v_i) W_ij, a numerical smoothing.

use crate::math::Real;
use glam::Vec3A;

/// The viscosity model for one liquid and one support radius.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Morris1997Viscosity {
    /// Kinematic viscosity ν (m²/s).
    pub kinematic_viscosity_m2_s: Real,
    eps_h2: Real,
}

impl Morris1997Viscosity {
    /// For kinematic viscosity `nu` (m²/s) and support radius `h` (m).
    pub fn new(nu: Real, h: Real) -> Self {
        Self {
            kinematic_viscosity_m2_s: nu,
            eps_h2: 0.01 * h * h,
        }
    }

    /// The acceleration of particle i from neighbour j: relative velocity v_i − v_j,
    /// `r` = x_i − x_j with squared length `q2`, volume m_j/ρ_j (m³) and ∇W_ij, as SSE
    /// vectors (their fourth lanes are not read into x, y, z).
    #[inline]
    pub fn pair_acceleration(
        &self,
        v_ij: Vec3A,
        r: Vec3A,
        q2: Real,
        volume_j: Real,
        grad: Vec3A,
    ) -> Vec3A {
        grad * (10.0 * self.kinematic_viscosity_m2_s * volume_j * v_ij.dot(r) / (q2 + self.eps_h2))
    }
}
