//! Liquid–solid boundaries. The `paper` preset uses the penalty response of fixed
//! particles lining the walls ([`penalty`]), and every preset keeps the geometric guard
//! [`PenaltyBoundary::confine`], which no particle gets past.

pub mod penalty;

pub use penalty::{Domain, PenaltyBoundary};
