//! Pressure and force solvers, one file per method and paper.

pub mod akinci2013_surface_tension;
pub mod dfsph_bender2015;
pub mod morris1997_viscosity;
pub mod muller2003;
pub mod tait_becker2007;

pub use akinci2013_surface_tension::Akinci2013SurfaceTension;
pub use dfsph_bender2015::{Dfsph, DfsphStepReport};
pub use morris1997_viscosity::Morris1997Viscosity;
pub use muller2003::Muller2003;
pub use tait_becker2007::TaitEos;

/// A step of about `dt` (s), shortened so that `remaining` (s) is met in whole equal
/// steps; and whether it is the last one (so frames fall on exact times).
pub(crate) fn land_on(dt: f64, remaining: f64) -> (f64, bool) {
    if !remaining.is_finite() || remaining > 1.0e6 * dt {
        return (dt, false);
    }
    let steps = (remaining / dt).ceil().max(1.0);
    (remaining / steps, steps <= 1.0)
}
