//! Pressure and force solvers, one file per method and paper.

pub mod muller2003;

pub use muller2003::Muller2003;
