//! Each built-in scene run to rest: particles and mass kept, nothing inside a wall or
//! below the floor, everything that did not spill in the vessel, motion settled.

mod common;

use pour_sph::scene::{Overrides, Scene};
use pour_sph::simulation::{SETTLE_MIN_STEPS, SETTLED_SPEED_M_S, Settling, Simulation};
use pour_sph::surface::{SurfaceParams, reconstruct_surface};

/// How far the enclosed volume of the resting liquid's mesh may be from Σ m/ρ_i. The
/// paper liquid rests only three or four particles deep, and the poly6 density of its
/// surface particles is low, so Σ m/ρ_i overstates its volume: measured ratios 0.84-0.87.
const SURFACE_VOLUME_TOLERANCE: f64 = 0.2;

const REST_S: f64 = 8.0;

/// The surface of the liquid at rest: closed, and enclosing the particles' volume.
fn check_surface(name: &str, sim: &Simulation) {
    let (scene, p) = (sim.scene(), sim.particles());
    let params = SurfaceParams::new(scene.liquid.params.particle_radius_m());
    let solid = |x: pour_sph::math::Vec3| sim.solid_distance(x);
    let mesh = reconstruct_surface(&p.position, &params, Some(&solid)).unwrap();
    assert!(
        mesh.is_closed_manifold(),
        "{name}: mesh not closed: {:?}",
        mesh.edge_defects()
    );
    let particle_volume: f64 = p
        .density
        .iter()
        .map(|&rho| p.mass_kg as f64 / rho as f64)
        .sum();
    let ratio = mesh.volume() / particle_volume;
    eprintln!(
        "{name}: mesh volume {:.5} m³, particles N·m/ρ {particle_volume:.5} m³, ratio {ratio:.3}, {} triangles, {} components",
        mesh.volume(),
        mesh.triangles.len(),
        mesh.connected_components()
    );
    assert!(
        (ratio - 1.0).abs() < SURFACE_VOLUME_TOLERANCE,
        "{name}: mesh volume / particle volume = {ratio:.3}"
    );
    // Nothing of the surface is inside the wall or below the floor.
    let worst = mesh
        .vertices
        .iter()
        .map(|&v| sim.solid_distance(v))
        .fold(f32::INFINITY, f32::min);
    assert!(
        worst > -0.25 * params.cell_size_m,
        "{name}: a surface vertex is {worst} m inside a wall"
    );
}

fn run_to_rest(name: &str) {
    let overrides = Overrides {
        duration_s: Some(REST_S),
        ..Default::default()
    };
    let scene = Scene::built_in(name, &overrides).unwrap();
    let vessel = scene.vessel().expect("one vessel");
    let n = scene.particle_count();
    let mut sim = Simulation::new(scene.clone()).unwrap();
    let mut peak_ke: f64 = 0.0;
    // Containment is checked at every frame, not only at the end.
    for frame in 1..=(REST_S as usize * 25) {
        sim.advance_to(frame as f64 / 25.0)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        peak_ke = peak_ke.max(sim.particles().kinetic_energy());
        for &x in &sim.particles().position {
            assert!(
                !vessel.in_wall(x),
                "{name}: a particle at {x:?} is inside the wall (frame {frame})"
            );
            assert!(
                x.z >= vessel.outer_bottom_z(),
                "{name}: a particle at {x:?} is below the floor"
            );
        }
    }
    let p = sim.particles();
    assert_eq!(p.len(), n, "{name}: particle count changed");
    assert_eq!(
        p.total_mass(),
        n as f64 * p.mass_kg as f64,
        "{name}: mass changed"
    );
    for &x in &p.position {
        assert!(x.is_finite());
        // Inside the vessel, or spilled: outside the outer wall or above the rim.
        let spilled = vessel.cavity_sdf(x) >= vessel.wall_thickness_m || x.z > vessel.rim_z();
        assert!(
            vessel.holds(x) || spilled,
            "{name}: particle at {x:?} is neither in the vessel nor spilled"
        );
    }
    let held = p.position.iter().filter(|&&x| vessel.holds(x)).count();
    assert!(
        held >= n * 98 / 100,
        "{name}: only {held} of {n} particles ended in the vessel"
    );
    // Settled: the kinetic energy is down to 2 % of its peak, the rms speed below
    // 15 cm/s. (In the bowl the soft paper liquid keeps a slow slosh, v_rms ≈ 0.1 m/s,
    // for several seconds; in the other vessels it is below 5 cm/s by 8 s.)
    let ke = p.kinetic_energy();
    let v_rms = (2.0 * ke / p.total_mass()).sqrt();
    assert!(
        ke < 0.02 * peak_ke && v_rms < 0.15,
        "{name}: not at rest after {REST_S} s: KE {ke:.3} J of peak {peak_ke:.3} J, v_rms = {v_rms:.3} m/s"
    );
    check_surface(name, &sim);
    // The paper's liquid compresses a lot (K = 1.5), but it stays a liquid.
    let max_rho = p.density.iter().copied().fold(0.0f32, f32::max);
    assert!(
        max_rho < 6000.0 && p.density.iter().all(|&d| d > 100.0),
        "{name}: ρ max {max_rho}"
    );
}

#[test]
fn glass_comes_to_rest() {
    run_to_rest("glass");
}

#[test]
fn bowl_comes_to_rest() {
    run_to_rest("bowl");
}

#[test]
fn cube_comes_to_rest() {
    run_to_rest("cube");
}

#[test]
fn trapezoid_comes_to_rest() {
    run_to_rest("trapezoid");
}

#[test]
fn liquid_rests_against_the_walls_not_off_them() {
    // The lowest particles rest about one particle radius above the inner bottom, not a
    // fixed-particle diameter above it: the lining sits inside the wall.
    let overrides = Overrides {
        duration_s: Some(3.0),
        ..Default::default()
    };
    let scene = Scene::built_in("cube", &overrides).unwrap();
    let vessel = scene.vessel().expect("one vessel");
    let r = scene.liquid.params.particle_radius_m();
    let mut sim = Simulation::new(scene).unwrap();
    sim.advance_to(3.0).unwrap();
    let lowest = sim
        .particles()
        .position
        .iter()
        .map(|x| x.z)
        .fold(f32::INFINITY, f32::min);
    let gap = lowest - vessel.inner_bottom_z();
    assert!(
        gap > 0.0 && gap < 1.5 * r,
        "lowest particle {gap} m above the inner bottom (r = {r})"
    );
}

#[test]
fn paper_block_search_runs_and_reports_its_errors() {
    let overrides = Overrides {
        duration_s: Some(1.0),
        neighbors: Some(pour_sph::neighbors::NeighborMethod::PaperBlock),
        ..Default::default()
    };
    let scene = Scene::built_in("cube", &overrides).unwrap();
    let mut sim = Simulation::new(scene).unwrap();
    sim.advance_to(1.0).unwrap();
    let stats = sim.neighbor_stats();
    assert!(stats.missed_pairs > 0 && stats.exact_pairs > stats.missed_pairs);
    assert_eq!(sim.particles().len(), 2000);
}

#[test]
fn frames_are_written_by_particle_id_after_reordering() {
    let overrides = Overrides {
        duration_s: Some(0.2),
        ..Default::default()
    };
    let scene = Scene::built_in("cube", &overrides).unwrap();
    let mut sim = Simulation::new(scene).unwrap();
    sim.advance_to(0.2).unwrap();
    let p = sim.particles();
    let moved =
        p.id.iter()
            .enumerate()
            .filter(|&(s, &id)| s as u32 != id)
            .count();
    assert!(moved > 0, "the particles were never reordered in memory");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("f.ply");
    pour_sph::io::write_particle_frame(&path, p, 0.0).unwrap();
    let frame = pour_sph::io::read_particle_frame(&path).unwrap();
    for (slot, &id) in p.id.iter().enumerate() {
        assert_eq!(frame.position[id as usize], p.position[slot]);
        assert_eq!(frame.velocity[id as usize], p.velocity[slot]);
    }
}

#[test]
fn small_particles_with_surface_tension_stay_at_rest() {
    // `water` at 3 mm in the drinking cup: with the presets' 5 ms step the surface
    // tension pumped the liquid up (bulk density 1.36 ρ0 and 7 cm/s after 1 s); the
    // capillary limit (3.85 ms here) keeps it at rest.
    let scene = common::filled_cup("water", 0.003, 150.0, 1.0);
    let pour_sph::preset::LiquidModel::Dfsph(params) = scene.liquid.params else {
        panic!("water is DFSPH");
    };
    let limit = params.capillary_time_step_s();
    assert!(
        (limit - 0.5 * (1000.0 * 0.003f64.powi(3) / (2.0 * std::f64::consts::PI * 0.0728)).sqrt())
            .abs()
            < 1e-5
    );
    let mut sim = Simulation::new(scene).unwrap();
    sim.advance_to(1.0).unwrap();
    assert!(sim.stats().max_time_step_s <= limit + 1e-9);
    let p = sim.particles();
    let top = p.position.iter().map(|x| x.z).fold(f32::MIN, f32::max);
    // Below the surface layers, where every particle has its neighbours.
    let bulk = (0..p.len()).filter(|&i| p.position[i].z < top - 0.009);
    let max_rho = bulk.map(|i| p.density[i]).fold(0.0, f32::max);
    let mean_speed = p.velocity.iter().map(|v| v.length() as f64).sum::<f64>() / p.len() as f64;
    assert!(max_rho < 1020.0, "bulk density up to {max_rho} kg/m³");
    assert!(mean_speed < 0.03, "mean speed {mean_speed} m/s at rest");
}

/// The fastest speed (m/s) and the highest density (kg/m³) in the first 0.25 s of
/// `volume_ml` of water (σ = 0) at `spacing_m` filled at rest into the solid
/// `container` (its TOML lines, placed 5 cm over the floor), and how it settled; the
/// scene's files are looked up in the crate's `scenes/`.
fn filled_at_rest(container: &str, spacing_m: f32, volume_ml: f32) -> (Settling, usize, f32, f32) {
    let text = format!(
        r#"
name = "filled-at-rest"
duration_s = 0.25
[liquid]
preset = "water"
[liquid.params]
particle_spacing_m = {spacing_m}
surface_tension_n_m = 0.0
[[solid]]
name = "container"
{container}
position_m = [0.0, 0.0, 0.05]
[[source]]
kind = "fill"
solid = "container"
volume_ml = {volume_ml}
[domain]
half_width_m = 0.2
height_m = 0.3
"#
    );
    let scenes = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let scene =
        Scene::from_toml_in(&text, "filled.toml", Some(&scenes), &Overrides::default()).unwrap();
    let mut sim = Simulation::new(scene).unwrap();
    let settling = sim.settling();
    // The clock and the figures start after the settling.
    assert_eq!(sim.time_s(), 0.0);
    assert_eq!(sim.stats().steps, 0);
    let n = sim.particles().len();
    let (mut fastest, mut densest): (f32, f32) = (0.0, 0.0);
    while sim.time_s() < 0.25 - 1e-12 {
        sim.step(0.25).unwrap();
        let p = sim.particles();
        fastest = fastest.max(p.max_speed());
        densest = densest.max(p.density.iter().copied().fold(0.0, f32::max));
    }
    assert_eq!(sim.particles().len(), n);
    (settling, n, fastest, densest)
}

/// A glass (a cylinder on a hemisphere) filled at rest with 4 mm particles stays at
/// rest. With the CFL floor at √0.1 m/s (5 ms steps) it never settled (0.42 m/s after
/// 0.5 s of settling, then 0.62 m/s and particles at 1.6 ρ0); at 2√0.1 m/s (2.53 ms)
/// but not settled, its first rearrangement reached 0.49 m/s. Both: 0.065 m/s at
/// most, the densest particle at 1.005 ρ0.
#[test]
fn a_glass_filled_at_rest_stays_at_rest() {
    let glass = "shape = \"glass\"\nradius_m = 0.041\nheight_m = 0.094\nwall_thickness_m = 0.004";
    let (settling, n, fastest, densest) = filled_at_rest(glass, 0.004, 339.0);
    assert!(settling.steps > 10, "{settling:?}");
    assert!(settling.last_speed_m_s < 0.05, "{settling:?}");
    assert_eq!(n, 5297);
    assert!(fastest < 0.15, "{fastest} m/s in a glass at rest");
    assert!(densest < 1020.0, "densest particle {densest} kg/m³");
}

/// A mesh cup filled with 60 mL of 3 mm particles: the first settling step leaves the
/// fastest at 0.0187 m/s (0.8 g Δt is 0.015 m/s), under the settled speed, so the
/// settling stopped there and the liquid then rearranged by itself (0.38 m/s; 339 mL:
/// 0.6 m/s within 0.03 s). The speed test starts at the 25th step; settled, 0.095 m/s
/// at most.
#[test]
fn a_mesh_cup_filled_at_rest_settles_past_its_first_step() {
    let cup = "shape = \"mesh\"\nfile = \"meshes/cup.obj\"";
    let (settling, n, fastest, densest) = filled_at_rest(cup, 0.003, 60.0);
    assert!(settling.first_speed_m_s < SETTLED_SPEED_M_S, "{settling:?}");
    assert!(settling.steps >= SETTLE_MIN_STEPS, "{settling:?}");
    assert!(settling.last_speed_m_s < SETTLED_SPEED_M_S, "{settling:?}");
    assert_eq!(n, 2222);
    assert!(fastest < 0.15, "{fastest} m/s in a cup at rest");
    assert!(densest < 1020.0, "densest particle {densest} kg/m³");
}

#[test]
fn fine_particles_at_rest_take_steps_that_follow_their_size() {
    // The tilt validation's cup at 2 mm without surface tension: with the CFL step at
    // its 5 ms cap while the water stood still, the first settling blew up within
    // 0.06 s (a particle at 12.9 m/s); the floor speed of the CFL step (2√0.1 m/s, so
    // that the step at rest is SPlisHSPlasH's) keeps the steps at 0.4 s / 0.632 m/s =
    // 1.26 ms, and the fill settles before time zero.
    use pour_sph::validation::tilt::{TiltConfig, scene};
    let config = TiltConfig {
        spacings_m: vec![0.002],
        angles_deg: vec![60.0],
        ..TiltConfig::full()
    };
    let mut sim = Simulation::new(scene(60.0, 0.002, &config).unwrap()).unwrap();
    let mut fastest: f32 = 0.0;
    while sim.time_s() < 0.1 - 1e-12 {
        sim.step(0.1).unwrap();
        fastest = fastest.max(sim.particles().max_speed());
    }
    // Without the floor 2–13 m/s by 0.06 s; with the floor at √0.1 m/s and no settling
    // 0.6 m/s at most, the wave of the fill's first rearrangement.
    assert!(fastest < 1.0, "{fastest} m/s in a cup at rest");
    assert!(sim.stats().max_time_step_s <= 0.4 * 0.002 / 0.4f64.sqrt() + 1e-6);
}
