//! A cup of water tilted and held: does it keep what its geometry says?
//!
//! The built-in cylindrical cup (`meshes/cup.obj`) is filled with water at rest to just
//! below its rim, tilted about the centre of its outside bottom to an angle θ over
//! `tilt_s`, and held there for `hold_s` while the water that spills runs off. At the
//! end the volume it holds (N m/ρ0 of the particles it holds, [`crate::readout`]) is
//! compared with the geometric answer: the cavity's volume below the level at which it
//! spills, the crest of the lip at the rim's lowest point ([`spill_height`], from the
//! mesh), computed on a fine lattice (cells of 1/90 of the cup's width), independent of
//! the particles.

use crate::Result;
use crate::math::{Real, Vec3};
use crate::scene::{Overrides, Scene};
use crate::simulation::Simulation;
use crate::solid::{Shape, Solid};
use glam::Quat;
use serde::{Deserialize, Serialize};

/// The tilt runs to do.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TiltConfig {
    /// Tilt angles (degrees).
    pub angles_deg: Vec<f64>,
    /// Particle spacing (m).
    pub spacing_m: Real,
    /// Time to tilt (s).
    pub tilt_s: f64,
    /// Time held at the angle (s).
    pub hold_s: f64,
}

impl TiltConfig {
    /// The full case: 30°, 45° and 60°, particles of 4 mm, held 4 s. The spill slows as
    /// over a weir (outflow ∝ head², so the head falls as 1/t): after 2 s the cup at 45°
    /// still loses 1.5 % of its water per second, after 4 s 0.2 % (30°) to 1.4 % (60°),
    /// `final_drain_m3_per_s`.
    pub fn full() -> Self {
        Self {
            angles_deg: vec![30.0, 45.0, 60.0],
            spacing_m: 0.004,
            tilt_s: 1.0,
            hold_s: 4.0,
        }
    }

    /// The quick version: 45°, particles of 6 mm, shorter hold.
    pub fn quick() -> Self {
        Self {
            angles_deg: vec![45.0],
            spacing_m: 0.006,
            tilt_s: 0.8,
            hold_s: 1.2,
        }
    }
}

/// One angle's figures.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TiltResult {
    /// The angle (degrees).
    pub angle_deg: f64,
    /// Particles at the start.
    pub particle_count: usize,
    /// Volume at the start (m³).
    pub initial_m3: f64,
    /// Volume the cup holds at the end (m³).
    pub held_m3: f64,
    /// The geometric volume below the rim's lowest point (m³).
    pub geometric_m3: f64,
    /// held / geometric − 1.
    pub relative_error: f64,
    /// Times the geometric guard acted, over the run.
    pub guard_corrections: u64,
    /// Kinetic energy per mass of the held liquid at the end (J/kg): near zero at rest.
    pub final_specific_kinetic_energy_j_per_kg: f64,
    /// How fast the held volume still falls at the end (m³/s), over the last 0.5 s (or
    /// the hold, if shorter): the spill has stopped when it is small against
    /// `held_m3` per second.
    pub final_drain_m3_per_s: f64,
    /// Wall-clock time (s).
    pub wall_time_s: f64,
}

/// All angles.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TiltReport {
    /// The set-up.
    pub config: TiltConfig,
    /// One result per angle.
    pub angles: Vec<TiltResult>,
}

/// The scene of one run: the cup, its motion and its water.
pub fn scene(angle_deg: f64, config: &TiltConfig) -> Result<Scene> {
    let text = format!(
        r#"
name = "tilt-{angle_deg}"
duration_s = {duration}
fps = 10
[liquid]
preset = "water"
[liquid.params]
particle_spacing_m = {s}
[[solid]]
name = "cup"
shape = "mesh"
file = "meshes/cup.obj"
[solid.motion]
kind = "tilt"
pivot_m = [0.0, 0.0, 0.0]
axis = [0.0, 1.0, 0.0]
angles_deg = [[0.0, 0.0], [{tilt}, {angle_deg}]]
[[source]]
kind = "fill"
solid = "cup"
level_m = {level}
[domain]
half_width_m = 0.3
height_m = 0.3
"#,
        duration = config.tilt_s + config.hold_s,
        s = config.spacing_m,
        tilt = config.tilt_s,
        // Full to one spacing below the rim (the lip is 6 mm below the top of the
        // cavity's hull at most): the cup spills at every angle tried.
        level = 0.094 - 1.5 * config.spacing_m,
    );
    Scene::from_toml_in(&text, "<tilt validation>", None, &Overrides::default())
}

/// The cavity's volume (m³) below the level at which it spills ([`spill_height`]),
/// for `solid` turned by `turn` (its own frame; the volume does not depend on where it
/// is). For a shape that is not a mesh, below the lowest of its cavity's points just
/// under the top of its hull (for a flat-topped rim, the rim's inner edge).
pub fn volume_below_rim(solid: &Solid, turn: Quat) -> f64 {
    let level = spill_height(solid, turn).or_else(|| {
        let (b, d, [nx, ny, _]) = lattice(solid)?;
        let top = b.max.z - 0.25 * d.z;
        let mut level = Real::INFINITY;
        for j in 0..ny {
            for i in 0..nx {
                let p = cell_centre(b.min, d, i, j, top);
                if solid.shape.holds(p) {
                    level = level.min((turn * p).z);
                }
            }
        }
        level.is_finite().then_some(level)
    });
    level.map_or(0.0, |l| volume_below_level(solid, turn, l))
}

/// The cavity's volume (m³) below height `level` (m, along the turned z, about the
/// solid's origin) for `solid` turned by `turn`: its held points counted on a lattice
/// of cells 1/90 of the solid's width.
pub fn volume_below_level(solid: &Solid, turn: Quat, level: Real) -> f64 {
    let Some((b, d, [nx, ny, nz])) = lattice(solid) else {
        return 0.0;
    };
    use rayon::prelude::*;
    let count: usize = (0..nz)
        .into_par_iter()
        .map(|k| {
            let z = b.min.z + (k as Real + 0.5) * d.z;
            let mut c = 0;
            for j in 0..ny {
                for i in 0..nx {
                    let p = cell_centre(b.min, d, i, j, z);
                    if (turn * p).z <= level && solid.shape.holds(p) {
                        c += 1;
                    }
                }
            }
            c
        })
        .sum();
    count as f64 * (d.x * d.y * d.z) as f64
}

/// The measuring lattice of `solid`: its box, the cell and the cells along each axis.
fn lattice(solid: &Solid) -> Option<(crate::math::Aabb, Vec3, [usize; 3])> {
    let b = solid.shape.local_bounds()?;
    let size = b.size();
    let cell = size.x.min(size.y) / 90.0;
    let n = |len: Real| ((len / cell).ceil() as usize).max(1);
    let dims = [n(size.x), n(size.y), n(size.z)];
    let d = Vec3::new(
        size.x / dims[0] as Real,
        size.y / dims[1] as Real,
        size.z / dims[2] as Real,
    );
    Some((b, d, dims))
}

/// The centre of lattice column (i, j) at height `z` (local).
fn cell_centre(min: Vec3, d: Vec3, i: usize, j: usize, z: Real) -> Vec3 {
    Vec3::new(
        min.x + (i as Real + 0.5) * d.x,
        min.y + (j as Real + 0.5) * d.y,
        z,
    )
}

/// The height (m, along the turned z, about the solid's origin) at which liquid in the
/// cavity of a mesh solid turned by `turn` first gets out: the lowest level L for which
/// a path over the material's surface joins the cavity's lowest point to the outside of
/// the convex hull without rising above L. For a cup it is the crest of the lip at the
/// rim's lowest point, the highest point of the lip's section there (on a rounded lip,
/// up the inner shoulder: the top of the hull's opening is higher, the lip's inner
/// edge lower). A piecewise linear height on a triangulated surface has its saddles at
/// vertices, so the bottleneck over the mesh's edges (Dijkstra's order, keyed by the
/// highest point so far) is exact for the mesh. `None` for shapes that are not meshes
/// or hold nothing.
pub fn spill_height(solid: &Solid, turn: Quat) -> Option<Real> {
    let Shape::Mesh(m) = &solid.shape else {
        return None;
    };
    let (vertices, triangles) = (m.mesh.vertices(), m.mesh.triangles());
    let mut normal = vec![Vec3::ZERO; vertices.len()];
    let mut edges = Vec::with_capacity(6 * triangles.len());
    for t in triangles {
        let [a, b, c] = t.map(|k| k as usize);
        // Area-weighted: the cross product's length is twice the area.
        let face = (vertices[b] - vertices[a]).cross(vertices[c] - vertices[a]);
        for (u, v) in [(a, b), (b, c), (c, a)] {
            normal[u] += face;
            edges.push((u, v));
            edges.push((v, u));
        }
    }
    edges.sort_unstable();
    edges.dedup();
    // Inside: a vertex whose point just off the surface is held (inside the hull, out
    // of the material); the others face the outside.
    let eps = 1.0e-3 * m.mesh.bounds().size().min_element();
    let inside: Vec<bool> = vertices
        .iter()
        .zip(&normal)
        .map(|(&x, n)| m.holds(x + n.normalize_or_zero() * eps))
        .collect();
    let height: Vec<Real> = vertices.iter().map(|&x| (turn * x).z).collect();
    let start = (0..vertices.len())
        .filter(|&k| inside[k])
        .min_by(|&a, &b| height[a].total_cmp(&height[b]))?;
    let first = |k: usize| edges.partition_point(|&(u, _)| u < k);
    let mut level = vec![Real::INFINITY; vertices.len()];
    let mut heap = std::collections::BinaryHeap::new();
    level[start] = height[start];
    heap.push(std::cmp::Reverse((Key(height[start]), start)));
    while let Some(std::cmp::Reverse((Key(l), k))) = heap.pop() {
        if l > level[k] {
            continue;
        }
        if !inside[k] {
            return Some(l);
        }
        for &(_, v) in edges[first(k)..].iter().take_while(|&&(u, _)| u == k) {
            let through = l.max(height[v]);
            if through < level[v] {
                level[v] = through;
                heap.push(std::cmp::Reverse((Key(through), v)));
            }
        }
    }
    None
}

/// A height ordered totally, for the heap.
#[derive(Clone, Copy, PartialEq)]
struct Key(Real);

impl Eq for Key {}

impl PartialOrd for Key {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Key {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&other.0)
    }
}

/// Runs one angle.
pub fn run_one(angle_deg: f64, config: &TiltConfig) -> Result<TiltResult> {
    let scene = scene(angle_deg, config)?;
    let duration = scene.duration_s;
    let started = std::time::Instant::now();
    let mut sim = Simulation::new(scene)?;
    let initial = sim.readout();
    let window_s = config.hold_s.min(0.5);
    sim.advance_to(duration - window_s)?;
    let held_before = sim
        .readout()
        .containers
        .iter()
        .find(|c| c.name == "cup")
        .map_or(0.0, |c| c.held_m3);
    sim.advance_to(duration)?;
    let wall_time_s = started.elapsed().as_secs_f64();
    let r = sim.readout();
    let k = sim.solid_index("cup")?;
    let cup = &sim.solids()[k];
    let turn = sim.solid_states()[k].pose.orientation;
    let geometric = volume_below_rim(cup, turn);
    let held = r
        .containers
        .iter()
        .find(|c| c.name == "cup")
        .map_or(0.0, |c| c.held_m3);
    let p = sim.particles();
    let state = sim.solid_states()[k];
    let (mut ke, mut mass) = (0.0, 0.0);
    for i in 0..p.len() {
        if cup.holds(&state, p.position[i]) {
            ke += 0.5 * p.mass_kg as f64 * p.velocity[i].length_squared() as f64;
            mass += p.mass_kg as f64;
        }
    }
    Ok(TiltResult {
        angle_deg,
        particle_count: p.len(),
        initial_m3: initial.total_m3,
        held_m3: held,
        geometric_m3: geometric,
        relative_error: if geometric > 0.0 {
            held / geometric - 1.0
        } else {
            0.0
        },
        guard_corrections: sim.stats().guard_corrections,
        final_specific_kinetic_energy_j_per_kg: ke / mass.max(1e-30),
        final_drain_m3_per_s: if window_s > 0.0 {
            (held_before - held) / window_s
        } else {
            0.0
        },
        wall_time_s,
    })
}

/// Runs every angle of `config`.
pub fn run(config: &TiltConfig) -> Result<TiltReport> {
    let angles = config
        .angles_deg
        .iter()
        .map(|&a| run_one(a, config))
        .collect::<Result<Vec<_>>>()?;
    Ok(TiltReport {
        config: config.clone(),
        angles,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The built-in cup's lip is a half circle of radius 2 mm about (0.043 m, 0.098 m)
    /// in its section; turned about y, its rim is lowest at +x, where the water leaves
    /// over the circle's highest point. The top of the hull's opening (the cavity just
    /// under z = 0.1 m on the lattice, the earlier reference) is 0.3 mm higher at 45°:
    /// a level from which the water would spill, 2 % more volume (276.6 mL against
    /// 271.3 mL).
    #[test]
    fn the_cup_spills_at_the_crest_of_its_lip() {
        let scene = scene(45.0, &TiltConfig::quick()).unwrap();
        let solids = scene.build_solids().unwrap();
        let cup = solids.iter().find(|s| s.name == "cup").unwrap();
        for angle_deg in [30.0f32, 45.0, 60.0] {
            let turn = Quat::from_rotation_y(angle_deg.to_radians());
            let crest = (turn * Vec3::new(0.043, 0.0, 0.098)).z + 0.002;
            let level = spill_height(cup, turn).unwrap();
            // The lip's section has a vertex every 22.5°: the polygon's top is within
            // r (1 − cos 11.25°) = 0.04 mm of the circle's.
            assert!(
                level <= crest + 1e-6 && level > crest - 5e-5,
                "{angle_deg}°: {level} vs {crest}"
            );
            let v = volume_below_rim(cup, turn);
            let at_crest = volume_below_level(cup, turn, crest);
            assert!(
                (v / at_crest - 1.0).abs() < 2e-3,
                "{angle_deg}°: {v} vs {at_crest}"
            );
        }
    }
}
