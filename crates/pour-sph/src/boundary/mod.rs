//! Liquid–solid boundaries, for solids of any shape that move. The `paper` preset uses
//! the penalty response of fixed particles lining the solids ([`penalty`]); the DFSPH
//! presets use density maps in each solid's frame ([`koschier2017`]), which take part in
//! the density and the pressure; [`akinci2012`] boundary particles are the alternative
//! we measured them against. A boundary method for the pressure solvers implements
//! [`FluidBoundary`]. Every preset keeps the geometric guard [`confine`] as a safety net,
//! which no particle gets past (its corrections are counted in the run's figures).

pub mod akinci2012;
pub mod penalty;

pub use akinci2012::AkinciBoundary;
pub use penalty::{Domain, FixedParticles, Guard, PenaltyBoundary, confine};

pub mod koschier2017;

#[cfg(test)]
mod bound_tests;

use crate::math::{Real, Vec3};

/// What a liquid particle's density and pressure see of the walls at its position: the
/// walls' share of its normalised density ρ̂ = ρ/ρ0, the gradient of that share, and
/// the share's rate from the walls' own motion, v_B·∇ρ̂_B.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BoundarySample {
    /// ρ̂_B (dimensionless).
    pub density_hat: Real,
    /// ∇ρ̂_B with respect to the particle's position (1/m).
    pub gradient: Vec3,
    /// v_B·∇ρ̂_B (1/s), zero for walls at rest.
    pub flux_per_s: Real,
    /// ∫ γ (κ_b(y) − κ_i) ∇W(x − y) dy for the hydrostatic rise of the walls' pressure
    /// κ_b(y) = κ_i + g·(y − x) (m/s²; zero where a method has none): see
    /// [`koschier2017`].
    pub pressure_rise: Vec3,
}

/// A boundary method as the pressure solvers see it (one per scene, generic in the
/// solvers' loops, so it is not a virtual call per particle).
pub trait FluidBoundary: Sync {
    /// The walls at world point `x`.
    fn sample(&self, x: Vec3) -> BoundarySample;

    /// ρ̂_B of a particle at rest against a flat wall (half a spacing from it): the
    /// solvers keep every particle's ρ̂_B at or below it, so that a lone particle (with
    /// too few neighbours to be compressed) is kept off the wall too. Infinite: off.
    fn rest_contact_share(&self) -> Real {
        Real::INFINITY
    }
}

impl FluidBoundary for AkinciBoundary {
    #[inline]
    fn sample(&self, x: Vec3) -> BoundarySample {
        let (mut density_hat, mut gradient) = (0.0, Vec3::ZERO);
        let k = self.kernel();
        self.for_each_neighbor(x, |vb, r, q2| {
            let len = q2.sqrt();
            density_hat += vb * k.value(len);
            gradient += k.gradient(r, len) * vb;
        });
        BoundarySample {
            density_hat,
            gradient,
            ..BoundarySample::default()
        }
    }
}
