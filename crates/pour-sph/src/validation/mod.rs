//! Validation against experiments and analytic results, as plain data: each case sets
//! up a run, runs it and measures it, and returns a report that serialises to JSON.
//!
//! - [`dam_break`]: the collapse of a water column against Martin & Moyce 1952;
//! - [`hydrostatic`]: a tank at rest: pressure against depth, density error, settling;
//! - [`fill`]: a known volume in each vessel: resting fill height against the geometry;
//! - [`tilt`]: a cup of water tilted and held: the volume it keeps against the geometry.
//!
//! [`tank`] is the box tank the first two use.

pub mod dam_break;
pub mod fill;
pub mod hydrostatic;
pub mod tank;
pub mod tilt;

use serde::{Deserialize, Serialize};

/// A reference value, the simulated one at the same abscissa, and their difference.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PointError {
    /// The abscissa (e.g. T or τ).
    pub x: f64,
    /// The reference (experimental or analytic) value.
    pub reference: f64,
    /// The simulated value, linearly interpolated at `x`.
    pub simulated: f64,
    /// (simulated − reference) / reference.
    pub relative_error: f64,
}

/// The simulated series `sim` (sorted by x) at each reference point that lies inside
/// its range, with relative errors.
pub fn compare(reference: &[(f64, f64)], sim: &[(f64, f64)]) -> Vec<PointError> {
    let mut out = Vec::new();
    for &(x, r) in reference {
        if let Some(y) = interpolate(sim, x) {
            out.push(PointError {
                x,
                reference: r,
                simulated: y,
                relative_error: if r != 0.0 { (y - r) / r } else { y - r },
            });
        }
    }
    out
}

/// Linear interpolation of the sorted series `sim` at `x`; `None` outside its range.
pub fn interpolate(sim: &[(f64, f64)], x: f64) -> Option<f64> {
    let k = sim.windows(2).position(|w| w[0].0 <= x && x <= w[1].0)?;
    let (a, b) = (sim[k], sim[k + 1]);
    if b.0 == a.0 {
        return Some(a.1);
    }
    Some(a.1 + (b.1 - a.1) * (x - a.0) / (b.0 - a.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolation_and_errors() {
        let sim = [(0.0, 0.0), (1.0, 2.0), (2.0, 2.0)];
        assert_eq!(interpolate(&sim, 0.5), Some(1.0));
        assert_eq!(interpolate(&sim, 3.0), None);
        let e = compare(&[(0.5, 0.8), (5.0, 1.0)], &sim);
        assert_eq!(e.len(), 1);
        assert!((e[0].relative_error - 0.25).abs() < 1e-12);
    }

    #[test]
    fn the_data_files_parse() {
        let front = dam_break::parse_csv(dam_break::SURGE_FRONT_CSV).unwrap();
        assert_eq!(front.len(), 15);
        assert_eq!(front[1], (0.84, 1.22));
        let eta = dam_break::parse_csv(dam_break::RESIDUAL_HEIGHT_CSV).unwrap();
        assert_eq!(eta.len(), 17);
        assert!(dam_break::parse_csv("T,Z\n1,x\n").is_err());
    }
}
