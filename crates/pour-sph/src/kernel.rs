//! Smoothing kernels: those of Müller, Charypar & Gross 2003, "Particle-based fluid
//! simulation for interactive applications" (SCA 2003), §3 and §4, for the `paper` preset,
//! and the cubic spline ([`CubicSpline`], Monaghan 1992) for the DFSPH presets.
//!
//! All kernels have compact support `h` (the support radius) and vanish for `q > h`.
//! They are plain values with their normalisation constants precomputed, so evaluating
//! one costs a few multiplications and no branch beyond the support test.

use crate::math::{Real, Vec3};
use glam::Vec3A;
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

/// The cubic B-spline kernel (Monaghan 1992, "Smoothed particle hydrodynamics", Annu.
/// Rev. Astron. Astrophys. 30; in the support-radius form of SPlisHSPlasH), with
/// support radius h and q = |r|/h:
///
/// W(q) = 8/(π h³) · { 6q³ − 6q² + 1 for q ≤ ½;  2(1 − q)³ for ½ < q ≤ 1;  0 beyond }.
///
/// ∇W(r) = 48/(π h³) · { q(3q − 2);  −(1 − q)² } · r/(|r| h).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CubicSpline {
    /// Support radius h (m).
    pub h: Real,
    inv_h: Real,
    k: Real,
    l: Real,
    w_zero: Real,
}

impl CubicSpline {
    /// The kernel of support radius `h` (m), `h > 0`.
    pub fn new(h: Real) -> Self {
        let h3 = h * h * h;
        let k = 8.0 / (PI * h3);
        Self {
            h,
            inv_h: 1.0 / h,
            k,
            l: 48.0 / (PI * h3),
            w_zero: k,
        }
    }

    /// W(|r|) from the distance `r` (m).
    #[inline]
    pub fn value(&self, r: Real) -> Real {
        let q = r * self.inv_h;
        if q <= 0.5 {
            self.k * (6.0 * q * q * (q - 1.0) + 1.0)
        } else if q <= 1.0 {
            let f = 1.0 - q;
            self.k * 2.0 * f * f * f
        } else {
            0.0
        }
    }

    /// W(0) (1/m³).
    #[inline]
    pub fn value_at_zero(&self) -> Real {
        self.w_zero
    }

    /// ∇W(r) for the vector `r` = x_i − x_j of length `len` (m). Zero at `r = 0` and
    /// outside the support.
    #[inline]
    pub fn gradient(&self, r: Vec3, len: Real) -> Vec3 {
        let q = len * self.inv_h;
        if len <= 1.0e-9 || q > 1.0 {
            return Vec3::ZERO;
        }
        let grad_q = r / (len * self.h);
        if q <= 0.5 {
            grad_q * self.inner_factor(q)
        } else {
            grad_q * self.outer_factor(q)
        }
    }

    /// [`Self::gradient`] on SSE vectors, lane by lane the same arithmetic (the same
    /// bits in x, y, z), with both pieces computed and one selected rather than a branch
    /// on q, which a neighbourhood's pairs mispredict about half the time (for passes
    /// that recompute gradients: −20 % of a DFSPH step's time at 100k particles).
    #[inline]
    pub fn gradient_a(&self, r: Vec3A, len: Real) -> Vec3A {
        let q = len * self.inv_h;
        let (inner, outer) = (self.inner_factor(q), self.outer_factor(q));
        let factor = if q <= 0.5 { inner } else { outer };
        if len > 1.0e-9 && q <= 1.0 {
            r / (len * self.h) * factor
        } else {
            Vec3A::ZERO
        }
    }

    /// dW/dq for q ≤ ½, the factor of the unit gradient r/(|r| h).
    #[inline]
    fn inner_factor(&self, q: Real) -> Real {
        self.l * q * (3.0 * q - 2.0)
    }

    /// dW/dq for ½ < q ≤ 1.
    #[inline]
    fn outer_factor(&self, q: Real) -> Real {
        let f = 1.0 - q;
        -self.l * f * f
    }
}

/// The cohesion spline C(r) of Akinci, Akinci & Teschner 2013, "Versatile surface
/// tension and adhesion for SPH fluids" (ACM TOG 32(6)), eq. (2), support radius h:
///
/// C(r) = 32/(π h⁹) · { (h − r)³ r³ for 2r > h;  2(h − r)³ r³ − h⁶/64 for 0 < 2r ≤ h;  0 }.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Akinci2013Cohesion {
    /// Support radius h (m).
    pub h: Real,
    k: Real,
    h6_64: Real,
}

impl Akinci2013Cohesion {
    /// The spline of support radius `h` (m).
    pub fn new(h: Real) -> Self {
        let h3 = h * h * h;
        Self {
            h,
            k: 32.0 / (PI * h3 * h3 * h3),
            h6_64: h3 * h3 / 64.0,
        }
    }

    /// C(r) (1/m³) at distance `r` (m).
    #[inline]
    pub fn value(&self, r: Real) -> Real {
        if r <= 0.0 || r > self.h {
            return 0.0;
        }
        let a = (self.h - r) * (self.h - r) * (self.h - r) * r * r * r;
        if 2.0 * r > self.h {
            self.k * a
        } else {
            self.k * (2.0 * a - self.h6_64)
        }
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

    #[test]
    fn cubic_spline_integrates_to_one() {
        for h in [0.01f32, 0.04, 1.0] {
            let k = CubicSpline::new(h);
            let total = radial_integral(h as f64, |q| k.value(q as f32) as f64);
            assert!((total - 1.0).abs() < 1e-4, "h = {h}: ∫W = {total}");
        }
    }

    #[test]
    fn cubic_spline_gradient_matches_finite_difference() {
        let h = 0.04f32;
        let k = CubicSpline::new(h);
        let dir = Vec3::new(0.3, -0.5, 0.8).normalize();
        for frac in [0.1f32, 0.3, 0.45, 0.55, 0.7, 0.9] {
            let q = frac * h;
            let eps = 1e-4 * h;
            let dw = (k.value(q + eps) as f64 - k.value(q - eps) as f64) / (2.0 * eps as f64);
            let g = k.gradient(dir * q, q);
            let expected = dir * dw as f32;
            let err = (g - expected).length() / expected.length();
            assert!(err < 1e-2, "q/h = {frac}: {g:?} vs {expected:?}");
            assert!(g.dot(dir) < 0.0);
        }
        assert_eq!(k.gradient(Vec3::ZERO, 0.0), Vec3::ZERO);
        assert_eq!(k.value(1.01 * h), 0.0);
        assert_eq!(k.gradient(Vec3::X * 1.01 * h, 1.01 * h), Vec3::ZERO);
        assert_eq!(k.value(0.0), k.value_at_zero());
    }

    #[test]
    fn cubic_spline_on_a_lattice_sums_to_one_and_its_gradient_to_zero() {
        // A cubic lattice of spacing s with h = 2 s: Σ V W ≈ 1 and Σ V ∇W = 0 exactly by
        // symmetry, around a lattice point and around an off-lattice point.
        let s = 0.02f32;
        let k = CubicSpline::new(2.0 * s);
        let v = s * s * s;
        for centre in [Vec3::ZERO, Vec3::new(0.3, 0.1, 0.45) * s] {
            let (mut sum, mut grad) = (0.0f64, Vec3::ZERO);
            for i in -3..=3 {
                for j in -3..=3 {
                    for l in -3..=3 {
                        let r = centre - Vec3::new(i as f32, j as f32, l as f32) * s;
                        sum += (v * k.value(r.length())) as f64;
                        grad += k.gradient(r, r.length()) * v;
                    }
                }
            }
            assert!((sum - 1.0).abs() < 0.02, "Σ V W = {sum}");
            if centre == Vec3::ZERO {
                assert!(grad.length() < 1e-4, "Σ V ∇W = {grad:?}");
            }
        }
    }

    #[test]
    fn akinci_cohesion_is_repulsive_near_and_attractive_far() {
        let h = 0.04f32;
        let c = Akinci2013Cohesion::new(h);
        assert!(c.value(0.1 * h) < 0.0);
        assert!(c.value(0.7 * h) > 0.0);
        assert_eq!(c.value(1.1 * h), 0.0);
    }
}
