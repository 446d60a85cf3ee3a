//! The paper's cube (Fig. 4): an open-top box. Local frame: origin at the centre of the
//! inner bottom, z up.

use super::SurfaceSample;
use crate::math::{Real, Vec3};

/// The largest of the face-plane distances of the box `|x|, |y| ≤ w/2, z ≥ 0`.
pub(super) fn cavity_sdf(width: Real, l: Vec3) -> Real {
    let a = 0.5 * width;
    (l.x.abs() - a).max(l.y.abs() - a).max(-l.z)
}

/// The outward normal of the face whose plane is farthest (the paper's "which wall is
/// hit" decision for the box, §3.3).
pub(super) fn cavity_normal(width: Real, l: Vec3) -> Vec3 {
    let a = 0.5 * width;
    let (dx, dy, dz) = (l.x.abs() - a, l.y.abs() - a, -l.z);
    if dz >= dx && dz >= dy {
        -Vec3::Z
    } else if dx >= dy {
        Vec3::X * l.x.signum()
    } else {
        Vec3::Y * l.y.signum()
    }
}

pub(super) fn surface_samples(width: Real, height: Real, spacing: Real) -> Vec<SurfaceSample> {
    super::trapezoid::surface_samples(width, width, height, spacing)
}
