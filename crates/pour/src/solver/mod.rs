//! Pressure and force solvers, one file per method and paper.

pub mod akinci2013_surface_tension;
pub mod dfsph_bender2015;
pub mod morris1997_viscosity;
pub mod muller2003;

pub use akinci2013_surface_tension::Akinci2013SurfaceTension;
pub use dfsph_bender2015::{Dfsph, DfsphStepReport};
pub use morris1997_viscosity::Morris1997Viscosity;
pub use muller2003::Muller2003;
