//! The paper's glass (Fig. 2): a cylinder with a hemispherical ("arched") bottom.
//! Local frame: origin on the axis at the lowest inner point, z up.

use super::{SurfaceSample, intervals};
use crate::math::{Real, Vec3};
use std::f32::consts::{FRAC_PI_2, TAU};

/// Signed distance to a half-infinite capsule: the hemisphere of radius `r` centred at
/// `(0, 0, r)` below, the cylinder of radius `r` above. Exact.
pub(super) fn cavity_sdf(r: Real, l: Vec3) -> Real {
    if l.z >= r {
        (l.x * l.x + l.y * l.y).sqrt() - r
    } else {
        (l - Vec3::new(0.0, 0.0, r)).length() - r
    }
}

pub(super) fn cavity_normal(r: Real, l: Vec3) -> Vec3 {
    let n = if l.z >= r {
        Vec3::new(l.x, l.y, 0.0)
    } else {
        l - Vec3::new(0.0, 0.0, r)
    };
    n.try_normalize().unwrap_or(-Vec3::Z)
}

/// Volume (m³) of the glass below depth `d` above its lowest inner point.
pub(super) fn volume_below(r: f64, d: f64) -> f64 {
    use std::f64::consts::PI;
    if d <= r {
        PI * d * d * (3.0 * r - d) / 3.0
    } else {
        2.0 / 3.0 * PI * r * r * r + PI * r * r * (d - r)
    }
}

/// Rings on the lower hemisphere of radius `r` (centre `(0,0,r)`), pole to equator.
pub(super) fn hemisphere_samples(r: Real, spacing: Real, out: &mut Vec<SurfaceSample>) {
    let n_theta = intervals(FRAC_PI_2 * r, spacing);
    for k in 0..=n_theta {
        let theta = FRAC_PI_2 * k as Real / n_theta as Real;
        let ring = r * theta.sin();
        let n_phi = if k == 0 {
            1
        } else {
            ((TAU * ring / spacing).round() as usize).max(3)
        };
        let phase = if k % 2 == 1 { 0.5 } else { 0.0 };
        for j in 0..n_phi {
            let phi = TAU * (j as Real + phase) / n_phi as Real;
            let outward = Vec3::new(
                theta.sin() * phi.cos(),
                theta.sin() * phi.sin(),
                -theta.cos(),
            );
            out.push(SurfaceSample {
                point: Vec3::new(0.0, 0.0, r) + r * outward,
                outward,
            });
        }
    }
}

/// Rings on the cylinder of radius `r` for `r < z ≤ top`.
fn cylinder_samples(r: Real, top: Real, spacing: Real, out: &mut Vec<SurfaceSample>) {
    if top <= r {
        return;
    }
    let n_z = intervals(top - r, spacing);
    let n_phi = ((TAU * r / spacing).round() as usize).max(3);
    for k in 1..=n_z {
        let z = r + (top - r) * k as Real / n_z as Real;
        let phase = if k % 2 == 1 { 0.5 } else { 0.0 };
        for j in 0..n_phi {
            let phi = TAU * (j as Real + phase) / n_phi as Real;
            let outward = Vec3::new(phi.cos(), phi.sin(), 0.0);
            out.push(SurfaceSample {
                point: Vec3::new(r * outward.x, r * outward.y, z),
                outward,
            });
        }
    }
}

pub(super) fn surface_samples(r: Real, height: Real, spacing: Real) -> Vec<SurfaceSample> {
    let mut out = Vec::new();
    hemisphere_samples(r, spacing, &mut out);
    cylinder_samples(r, height, spacing, &mut out);
    out
}
