//! How far floor points are from the nearest solid, for the floor's contact darkening:
//! from a coarse field computed once per frame where the distance is large (the
//! darkening changes slowly there), searched exactly per point close to the solids.
//! A search per point everywhere took a third of a frame's time.

use crate::solid_accel::SolidAccel;
use glam::Vec3;
use rayon::prelude::*;

/// Farthest a solid darkens the floor (m).
pub(crate) const RANGE_M: f32 = 0.5;
/// Closer to a solid than this (m), distances are searched exactly.
const NEAR_M: f32 = 0.06;
/// Spacing of the field's nodes (m), unless that would make more than `MAX_NODES`
/// along a side.
const CELL_M: f32 = 0.02;
const MAX_NODES: usize = 200;
/// Relative error allowed in the field's distances, for a faster search.
const FIELD_TOLERANCE: f32 = 0.1;
/// Height above the floor at which distances are measured (m), so that a solid
/// standing on the floor touches it at distance 0 rather than just under it.
const LIFT_M: f32 = 0.002;

/// The floor's distances to the solids of one frame.
pub(crate) struct Contact {
    z: f32,
    x0: f32,
    y0: f32,
    cell: f32,
    nx: usize,
    ny: usize,
    /// Distance at node `(i, j)`, row by row, at most `1 + FIELD_TOLERANCE` times
    /// the true one.
    values: Vec<f32>,
}

impl Contact {
    /// The field over the floor at height `floor_z` within [`RANGE_M`] of the solids
    /// that come that close to it; `None` if none do or there is no floor.
    pub(crate) fn new(solids: &SolidAccel, floor_z: f32) -> Option<Contact> {
        if !floor_z.is_finite() {
            return None;
        }
        let z = floor_z + LIFT_M;
        let (mut lo, mut hi) = (Vec3::INFINITY, Vec3::NEG_INFINITY);
        for (a, b) in solids.solid_bounds().iter().flatten() {
            if a.z < z + RANGE_M {
                lo = lo.min(*a);
                hi = hi.max(*b);
            }
        }
        if lo.x > hi.x {
            return None;
        }
        let (x0, y0) = (lo.x - RANGE_M, lo.y - RANGE_M);
        let extent = (hi - lo) + Vec3::splat(2.0 * RANGE_M);
        let cell = CELL_M
            .max(extent.x / (MAX_NODES - 1) as f32)
            .max(extent.y / (MAX_NODES - 1) as f32);
        let nx = (extent.x / cell).ceil() as usize + 1;
        let ny = (extent.y / cell).ceil() as usize + 1;
        let values = (0..ny)
            .into_par_iter()
            .flat_map_iter(|j| {
                (0..nx).map(move |i| {
                    let p = Vec3::new(x0 + i as f32 * cell, y0 + j as f32 * cell, z);
                    solids.distance(p, RANGE_M, FIELD_TOLERANCE)
                })
            })
            .collect();
        Some(Contact {
            z,
            x0,
            y0,
            cell,
            nx,
            ny,
            values,
        })
    }

    /// The distance from the floor at `(p.x, p.y)` to the nearest solid (m), at most
    /// [`RANGE_M`]: exact below `NEAR_M`, within `FIELD_TOLERANCE` and a few
    /// millimetres above it.
    pub(crate) fn gap(&self, solids: &SolidAccel, p: Vec3) -> f32 {
        let far = self.sample(p.x, p.y);
        // The distance is 1-Lipschitz, so the field's value bounds it from below; where
        // that bound clears `NEAR_M` the field is close enough.
        let bound = far / (1.0 + FIELD_TOLERANCE) - std::f32::consts::SQRT_2 * self.cell;
        if bound >= NEAR_M {
            return far;
        }
        let near = solids.distance(Vec3::new(p.x, p.y, self.z), NEAR_M, 0.0);
        if near < NEAR_M { near } else { far.max(NEAR_M) }
    }

    /// The field at `(x, y)`, interpolated bilinearly; [`RANGE_M`] outside it.
    fn sample(&self, x: f32, y: f32) -> f32 {
        let (u, v) = ((x - self.x0) / self.cell, (y - self.y0) / self.cell);
        if !(u >= 0.0 && v >= 0.0) {
            return RANGE_M;
        }
        let (i, j) = (u as usize, v as usize);
        if i + 1 >= self.nx || j + 1 >= self.ny {
            return RANGE_M;
        }
        let (fu, fv) = (u - i as f32, v - j as f32);
        let at = |i: usize, j: usize| self.values[j * self.nx + i];
        let bottom = at(i, j) + (at(i + 1, j) - at(i, j)) * fu;
        let top = at(i, j + 1) + (at(i + 1, j + 1) - at(i, j + 1)) * fu;
        (bottom + (top - bottom) * fv).min(RANGE_M)
    }
}
