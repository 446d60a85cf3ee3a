//! Liquid–solid boundaries. The `paper` preset uses the penalty response of fixed
//! particles lining the walls ([`penalty`]); the DFSPH presets use boundary particles on
//! the wall surfaces that take part in the density and pressure ([`akinci2012`]). Every
//! preset keeps the geometric guard [`PenaltyBoundary::confine`], which no particle gets
//! past.

pub mod akinci2012;
pub mod penalty;

pub use akinci2012::AkinciBoundary;
pub use penalty::{Domain, PenaltyBoundary};
