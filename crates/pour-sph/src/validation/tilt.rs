//! A cup of water tilted and held: does it keep what its geometry says?
//!
//! The built-in cylindrical cup (`meshes/cup.obj`) is filled with water at rest, a
//! quarter more than its geometry keeps at θ (at most to just below its rim,
//! [`TiltConfig::fill_excess`]), raised 5 cm over the floor, tilted about the centre of
//! its outside bottom to an angle θ over `tilt_s`, and held there until it rests while
//! the water that spills runs off. At the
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
    /// Particle spacings (m), one run each per angle. With three or more the held
    /// volume is extrapolated to zero spacing ([`extrapolate_to_zero_spacing`]).
    pub spacings_m: Vec<Real>,
    /// Time to tilt (s).
    pub tilt_s: f64,
    /// Shortest hold at the angle (s), before the rest test starts.
    pub min_hold_s: f64,
    /// Longest hold at the angle (s): a run still draining then is reported as such.
    pub max_hold_s: f64,
    /// The rest test's window (s): the held volume is read at the end of each.
    pub rest_window_s: f64,
    /// At rest: over the last window the held volume fell by less than this fraction of
    /// itself per second.
    pub rest_drain_per_s: f64,
    /// How much more than the geometry keeps at the angle the cup starts with, as a
    /// fraction of that (at most full to 1.5 spacings below the rim): a cup filled to
    /// the brim and tilted to 60° pours out two thirds of itself, and the stream's
    /// momentum then carries the pool below the crest (−16.7 % at 2.25 mm,
    /// docs/validation.md), which is dynamics, not where the walls hold the liquid.
    /// `None`: full, whatever the angle.
    pub fill_excess: Option<f64>,
    /// The water's surface tension (N/m); `None` keeps the `water` preset's 0.0728.
    /// The geometric answer is that of a liquid without capillarity (a large cup); real
    /// water holds a meniscus over the lip as well (docs/validation.md).
    pub surface_tension_n_m: Option<f32>,
}

impl TiltConfig {
    /// The full case: 30°, 45° and 60°, particles of 4 and 3 mm, without surface
    /// tension, starting with a quarter more than the geometry keeps, tilted in 4 s (the
    /// quicker the pour over the lip, the further its momentum carries the pool below
    /// the crest once the tilt stops), each held until it
    /// rests (less than 0.01 % of its volume per second over 1 s), at most 45 s: over a
    /// lip the outflow goes as the head^{3/2}, so the last of the spill is slow.
    pub fn full() -> Self {
        Self {
            angles_deg: vec![30.0, 45.0, 60.0],
            spacings_m: vec![0.004, 0.003],
            tilt_s: 4.0,
            min_hold_s: 4.0,
            max_hold_s: 45.0,
            rest_window_s: 1.0,
            rest_drain_per_s: 1e-4,
            fill_excess: Some(0.25),
            surface_tension_n_m: Some(0.0),
        }
    }

    /// The quick version: 45°, particles of 6 mm, a short hold, without surface
    /// tension.
    pub fn quick() -> Self {
        Self {
            angles_deg: vec![45.0],
            spacings_m: vec![0.006],
            tilt_s: 0.8,
            min_hold_s: 1.2,
            max_hold_s: 1.2,
            rest_window_s: 0.4,
            rest_drain_per_s: 1e-4,
            fill_excess: Some(0.25),
            surface_tension_n_m: Some(0.0),
        }
    }
}

/// One run's figures: one angle at one spacing.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TiltResult {
    /// The angle (degrees).
    pub angle_deg: f64,
    /// Particle spacing (m).
    pub spacing_m: Real,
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
    /// How long it was held at the angle (s).
    pub hold_s: f64,
    /// Whether the rest test passed before `max_hold_s`.
    pub at_rest: bool,
    /// Times the geometric guard acted, over the run.
    pub guard_corrections: u64,
    /// Kinetic energy per mass of the held liquid at the end (J/kg): near zero at rest.
    pub final_specific_kinetic_energy_j_per_kg: f64,
    /// How fast the held volume still falls at the end (m³/s), over the last window.
    pub final_drain_m3_per_s: f64,
    /// Of the held volume at the end, that of particles whose centres lie above the
    /// spill level (m³): the layer standing over the crest and liquid left on the
    /// walls above the surface, which the geometric answer has none of.
    pub above_level_m3: f64,
    /// Of that, more than one spacing above the level (m³): liquid on the walls, not
    /// the pool's surface layer.
    pub above_level_by_a_spacing_m3: f64,
    /// Wall-clock time (s).
    pub wall_time_s: f64,
}

/// One angle: its runs and, from two or more spacings, the volume at zero spacing.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TiltAngle {
    /// The angle (degrees).
    pub angle_deg: f64,
    /// The geometric volume below the rim's lowest point (m³).
    pub geometric_m3: f64,
    /// One run per spacing, in the config's order.
    pub runs: Vec<TiltResult>,
    /// The held volume extrapolated to zero spacing, when there are three spacings or
    /// more and the volumes converge.
    pub extrapolated: Option<Extrapolation>,
    /// extrapolated / geometric − 1.
    pub extrapolated_relative_error: Option<f64>,
}

/// All angles.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TiltReport {
    /// The set-up.
    pub config: TiltConfig,
    /// One entry per angle.
    pub angles: Vec<TiltAngle>,
}

/// The held volume extrapolated to zero spacing and the observed order of convergence.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Extrapolation {
    /// V₀ (m³): the held volume at zero spacing.
    pub volume_m3: f64,
    /// p: the held volume goes as V₀ + C sᵖ.
    pub order: f64,
}

/// Richardson extrapolation with the observed order (Roache 1998, "Verification and
/// Validation in Computational Science and Engineering", §5): from the held volumes
/// `(spacing, volume)` at the three finest spacings, V(s) = V₀ + C sᵖ through all three,
/// p solved from (V₁ − V₂)/(V₂ − V₃) = (s₁ᵖ − s₂ᵖ)/(s₂ᵖ − s₃ᵖ). The order is not
/// assumed: the standing layer over the crest suggests 1, the runs show about 2. `None`
/// with fewer than three distinct spacings, or when the volumes do not converge
/// monotonically (an order outside 0.25–8).
pub fn extrapolate_to_zero_spacing(points: &[(f64, f64)]) -> Option<Extrapolation> {
    let mut finest: Vec<(f64, f64)> = points.to_vec();
    finest.sort_by(|a, b| b.0.total_cmp(&a.0));
    finest.dedup_by(|a, b| a.0 == b.0);
    let [(s1, v1), (s2, v2), (s3, v3)] = *finest.get(finest.len().checked_sub(3)?..)? else {
        return None;
    };
    let ratio = (v1 - v2) / (v2 - v3);
    let spread = |p: f64| (s1.powf(p) - s2.powf(p)) / (s2.powf(p) - s3.powf(p));
    let (mut lo, mut hi) = (0.25, 8.0);
    if !ratio.is_finite() || ratio < spread(lo) || ratio > spread(hi) {
        return None;
    }
    // The spread grows with p: bisection.
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if spread(mid) < ratio {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let order = 0.5 * (lo + hi);
    let c = (v2 - v3) / (s2.powf(order) - s3.powf(order));
    Some(Extrapolation {
        volume_m3: v3 - c * s3.powf(order),
        order,
    })
}

/// The scene of one run: the cup, its motion and its water, particles of `spacing_m`.
pub fn scene(angle_deg: f64, spacing_m: Real, config: &TiltConfig) -> Result<Scene> {
    // Full to 1.5 spacings below the rim (the lip is 6 mm below the top of the cavity's
    // hull at most): the cup spills at every angle tried.
    let full_level = 0.094 - 1.5 * spacing_m;
    let full = scene_filled(
        angle_deg,
        spacing_m,
        config,
        &format!("level_m = {full_level}"),
    )?;
    let Some(excess) = config.fill_excess else {
        return Ok(full);
    };
    let solids = full.build_solids()?;
    let Some(cup) = solids.iter().find(|s| s.name == "cup") else {
        return Ok(full);
    };
    let turn = Quat::from_axis_angle(Vec3::Y, (angle_deg as Real).to_radians());
    let volume = (1.0 + excess) * volume_below_rim(cup, turn);
    if volume >= cup.volume_below(full_level) {
        return Ok(full);
    }
    scene_filled(
        angle_deg,
        spacing_m,
        config,
        &format!("volume_m3 = {volume}"),
    )
}

/// The scene of [`scene`] with its fill source's amount (`level_m = …` or `volume_m3 =
/// …`).
fn scene_filled(angle_deg: f64, spacing_m: Real, config: &TiltConfig, fill: &str) -> Result<Scene> {
    let surface_tension = config
        .surface_tension_n_m
        .map(|s| format!("surface_tension_n_m = {s}"))
        .unwrap_or_default();
    let text = format!(
        r#"
name = "tilt-{angle_deg}"
duration_s = {duration}
fps = 10
[liquid]
preset = "water"
[liquid.params]
particle_spacing_m = {s}
{surface_tension}
[[solid]]
name = "cup"
shape = "mesh"
file = "meshes/cup.obj"
position_m = [0.0, 0.0, {lift}]
[solid.motion]
kind = "tilt"
pivot_m = [0.0, 0.0, {lift}]
axis = [0.0, 1.0, 0.0]
angles_deg = [[0.0, 0.0], [{tilt}, {angle_deg}]]
[[source]]
kind = "fill"
solid = "cup"
{fill}
[domain]
half_width_m = 0.3
height_m = 0.3
"#,
        duration = config.tilt_s + config.max_hold_s.max(config.min_hold_s),
        s = spacing_m,
        tilt = config.tilt_s,
        // Turned about the centre of its outside bottom, the cup's base dips up to
        // R sin θ (39 mm at 60°): on the table it would go into the floor and close a
        // wedge on the spilled water there.
        lift = 0.05,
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

/// Runs one angle at one spacing: tilts, holds at least `min_hold_s`, then reads the
/// held volume every `rest_window_s` until it rests or `max_hold_s` has passed.
pub fn run_one(angle_deg: f64, spacing_m: Real, config: &TiltConfig) -> Result<TiltResult> {
    let scene = scene(angle_deg, spacing_m, config)?;
    let started = std::time::Instant::now();
    let mut sim = Simulation::new(scene)?;
    let initial = sim.readout();
    let k = sim.solid_index("cup")?;
    let held_now = |sim: &Simulation| {
        sim.readout()
            .containers
            .iter()
            .find(|c| c.name == "cup")
            .map_or(0.0, |c| c.held_m3)
    };
    let window_s = config.rest_window_s.max(1e-3);
    let min_hold_s = config.min_hold_s.min(config.max_hold_s);
    let mut t = config.tilt_s + (min_hold_s - window_s).max(0.0);
    sim.advance_to(t)?;
    let mut held_before = held_now(&sim);
    let (held, drain, at_rest) = loop {
        let step = window_s.min(config.tilt_s + config.max_hold_s - t);
        t += step;
        sim.advance_to(t)?;
        let held = held_now(&sim);
        let drain = if step > 0.0 {
            (held_before - held) / step
        } else {
            0.0
        };
        let at_rest = drain < config.rest_drain_per_s * held;
        if at_rest || t >= config.tilt_s + config.max_hold_s - 1e-9 {
            break (held, drain, at_rest);
        }
        held_before = held;
    };
    let wall_time_s = started.elapsed().as_secs_f64();
    let cup = &sim.solids()[k];
    let state = sim.solid_states()[k];
    let geometric = volume_below_rim(cup, state.pose.orientation);
    // Heights along the world's z about the cup's origin, as the spill level's.
    let level = spill_height(cup, state.pose.orientation).unwrap_or(Real::INFINITY);
    let p = sim.particles();
    // N m/ρ0, as the read-outs count it.
    let volume_each = initial.total_m3 / initial.total_particles.max(1) as f64;
    let (mut ke, mut mass) = (0.0, 0.0);
    let (mut above, mut above_by_a_spacing) = (0.0, 0.0);
    for i in 0..p.len() {
        if cup.holds(&state, p.position[i]) {
            ke += 0.5 * p.mass_kg as f64 * p.velocity[i].length_squared() as f64;
            mass += p.mass_kg as f64;
            let height = p.position[i].z - state.pose.position_m.z;
            if height > level {
                above += volume_each;
            }
            if height > level + spacing_m {
                above_by_a_spacing += volume_each;
            }
        }
    }
    Ok(TiltResult {
        angle_deg,
        spacing_m,
        particle_count: p.len(),
        initial_m3: initial.total_m3,
        held_m3: held,
        geometric_m3: geometric,
        relative_error: relative(held, geometric),
        hold_s: t - config.tilt_s,
        at_rest,
        guard_corrections: sim.stats().guard_corrections,
        final_specific_kinetic_energy_j_per_kg: ke / mass.max(1e-30),
        final_drain_m3_per_s: drain,
        above_level_m3: above,
        above_level_by_a_spacing_m3: above_by_a_spacing,
        wall_time_s,
    })
}

/// `value / reference − 1`, 0 for an empty reference.
fn relative(value: f64, reference: f64) -> f64 {
    if reference > 0.0 {
        value / reference - 1.0
    } else {
        0.0
    }
}

/// Runs every angle of `config` at every spacing; `progress` hears of each run as it
/// ends.
pub fn run(config: &TiltConfig, progress: &dyn Fn(&TiltResult)) -> Result<TiltReport> {
    let mut angles = Vec::with_capacity(config.angles_deg.len());
    for &angle_deg in &config.angles_deg {
        let mut runs = Vec::with_capacity(config.spacings_m.len());
        for &s in &config.spacings_m {
            let r = run_one(angle_deg, s, config)?;
            progress(&r);
            runs.push(r);
        }
        let geometric_m3 = runs.first().map_or(0.0, |r| r.geometric_m3);
        let points: Vec<(f64, f64)> = runs
            .iter()
            .map(|r| (r.spacing_m as f64, r.held_m3))
            .collect();
        let extrapolated = extrapolate_to_zero_spacing(&points);
        angles.push(TiltAngle {
            angle_deg,
            geometric_m3,
            extrapolated_relative_error: extrapolated.map(|e| relative(e.volume_m3, geometric_m3)),
            extrapolated,
            runs,
        });
    }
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
        let scene = scene(45.0, 0.006, &TiltConfig::quick()).unwrap();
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

    /// V₀ + C sᵖ is recovered from three spacings for p = 1 and 2; fewer spacings, or
    /// volumes that do not converge monotonically, give nothing.
    #[test]
    fn the_extrapolation_finds_the_limit_and_the_order() {
        for order in [1.0, 2.0] {
            let v = |s: f64| 271.3e-6 + 3.0e-3 * s.powf(order);
            let points = [0.004, 0.003, 0.0025, 0.002].map(|s| (s, v(s)));
            let e = extrapolate_to_zero_spacing(&points).unwrap();
            assert!((e.volume_m3 - 271.3e-6).abs() < 1e-12, "{e:?}");
            assert!((e.order - order).abs() < 1e-6, "{e:?}");
        }
        let two = [(0.004, 2.0e-4), (0.003, 1.9e-4)];
        assert_eq!(extrapolate_to_zero_spacing(&two), None);
        let repeated = [(0.004, 2.0e-4), (0.003, 1.9e-4), (0.003, 1.8e-4)];
        assert_eq!(extrapolate_to_zero_spacing(&repeated), None);
        let zigzag = [(0.004, 2.0e-4), (0.003, 1.9e-4), (0.002, 1.95e-4)];
        assert_eq!(extrapolate_to_zero_spacing(&zigzag), None);
    }
}
