//! Smoothing kernels of Müller, Charypar & Gross 2003, "Particle-based fluid simulation
//! for interactive applications" (SCA 2003), §3 and §4.
//!
//! All kernels have compact support `h` (the support radius) and vanish for `q > h`.
//! They are plain values with their normalisation constants precomputed, so evaluating
//! one costs a few multiplications and no branch beyond the support test.

use crate::math::{Real, Vec3};
use std::f32::consts::PI;

/// The three kernels of Müller 2003 for one support radius.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Muller2003Kernels {
    /// Support radius h (m).
    pub h: Real,
    h2: Real,
    poly6: Real,
    poly6_grad: Real,
    spiky_grad: Real,
    visc_lap: Real,
}

impl Muller2003Kernels {
    /// Kernels of support radius `h` (m), `h > 0`.
    pub fn new(h: Real) -> Self {
        let h3 = h * h * h;
        let h6 = h3 * h3;
        let h9 = h6 * h3;
        Self {
            h,
            h2: h * h,
            poly6: 315.0 / (64.0 * PI * h9),
            poly6_grad: -945.0 / (32.0 * PI * h9),
            spiky_grad: -45.0 / (PI * h6),
            visc_lap: 45.0 / (PI * h6),
        }
    }

    /// W_poly6(q) = 315/(64 π h⁹) (h² − q²)³, from the squared distance `q2` (m²).
    /// Müller eq. (20); the paper's eq. (5).
    #[inline]
    pub fn poly6(&self, q2: Real) -> Real {
        let d = (self.h2 - q2).max(0.0);
        self.poly6 * d * d * d
    }

    /// ∇W_poly6(r) = −945/(32 π h⁹) (h² − q²)² r, for the colour-field normal.
    #[inline]
    pub fn poly6_gradient(&self, r: Vec3, q2: Real) -> Vec3 {
        let d = (self.h2 - q2).max(0.0);
        r * (self.poly6_grad * d * d)
    }

    /// ∇²W_poly6(q) = −945/(32 π h⁹) (h² − q²)(3h² − 7q²), for the colour-field curvature.
    #[inline]
    pub fn poly6_laplacian(&self, q2: Real) -> Real {
        if q2 >= self.h2 {
            return 0.0;
        }
        self.poly6_grad * (self.h2 - q2) * (3.0 * self.h2 - 7.0 * q2)
    }

    /// ∇W_spiky(r) = −45/(π h⁶) (h − q)² r/q, Müller eq. (21). The paper's eq. (6)
    /// prints −45(h − r)/(π h⁵), which is neither a vector nor the derivative; this is.
    /// Returns zero at `q = 0`, where the direction is undefined.
    #[inline]
    pub fn spiky_gradient(&self, r: Vec3, q: Real) -> Vec3 {
        if q <= 0.0 || q >= self.h {
            return Vec3::ZERO;
        }
        let d = self.h - q;
        r * (self.spiky_grad * d * d / q)
    }

    /// W_spiky(q) = 15/(π h⁶) (h − q)³, whose gradient [`Self::spiky_gradient`] is.
    #[inline]
    pub fn spiky(&self, q: Real) -> Real {
        let d = (self.h - q).max(0.0);
        15.0 / (PI * self.h.powi(6)) * d * d * d
    }

    /// ∇²W_viscosity(q) = 45/(π h⁶) (h − q), Müller eq. (22); the paper's eq. (7).
    #[inline]
    pub fn viscosity_laplacian(&self, q: Real) -> Real {
        self.visc_lap * (self.h - q).max(0.0)
    }

    /// W_viscosity(q) = 15/(2π h³) (−q³/2h³ + q²/h² + h/2q − 1), whose Laplacian
    /// [`Self::viscosity_laplacian`] is. Used only to check that Laplacian.
    pub fn viscosity(&self, q: Real) -> Real {
        if q <= 0.0 || q >= self.h {
            return 0.0;
        }
        let h = self.h;
        15.0 / (2.0 * PI * h * h * h)
            * (-q * q * q / (2.0 * h * h * h) + q * q / (h * h) + h / (2.0 * q) - 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ∫ f(|x|) dV over the ball of radius h, by the midpoint rule in q (f64).
    fn radial_integral(h: f64, f: impl Fn(f64) -> f64) -> f64 {
        let n = 20_000;
        let dq = h / n as f64;
        (0..n)
            .map(|i| {
                let q = (i as f64 + 0.5) * dq;
                4.0 * std::f64::consts::PI * q * q * f(q) * dq
            })
            .sum()
    }

    #[test]
    fn poly6_integrates_to_one() {
        for h in [0.0457f32, 0.1, 1.0] {
            let k = Muller2003Kernels::new(h);
            let total = radial_integral(h as f64, |q| k.poly6((q * q) as f32) as f64);
            assert!((total - 1.0).abs() < 1e-4, "h = {h}: ∫W = {total}");
        }
    }

    #[test]
    fn spiky_and_viscosity_integrate_to_one() {
        let h = 0.0457f32;
        let k = Muller2003Kernels::new(h);
        let spiky = radial_integral(h as f64, |q| k.spiky(q as f32) as f64);
        assert!((spiky - 1.0).abs() < 1e-3, "∫W_spiky = {spiky}");
        let visc = radial_integral(h as f64, |q| k.viscosity(q as f32) as f64);
        assert!((visc - 1.0).abs() < 2e-3, "∫W_visc = {visc}");
    }

    #[test]
    fn spiky_gradient_matches_finite_difference() {
        let h = 0.0457f32;
        let k = Muller2003Kernels::new(h);
        let dir = Vec3::new(0.3, -0.5, 0.8).normalize();
        for frac in [0.1f32, 0.3, 0.5, 0.7, 0.9] {
            let q = frac * h;
            let eps = 1e-4 * h;
            let dw = (k.spiky(q + eps) as f64 - k.spiky(q - eps) as f64) / (2.0 * eps as f64);
            let g = k.spiky_gradient(dir * q, q);
            let expected = dir * dw as f32;
            let err = (g - expected).length() / expected.length();
            assert!(err < 1e-2, "q/h = {frac}: {g:?} vs {expected:?}");
            // The gradient points towards the centre (W decreases outwards).
            assert!(g.dot(dir) < 0.0);
        }
    }

    #[test]
    fn poly6_gradient_matches_finite_difference() {
        let h = 0.1f32;
        let k = Muller2003Kernels::new(h);
        let r = Vec3::new(0.02, -0.03, 0.04);
        let eps = 1e-5;
        for axis in 0..3 {
            let mut e = Vec3::ZERO;
            e[axis] = eps;
            let fd = (k.poly6((r + e).length_squared()) - k.poly6((r - e).length_squared()))
                / (2.0 * eps);
            let g = k.poly6_gradient(r, r.length_squared())[axis];
            assert!(
                (fd - g).abs() < 1e-2 * g.abs().max(1.0),
                "axis {axis}: {fd} vs {g}"
            );
        }
    }

    #[test]
    fn viscosity_laplacian_positive_inside_support_and_matches_its_kernel() {
        let h = 0.0457f32;
        let k = Muller2003Kernels::new(h);
        for i in 0..100 {
            let q = (i as f32 + 0.5) / 100.0 * h;
            assert!(k.viscosity_laplacian(q) > 0.0);
        }
        assert_eq!(k.viscosity_laplacian(h), 0.0);
        assert_eq!(k.viscosity_laplacian(2.0 * h), 0.0);
        // ∇²W = W'' + 2W'/q, by finite differences in f64 of the f32 kernel.
        let w = |q: f64| k.viscosity(q as f32) as f64;
        for frac in [0.3f64, 0.5, 0.7] {
            let q = frac * h as f64;
            let e = 1e-3 * h as f64;
            let lap =
                (w(q + e) - 2.0 * w(q) + w(q - e)) / (e * e) + (w(q + e) - w(q - e)) / (e * q);
            let exact = k.viscosity_laplacian(q as f32) as f64;
            assert!(
                (lap - exact).abs() / exact < 0.05,
                "q/h = {frac}: {lap} vs {exact}"
            );
        }
    }

    #[test]
    fn kernels_vanish_outside_support() {
        let k = Muller2003Kernels::new(0.05);
        assert_eq!(k.poly6(0.05 * 0.05 * 1.01), 0.0);
        assert_eq!(k.spiky_gradient(Vec3::X * 0.06, 0.06), Vec3::ZERO);
        assert_eq!(k.poly6_laplacian(0.0026), 0.0);
    }
}
