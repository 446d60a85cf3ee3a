//! The paper's trapezoid vessel (Fig. 5): an open-top inverted square frustum, wider at
//! the top. Local frame: origin at the centre of the inner bottom, z up.
//!
//! With b = bottom half-width, a = top half-width, H = depth and slope k = (a − b)/H, the
//! inner half-width at height z is w(z) = b + k z and the +x face is the plane
//! (x − b − k z)/√(1 + k²) = 0.

use super::{SurfaceSample, intervals, linspace};
use crate::math::{Real, Vec3};

fn slope(bottom: Real, top: Real, height: Real) -> Real {
    0.5 * (top - bottom) / height
}

/// The largest of the five face-plane distances.
pub(super) fn cavity_sdf(bottom: Real, top: Real, height: Real, l: Vec3) -> Real {
    let k = slope(bottom, top, height);
    let inv = 1.0 / (1.0 + k * k).sqrt();
    let w = 0.5 * bottom + k * l.z;
    let side = (l.x.abs() - w).max(l.y.abs() - w) * inv;
    side.max(-l.z)
}

/// The outward normal of the farthest face plane.
pub(super) fn cavity_normal(bottom: Real, top: Real, height: Real, l: Vec3) -> Vec3 {
    let k = slope(bottom, top, height);
    let inv = 1.0 / (1.0 + k * k).sqrt();
    let w = 0.5 * bottom + k * l.z;
    let (dx, dy) = ((l.x.abs() - w) * inv, (l.y.abs() - w) * inv);
    if -l.z >= dx && -l.z >= dy {
        -Vec3::Z
    } else if dx >= dy {
        Vec3::new(l.x.signum(), 0.0, -k) * inv
    } else {
        Vec3::new(0.0, l.y.signum(), -k) * inv
    }
}

/// Half-width of the outer wall at the rim: the face plane moved out by `t`.
pub(super) fn outer_half_extent(bottom: Real, top: Real, height: Real, t: Real) -> Real {
    let k = slope(bottom, top, height);
    0.5 * top.max(bottom) + t * (1.0 + k * k).sqrt()
}

/// Volume below depth `d`: ∫₀ᵈ (B + (A − B) z/H)² dz.
pub(super) fn volume_below(bottom: f64, top: f64, height: f64, d: f64) -> f64 {
    let width = |z: f64| bottom + (top - bottom) * z / height;
    if (top - bottom).abs() < 1e-12 {
        bottom * bottom * d
    } else {
        height / (3.0 * (top - bottom)) * (width(d).powi(3) - bottom.powi(3))
    }
}

/// A grid on the bottom, then rows up the four faces; the top row lies on the rim.
pub(super) fn surface_samples(
    bottom: Real,
    top: Real,
    height: Real,
    spacing: Real,
) -> Vec<SurfaceSample> {
    let k = slope(bottom, top, height);
    let inv = 1.0 / (1.0 + k * k).sqrt();
    let mut out = Vec::new();
    let b = 0.5 * bottom;
    let n = intervals(bottom, spacing);
    for x in linspace(-b, b, n + 1) {
        for y in linspace(-b, b, n + 1) {
            out.push(SurfaceSample {
                point: Vec3::new(x, y, 0.0),
                outward: -Vec3::Z,
            });
        }
    }
    let n_rows = intervals(height / inv, spacing);
    for row in 1..=n_rows {
        let z = height * row as Real / n_rows as Real;
        let w = b + k * z;
        let m = intervals(2.0 * w, spacing);
        let along: Vec<Real> = linspace(-w, w, m + 1).collect();
        for sign in [1.0, -1.0] {
            let nx = Vec3::new(sign, 0.0, -k) * inv;
            let ny = Vec3::new(0.0, sign, -k) * inv;
            for &u in &along {
                out.push(SurfaceSample {
                    point: Vec3::new(sign * w, u, z),
                    outward: nx,
                });
            }
            // The corners belong to the x faces already.
            for &u in &along[1..along.len() - 1] {
                out.push(SurfaceSample {
                    point: Vec3::new(u, sign * w, z),
                    outward: ny,
                });
            }
        }
    }
    out
}
