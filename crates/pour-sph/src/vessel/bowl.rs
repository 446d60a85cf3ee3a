//! The paper's bowl (Fig. 3): a hemisphere whose rim is at the sphere's centre. Its
//! cavity is the glass's with the rim at the equator, so it shares the glass's geometry.

use super::SurfaceSample;
use crate::math::Real;

pub(super) fn surface_samples(r: Real, spacing: Real) -> Vec<SurfaceSample> {
    let mut out = Vec::new();
    super::glass::hemisphere_samples(r, spacing, &mut out);
    out
}
