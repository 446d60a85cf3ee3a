//! Checkpoints: the whole state a run carries from one step to the next, written so that
//! a run resumed from it continues bit for bit as if it had never stopped.
//!
//! What is saved: the particles (every array, in memory order, since sums run in that
//! order), the simulated time and the run's figures (the step count sets the memory
//! reordering's cadence), each stream emitter's progress, the DFSPH warm starts, the
//! solids' poses and velocities (a moving container's walls are where the last step
//! put them, not where they stood at time zero) and their motions (a controller's, set
//! from Python, goes on as set), and how the fills settled before time zero (a resumed
//! run reports it as the first run did).
//! Everything else (neighbour grids, densities, factors, pairs) is recomputed from these
//! at the start of every step. The scene is stored too, and a checkpoint only loads into
//! the same scene.
//!
//! Layout: the line `pour checkpoint 2`, one line of JSON (the small state and the
//! array lengths), the arrays as little-endian f32 (vectors as x y z) and u32, and last
//! the FNV-1a 64 hash of everything before it (little-endian), so that a damaged file is
//! refused instead of resumed. Version 1 (no hash) is still read.

use super::Simulation;
use crate::error::{Error, Result};
use crate::math::Vec3;
use crate::scene::Scene;
use crate::solid::{Motion, Pose, RigidVelocity, SolidState};
use serde::{Deserialize, Serialize};

const MAGIC: &[u8] = b"pour checkpoint 2\n";
/// The first version, without the closing hash.
const MAGIC_V1: &[u8] = b"pour checkpoint 1\n";

/// FNV-1a, 64 bits (Fowler, Noll and Vo): a checksum of the checkpoint's bytes.
fn fnv1a64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

#[derive(Serialize, Deserialize)]
struct Header {
    scene: Scene,
    time_s: f64,
    stats: super::RunStats,
    emitters: Vec<(usize, f64, u64)>,
    particles: usize,
    mass_kg: f32,
    warm_starts: [usize; 2],
    #[serde(default)]
    last_dt_s: Option<f64>,
    /// Each solid's pose and velocity (empty in older checkpoints: then at `time_s`).
    #[serde(default)]
    solid_states: Vec<(Pose, RigidVelocity)>,
    /// How the fills settled before time zero (zeros in older checkpoints).
    #[serde(default)]
    settling: super::Settling,
    /// Each solid's motion: the scene's, or one set since by a controller
    /// ([`Simulation::set_solid_motion`], [`Simulation::set_solid_tilt`]); empty in older
    /// checkpoints (then the scene's).
    #[serde(default)]
    motions: Vec<Motion>,
    /// The watchdog's speed limit (m/s), which controlled motions raise; absent in older
    /// checkpoints (then the scene's).
    #[serde(default)]
    max_speed_m_s: Option<f32>,
}

fn put_vec3(out: &mut Vec<u8>, v: &[Vec3]) {
    for x in v {
        for c in x.to_array() {
            out.extend_from_slice(&c.to_le_bytes());
        }
    }
}

fn put_f32(out: &mut Vec<u8>, v: &[f32]) {
    for x in v {
        out.extend_from_slice(&x.to_le_bytes());
    }
}

/// Reads arrays back in order, failing on a short file.
struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn take(&mut self, n: usize) -> std::result::Result<&[u8], String> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.bytes.len());
        let end = end.ok_or("the file ends early (truncated checkpoint)")?;
        let s = &self.bytes[self.at..end];
        self.at = end;
        Ok(s)
    }

    fn f32s(&mut self, n: usize) -> std::result::Result<Vec<f32>, String> {
        let b = self.take(n.checked_mul(4).ok_or("too many values")?)?;
        Ok(b.chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect())
    }

    fn vec3s(&mut self, n: usize) -> std::result::Result<Vec<Vec3>, String> {
        let v = self.f32s(n.checked_mul(3).ok_or("too many values")?)?;
        Ok(v.chunks_exact(3)
            .map(|c| Vec3::new(c[0], c[1], c[2]))
            .collect())
    }

    fn u32s(&mut self, n: usize) -> std::result::Result<Vec<u32>, String> {
        let b = self.take(n.checked_mul(4).ok_or("too many values")?)?;
        Ok(b.chunks_exact(4)
            .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect())
    }
}

impl Simulation {
    /// The state of the run as checkpoint bytes (see the module documentation).
    pub fn checkpoint(&self) -> Vec<u8> {
        let p = &self.particles;
        let (warm, last_dt_s) = self.solver.carried_state();
        let header = Header {
            scene: self.scene.clone(),
            time_s: self.time_s,
            stats: self.stats,
            emitters: self.emitters.iter().map(|e| e.progress()).collect(),
            particles: p.len(),
            mass_kg: p.mass_kg,
            warm_starts: [warm[0].len(), warm[1].len()],
            last_dt_s,
            solid_states: self.states.iter().map(|s| (s.pose, s.velocity)).collect(),
            settling: self.settling,
            motions: self.solids.iter().map(|s| s.motion.clone()).collect(),
            max_speed_m_s: Some(self.watchdog.max_speed_m_s),
        };
        let mut out = MAGIC.to_vec();
        // Serialising plain data to a Vec cannot fail.
        out.extend(serde_json::to_vec(&header).unwrap_or_default());
        out.push(b'\n');
        for v in [
            &p.position,
            &p.velocity,
            &p.velocity_half,
            &p.acceleration,
            &p.normal,
        ] {
            put_vec3(&mut out, v);
        }
        put_f32(&mut out, &p.density);
        put_f32(&mut out, &p.pressure);
        for id in &p.id {
            out.extend_from_slice(&id.to_le_bytes());
        }
        put_f32(&mut out, warm[0]);
        put_f32(&mut out, warm[1]);
        let hash = fnv1a64(&out);
        out.extend_from_slice(&hash.to_le_bytes());
        out
    }

    /// The simulation of `scene` in the state of `bytes` (from [`Self::checkpoint`] of a
    /// run of the same scene); `file` names the checkpoint in errors.
    pub fn from_checkpoint(scene: Scene, bytes: &[u8], file: &str) -> Result<Simulation> {
        let saved = Saved::read(&scene, bytes, file)?;
        // Without settling the fills: the checkpoint holds the state.
        scene.validate()?;
        let mut sim = Simulation::new_checked(scene, &[], None, false)?;
        sim.load(saved, file)?;
        Ok(sim)
    }

    /// Puts this simulation in the state of `bytes` (a checkpoint of a run of its own
    /// scene) in place: what the scene alone sets up (the solids' shapes, density maps and
    /// fixed particles) is kept, everything else restored, so that it goes on bit for bit
    /// as [`Self::from_checkpoint`] of the same bytes would, without building the walls
    /// again. A checkpoint that cannot be read, or is of another scene, leaves the
    /// simulation as it was.
    pub fn restore_checkpoint(&mut self, bytes: &[u8], file: &str) -> Result<()> {
        let saved = Saved::read(&self.scene, bytes, file)?;
        self.load(saved, file)
    }

    /// Takes the state of `saved` (read from the checkpoint `file`).
    fn load(&mut self, saved: Saved, file: &str) -> Result<()> {
        let bad = |message: &str| Error::Parse {
            file: file.to_string(),
            message: message.to_string(),
        };
        let Saved {
            header,
            vectors,
            scalars,
            id,
            warm,
        } = saved;
        if header.emitters.len() != self.emitters.len() {
            return Err(bad("its emitters do not match the scene's"));
        }
        // The solids' motions: the saved ones, or (an older checkpoint) the scene's, as a
        // controller may have changed them since.
        let motions: Vec<Motion> = if header.motions.len() == self.solids.len() {
            header.motions
        } else {
            let solids = self.scene.build_solids()?;
            solids.into_iter().map(|s| s.motion).collect()
        };
        let p = &mut self.particles;
        let [position, velocity, velocity_half, acceleration, normal] = vectors;
        let [density, pressure] = scalars;
        p.mass_kg = header.mass_kg;
        (p.position, p.velocity, p.velocity_half) = (position, velocity, velocity_half);
        (p.acceleration, p.normal) = (acceleration, normal);
        (p.density, p.pressure, p.id) = (density, pressure, id);
        for (e, progress) in self.emitters.iter_mut().zip(&header.emitters) {
            e.set_progress(*progress);
        }
        self.solver.restore_carried_state(warm, header.last_dt_s);
        self.time_s = header.time_s;
        self.stats = header.stats;
        self.settling = header.settling;
        // The watchdog's box is the scene's; its speed limit is what the run had raised it
        // to (an older checkpoint: the scene's).
        match header.max_speed_m_s {
            Some(limit) => self.watchdog.max_speed_m_s = limit,
            None => self.watchdog = super::Watchdog::of(&self.scene),
        }
        for (solid, motion) in self.solids.iter_mut().zip(motions) {
            solid.motion = motion;
        }
        if header.solid_states.len() == self.solids.len() {
            for ((state, solid), &(pose, velocity)) in self
                .states
                .iter_mut()
                .zip(&self.solids)
                .zip(&header.solid_states)
            {
                *state = SolidState::new(&solid.shape, pose, velocity);
            }
        } else {
            for (solid, state) in self.solids.iter().zip(self.states.iter_mut()) {
                *state = solid.state_at(self.time_s);
            }
        }
        self.solver.set_solid_states(&self.states);
        if !self.search.update(&self.particles.position) {
            return Err(bad("its positions spread beyond the neighbour grid"));
        }
        Ok(())
    }
}

/// A checkpoint's contents, read and checked against its scene.
struct Saved {
    header: Header,
    vectors: [Vec<Vec3>; 5],
    scalars: [Vec<f32>; 2],
    id: Vec<u32>,
    warm: [Vec<f32>; 2],
}

impl Saved {
    /// The contents of `bytes`, a checkpoint of a run of `scene` (`file` names it).
    fn read(scene: &Scene, bytes: &[u8], file: &str) -> Result<Saved> {
        let bad = |message: String| Error::Parse {
            file: file.to_string(),
            message,
        };
        let rest = if let Some(rest) = bytes.strip_prefix(MAGIC) {
            let (body, hash) = rest
                .split_last_chunk::<8>()
                .ok_or_else(|| bad("the file ends early (truncated checkpoint)".into()))?;
            if fnv1a64(&bytes[..bytes.len() - 8]) != u64::from_le_bytes(*hash) {
                return Err(bad(
                    "it is damaged (its checksum does not match its contents): not resumed".into(),
                ));
            }
            body
        } else {
            bytes
                .strip_prefix(MAGIC_V1)
                .ok_or_else(|| bad("not a pour checkpoint".into()))?
        };
        let line_end = rest
            .iter()
            .position(|&b| b == b'\n')
            .ok_or_else(|| bad("the header is not complete (truncated checkpoint)".into()))?;
        let header: Header = serde_json::from_slice(&rest[..line_end])
            .map_err(|e| bad(format!("the header is damaged: {e}")))?;
        if header.scene != *scene {
            return Err(bad(
                "it belongs to another scene than the run's (the scene changed since)".into(),
            ));
        }
        // The checksum holds against damage, not against edited bytes with the sum made
        // again (found in review: a negative time or a zero mass was taken).
        if !(header.time_s.is_finite() && header.time_s >= 0.0) {
            return Err(bad(format!(
                "its time {} s is not a time of a run (expected 0 or more)",
                header.time_s
            )));
        }
        if !(header.mass_kg.is_finite() && header.mass_kg > 0.0) {
            return Err(bad(format!(
                "its particle mass {} kg is not a mass (expected more than 0)",
                header.mass_kg
            )));
        }
        let n = header.particles;
        let mut r = Reader {
            bytes: &rest[line_end + 1..],
            at: 0,
        };
        let read = |r: &mut Reader| -> std::result::Result<_, String> {
            let vectors = [
                r.vec3s(n)?,
                r.vec3s(n)?,
                r.vec3s(n)?,
                r.vec3s(n)?,
                r.vec3s(n)?,
            ];
            let scalars = [r.f32s(n)?, r.f32s(n)?];
            let id = r.u32s(n)?;
            let warm = [
                r.f32s(header.warm_starts[0])?,
                r.f32s(header.warm_starts[1])?,
            ];
            Ok((vectors, scalars, id, warm))
        };
        let (vectors, scalars, id, warm) = read(&mut r).map_err(bad)?;
        if r.at != r.bytes.len() {
            return Err(bad("it has bytes after its last array".into()));
        }
        // What a run never holds: a state that is not finite, or two particles with one
        // id.
        let finite = vectors.iter().all(|v| v.iter().all(|x| x.is_finite()))
            && scalars
                .iter()
                .chain(&warm)
                .all(|v| v.iter().all(|x| x.is_finite()));
        if !finite {
            return Err(bad("it holds values that are not finite".into()));
        }
        let mut sorted = id.clone();
        sorted.sort_unstable();
        if sorted.windows(2).any(|w| w[0] == w[1]) {
            return Err(bad("two of its particles have the same id".into()));
        }
        Ok(Saved {
            header,
            vectors,
            scalars,
            id,
            warm,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Overrides;

    /// A run stopped at 0.2 s, checkpointed and restored, then run to 0.4 s, ends with
    /// the same bytes as the run that never stopped, for the paper preset and DFSPH with
    /// a stream (emitters and warm starts in flight), and DFSPH in a moving cup.
    #[test]
    fn a_restored_run_continues_bit_for_bit() {
        for (name, preset) in [
            ("glass", crate::preset::Preset::Paper),
            ("glass", crate::preset::Preset::Water),
            ("cube", crate::preset::Preset::Water),
            // A moving container: its walls resume where they were.
            ("cup-to-cup", crate::preset::Preset::Water),
        ] {
            let o = Overrides {
                particles: Some(400),
                preset: Some(preset),
                ..Default::default()
            };
            let scene = Scene::built_in(name, &o).unwrap();
            // Runs advance frame by frame, so the straight run stops at 0.2 s too.
            let mut straight = Simulation::new(scene.clone()).unwrap();
            straight.advance_to(0.2).unwrap();
            straight.advance_to(0.4).unwrap();
            let mut first = Simulation::new(scene.clone()).unwrap();
            first.advance_to(0.2).unwrap();
            let bytes = first.checkpoint();
            drop(first);
            let mut resumed = Simulation::from_checkpoint(scene.clone(), &bytes, "ck").unwrap();
            resumed.advance_to(0.4).unwrap();
            assert!(!resumed.particles().is_empty());
            let same = resumed.checkpoint() == straight.checkpoint();
            assert!(same, "{name} {preset:?}: the resumed run differs");
            // The fills' settling before time zero is reported as the first run did.
            assert_eq!(resumed.settling(), straight.settling(), "{name}");
            assert_eq!(
                straight.settling().steps > 0,
                name == "cup-to-cup",
                "{name}"
            );
            // A damaged or foreign checkpoint is an error, not a panic.
            for cut in [0, 10, bytes.len() / 2, bytes.len() - 1] {
                assert!(Simulation::from_checkpoint(scene.clone(), &bytes[..cut], "ck").is_err());
            }
            let mut other = scene.clone();
            other.duration_s += 1.0;
            assert!(Simulation::from_checkpoint(other, &bytes, "ck").is_err());
            // One changed byte in the arrays is refused by the checksum (before, a
            // file with every 50th byte changed resumed).
            let mut flipped = bytes.clone();
            let k = flipped.len() * 3 / 4;
            flipped[k] ^= 0x10;
            let e = Simulation::from_checkpoint(scene.clone(), &flipped, "ck")
                .err()
                .map(|e| e.to_string())
                .unwrap_or_default();
            assert!(e.contains("ck") && e.contains("checksum"), "{name}: {e}");
            // Edited bytes with the checksum made again (found in review): a negative
            // time or a zero mass is refused.
            let body = &bytes[MAGIC.len()..bytes.len() - 8];
            let line = body.iter().position(|&b| b == b'\n').unwrap();
            for (key, value, said) in [("time_s", -1.0, "time"), ("mass_kg", 0.0, "mass")] {
                let mut header: serde_json::Value = serde_json::from_slice(&body[..line]).unwrap();
                header[key] = serde_json::json!(value);
                let mut forged = MAGIC.to_vec();
                forged.extend_from_slice(&serde_json::to_vec(&header).unwrap());
                forged.extend_from_slice(&body[line..]);
                let hash = fnv1a64(&forged);
                forged.extend_from_slice(&hash.to_le_bytes());
                let e = Simulation::from_checkpoint(scene.clone(), &forged, "ck")
                    .err()
                    .map(|e| e.to_string())
                    .unwrap_or_default();
                assert!(e.contains(said), "{name}: {key}: {e}");
            }
            // A first-version file (no checksum) is still read, and checked: with a
            // particle's id repeated, or a velocity that is not finite, it is refused.
            let v1 = [MAGIC_V1, &bytes[MAGIC.len()..bytes.len() - 8]].concat();
            let again = Simulation::from_checkpoint(scene.clone(), &v1, "ck").unwrap();
            assert_eq!(again.checkpoint(), bytes, "{name}: version 1");
            let n = again.particles().len();
            let ids_at = v1.len()
                - 4 * (n + again
                    .solver
                    .carried_state()
                    .0
                    .iter()
                    .map(|w| w.len())
                    .sum::<usize>());
            let mut same_id = v1.clone();
            same_id.copy_within(ids_at..ids_at + 4, ids_at + 4);
            let e = Simulation::from_checkpoint(scene.clone(), &same_id, "ck")
                .err()
                .map(|e| e.to_string())
                .unwrap_or_default();
            assert!(e.contains("same id"), "{name}: {e}");
            let header_end = MAGIC_V1.len()
                + v1[MAGIC_V1.len()..]
                    .iter()
                    .position(|&b| b == b'\n')
                    .unwrap()
                + 1;
            let velocity_at = header_end + 12 * n;
            let mut nan = v1.clone();
            nan[velocity_at..velocity_at + 4].copy_from_slice(&f32::NAN.to_le_bytes());
            let e = Simulation::from_checkpoint(scene.clone(), &nan, "ck")
                .err()
                .map(|e| e.to_string())
                .unwrap_or_default();
            assert!(e.contains("not finite"), "{name}: {e}");
        }
    }

    /// A checkpoint taken before the first step (no smallest step yet: infinite, which
    /// JSON cannot write as a number) restores; and a controller's motion, set before
    /// a checkpoint, goes on after it: the restored run ends with the same bytes.
    #[test]
    fn a_checkpoint_at_time_zero_or_under_a_controller_restores_bit_for_bit() {
        let o = Overrides {
            particles: Some(400),
            preset: Some(crate::preset::Preset::Water),
            ..Default::default()
        };
        let scene = Scene::built_in("cup-to-cup", &o).unwrap();
        let mut straight = Simulation::new(scene.clone()).unwrap();
        let at_zero = straight.checkpoint();
        let mut restored = Simulation::from_checkpoint(scene.clone(), &at_zero, "ck").unwrap();
        assert_eq!(restored.checkpoint(), at_zero);
        let lift = RigidVelocity {
            linear_m_s: Vec3::new(0.05, 0.0, 0.2),
            angular_rad_s: Vec3::new(0.0, 0.3, 0.0),
        };
        let k = straight.solid_index("source").unwrap();
        let mut set_at = Vec3::ZERO;
        for sim in [&mut straight, &mut restored] {
            sim.advance_to(0.1).unwrap();
            let pose = sim.states[k].pose;
            set_at = pose.position_m;
            sim.set_solid_motion("source", pose, lift).unwrap();
            sim.advance_to(0.2).unwrap();
        }
        let under_control = restored.checkpoint();
        assert_eq!(under_control, straight.checkpoint());
        let mut resumed = Simulation::from_checkpoint(scene, &under_control, "ck").unwrap();
        straight.advance_to(0.3).unwrap();
        resumed.advance_to(0.3).unwrap();
        assert!(
            resumed.checkpoint() == straight.checkpoint(),
            "the controlled cup did not go on as set"
        );
        // The cup is where the controller sent it, not where the scene's keys put it.
        let expected = set_at + lift.linear_m_s * 0.2;
        let got = resumed.states[k].pose.position_m;
        assert!((got - expected).length() < 1e-5, "{got} vs {expected}");
    }

    /// Restoring in place ([`Simulation::restore_checkpoint`]) a simulation that ran on
    /// since (more particles from a stream, a controller's motion, warm starts of later
    /// steps) goes on as a new simulation from the same bytes does, for the `paper`
    /// preset and DFSPH; a damaged checkpoint leaves it as it was; a clone goes on alike.
    #[test]
    fn a_checkpoint_restored_in_place_goes_on_as_a_new_simulation_from_it() {
        for (name, preset) in [
            ("cup-to-cup", crate::preset::Preset::Paper),
            ("cup-to-cup", crate::preset::Preset::Water),
            ("glass", crate::preset::Preset::Water),
        ] {
            let o = Overrides {
                particles: Some(400),
                preset: Some(preset),
                ..Default::default()
            };
            let scene = Scene::built_in(name, &o).unwrap();
            let mut sim = Simulation::new(scene.clone()).unwrap();
            sim.advance_to(0.05).unwrap();
            let saved = sim.checkpoint();
            sim.advance_to(0.1).unwrap();
            let k = sim.solids.len() - 1;
            let pose = sim.states[k].pose;
            let name_k = sim.solids[k].name.clone();
            let lift = RigidVelocity {
                linear_m_s: Vec3::new(0.0, 0.0, 0.1),
                angular_rad_s: Vec3::ZERO,
            };
            sim.set_solid_motion(&name_k, pose, lift).unwrap();
            sim.advance_to(0.3).unwrap();
            assert_ne!(sim.checkpoint(), saved);
            sim.restore_checkpoint(&saved, "ck").unwrap();
            assert!(
                sim.checkpoint() == saved,
                "{name} {preset:?}: not the saved state"
            );
            let mut fresh = Simulation::from_checkpoint(scene.clone(), &saved, "ck").unwrap();
            sim.advance_to(0.25).unwrap();
            fresh.advance_to(0.25).unwrap();
            let same = sim.checkpoint() == fresh.checkpoint();
            assert!(
                same,
                "{name} {preset:?}: restored in place, the run differs"
            );
            let before = sim.checkpoint();
            assert!(
                sim.restore_checkpoint(&saved[..saved.len() / 2], "ck")
                    .is_err()
            );
            assert!(
                sim.checkpoint() == before,
                "{name}: changed by a damaged checkpoint"
            );
            // A clone goes on as the original; moving one leaves the other be.
            let mut copy = sim.clone();
            sim.advance_to(0.3).unwrap();
            copy.advance_to(0.3).unwrap();
            assert!(
                sim.checkpoint() == copy.checkpoint(),
                "{name}: the clone differs"
            );
            copy.set_solid_motion(&name_k, copy.states[k].pose, lift)
                .unwrap();
            copy.advance_to(0.35).unwrap();
            sim.advance_to(0.35).unwrap();
            assert_ne!(sim.states[k].pose, copy.states[k].pose, "{name}");
        }
    }
}
