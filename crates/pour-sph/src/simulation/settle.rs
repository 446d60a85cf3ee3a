//! Liquid that starts in a container settles there before time zero.
//!
//! A fill ([`crate::emitter::fill_positions`]) puts its particles on a cubic lattice in
//! the container's frame, each at least half a spacing from the material. That lattice
//! is not at rest: beside a round wall it keeps points 0.5–1.5 spacings from it, and
//! the column's hydrostatic pressure drives the liquid into the gaps and up along the
//! wall. Measured (docs/validation.md): the fastest particle of a box or a cup filled
//! "at rest" reached 0.5–0.7 m/s in its first 0.25 s at 3 and 4 mm; settled first,
//! 0.07–0.26 m/s.
//!
//! So before time zero the filled liquid takes the simulation's own steps with every
//! solid held at its pose at time zero, its velocities damped after each step (each
//! keeps [`SETTLE_VELOCITY_KEPT`] of itself): a damped descent to the hydrostatic
//! state. It stops when a step leaves no particle faster than [`SETTLED_SPEED_M_S`]
//! (tested from the [`SETTLE_MIN_STEPS`]th step on), or after [`SETTLE_MAX_S`] of
//! steps. The
//! clock, the run's figures and the solids' motions then start from zero, and the
//! liquid moves with its container. Other particles (a block, a validation tank's
//! liquid) are held where they are meanwhile, and streams emit nothing.

use super::Simulation;
use crate::Result;
use crate::math::{Real, Vec3};
use crate::solid::{Motion, RigidVelocity};
use serde::{Deserialize, Serialize};

/// Longest settling (s of steps).
pub const SETTLE_MAX_S: f64 = 0.5;
/// Settled: no particle moves faster after a step (m/s).
pub const SETTLED_SPEED_M_S: Real = 0.02;
/// Steps before the speed test means anything. Damped by k = [`SETTLE_VELOCITY_KEPT`]
/// after each step, a particle under a steady unbalanced acceleration a reaches
/// v = k a Δt (1 − kⁿ)/(1 − k) after n steps: 0.8 a Δt after the first, which is below
/// [`SETTLED_SPEED_M_S`] even in free fall at 2 ms steps (a mesh cup filled with 3 mm
/// particles stopped there and then moved at 0.6 m/s), and within 1 % of its limit
/// 4 a Δt after 20.
pub const SETTLE_MIN_STEPS: u64 = 25;
/// The share of its velocity a settling particle keeps after each step. Zeroing it
/// (a pure descent) did not settle: the solves' warm starts, half of the last step's
/// pressure, then push particles that no longer move (0.28 m/s after 0.5 s in a box
/// filled with 4 mm particles, against 0.02 m/s keeping 0.8).
pub const SETTLE_VELOCITY_KEPT: Real = 0.8;

/// How the fills settled before time zero.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Settling {
    /// Steps taken.
    pub steps: u64,
    /// Their total length (s).
    pub duration_s: f64,
    /// The fastest particle after the first step from rest (m/s).
    pub first_speed_m_s: Real,
    /// The fastest particle after the last one (m/s).
    pub last_speed_m_s: Real,
}

impl Simulation {
    /// Settles the particles whose ids `fill_of` gives a container (its solid's index),
    /// as the module says.
    pub(super) fn settle_fills(&mut self, fill_of: &[Option<usize>]) -> Result<Settling> {
        let mut report = Settling::default();
        if fill_of.iter().all(Option::is_none) {
            return Ok(report);
        }
        let motions: Vec<Motion> = self.solids.iter().map(|s| s.motion.clone()).collect();
        for (solid, state) in self.solids.iter_mut().zip(&self.states) {
            solid.motion = Motion::Controlled {
                from_s: 0.0,
                pose: state.pose,
                velocity: RigidVelocity::ZERO,
            };
        }
        self.refresh_solids();
        let emitters = std::mem::take(&mut self.emitters);
        // Where each particle that is not settled stays (by id).
        let held: Vec<Option<(Vec3, Vec3, Vec3)>> = {
            let p = &self.particles;
            let mut held = vec![None; fill_of.len()];
            for i in 0..p.len() {
                let id = p.id[i] as usize;
                if fill_of.get(id).is_none_or(Option::is_none) {
                    held[id] = Some((p.position[i], p.velocity[i], p.velocity_half[i]));
                }
            }
            held
        };
        let holds_any = held.iter().any(Option::is_some);
        let outcome = (|| -> Result<()> {
            while self.time_s < SETTLE_MAX_S {
                self.step(SETTLE_MAX_S)?;
                report.steps += 1;
                let p = &mut self.particles;
                if holds_any {
                    for i in 0..p.len() {
                        if let Some((x, v, vh)) = held[p.id[i] as usize] {
                            (p.position[i], p.velocity[i], p.velocity_half[i]) = (x, v, vh);
                        }
                    }
                }
                let mut fastest: Real = 0.0;
                for i in 0..p.len() {
                    if held[p.id[i] as usize].is_none() {
                        fastest = fastest.max(p.velocity_half[i].length());
                        p.velocity[i] *= SETTLE_VELOCITY_KEPT;
                        p.velocity_half[i] *= SETTLE_VELOCITY_KEPT;
                    }
                }
                if report.steps == 1 {
                    report.first_speed_m_s = fastest;
                }
                report.last_speed_m_s = fastest;
                if report.steps >= SETTLE_MIN_STEPS && fastest < SETTLED_SPEED_M_S {
                    break;
                }
            }
            Ok(())
        })();
        report.duration_s = self.time_s;
        // The clock, the figures and the motions start now.
        self.emitters = emitters;
        for (solid, motion) in self.solids.iter_mut().zip(motions) {
            solid.motion = motion;
        }
        self.time_s = 0.0;
        self.stats = super::RunStats {
            min_time_step_s: f64::INFINITY,
            ..Default::default()
        };
        self.refresh_solids();
        outcome?;
        // The settled liquid moves with its container.
        let p = &mut self.particles;
        for i in 0..p.len() {
            if let Some(Some(k)) = fill_of.get(p.id[i] as usize) {
                let state = &self.states[*k];
                let v = state.velocity.at(&state.pose, p.position[i]);
                (p.velocity[i], p.velocity_half[i]) = (v, v);
            }
        }
        self.refresh_density()?;
        Ok(report)
    }
}
