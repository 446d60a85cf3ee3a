//! Solids that move: containers carry their liquid, no particle is ever inside a solid's
//! material (recomputed from the motions, not from the simulation's own state), mass is
//! conserved, the read-outs add up, and results do not depend on the thread count.

mod common;

use pour_sph::math::Vec3;
use pour_sph::scene::{Overrides, Scene};
use pour_sph::simulation::Simulation;

/// Two cups of the built-in mesh; `source` filled with `ml` and moved by `motion`.
fn two_cups(spacing: f32, ml: f64, duration: f64, motion: &str) -> Scene {
    two_cups_with("water", spacing, "", ml, duration, motion)
}

/// [`two_cups`] with `preset` and more `[liquid.params]` lines.
fn two_cups_with(
    preset: &str,
    spacing: f32,
    params: &str,
    ml: f64,
    duration: f64,
    motion: &str,
) -> Scene {
    let text = format!(
        r#"
name = "cups"
duration_s = {duration}
fps = 10
[liquid]
preset = "{preset}"
[liquid.params]
particle_spacing_m = {spacing}
{params}
[[solid]]
name = "target"
shape = "mesh"
file = "meshes/cup.obj"
[[solid]]
name = "source"
shape = "mesh"
file = "meshes/cup.obj"
{motion}
[[source]]
kind = "fill"
solid = "source"
volume_ml = {ml}
[domain]
half_width_m = 0.3
height_m = 0.4
"#
    );
    Scene::from_toml_in(&text, "<test>", None, &Overrides::default()).expect("valid scene")
}

/// The cup-to-cup motion, shortened: lift, carry, tilt to 100°.
const POUR: &str = r#"
[solid.motion]
kind = "keyframes"
keys = [
    { time_s = 0.0, position_m = [-0.16, 0.0, 0.0], euler_deg = [0.0, 0.0, 0.0] },
    { time_s = 0.5, position_m = [-0.14, 0.0, 0.15], euler_deg = [0.0, 30.0, 0.0] },
    { time_s = 1.0, position_m = [-0.126, 0.0, 0.212], euler_deg = [0.0, 100.0, 0.0] },
]
"#;

#[test]
fn a_pour_keeps_every_particle_out_of_every_solid_and_the_read_outs_add_up() {
    let scene = two_cups(0.006, 200.0, 1.6, POUR);
    let solids = scene.build_solids().unwrap();
    let mut sim = Simulation::new(scene.clone()).unwrap();
    let n0 = sim.particles().len();
    let mass0 = sim.particles().total_mass();
    assert!(n0 > 500, "{n0} particles");
    let mut worst = f32::INFINITY;
    let mut moved_into_target = 0;
    for frame in 0..=16 {
        let t = frame as f64 * 0.1;
        sim.advance_to(t).unwrap();
        // The solids where their motions put them at t, recomputed here.
        let states: Vec<_> = solids.iter().map(|s| s.state_at(t)).collect();
        for &x in &sim.particles().position {
            let d = pour_sph::simulation::solid_distance(&solids, &states, x);
            worst = worst.min(d);
        }
        let r = sim.readout();
        assert_eq!(sim.particles().len(), n0, "particles lost at t = {t}");
        assert!((sim.particles().total_mass() - mass0).abs() < 1e-9 * mass0);
        let held: usize = r.containers.iter().map(|c| c.held_particles).sum();
        assert_eq!(
            held + r.airborne_particles + r.spilled_particles,
            r.total_particles,
            "t = {t}"
        );
        let m3: f64 = r.containers.iter().map(|c| c.held_m3).sum();
        assert!((m3 + r.airborne_m3 + r.spilled_m3 - r.total_m3).abs() < 1e-12);
        moved_into_target = r.containers[0].held_particles;
    }
    assert!(
        worst > -1e-5,
        "a particle is {worst} m inside a solid's material"
    );
    assert!(
        moved_into_target > n0 / 10,
        "only {moved_into_target} of {n0} particles reached the target cup"
    );
    // The walls held the liquid by themselves: the guard is a safety net.
    let share = sim.stats().guard_corrections as f64 / (sim.stats().steps as f64 * n0 as f64);
    assert!(share < 1e-3, "the guard acted on {share} of particle-steps");
}

#[test]
fn a_moving_cup_carries_its_liquid() {
    let carry = r#"
[solid.motion]
kind = "keyframes"
keys = [
    { time_s = 0.0, position_m = [-0.16, 0.0, 0.0] },
    { time_s = 1.0, position_m = [-0.16, 0.12, 0.05] },
]
"#;
    let scene = two_cups(0.006, 200.0, 1.5, carry);
    let mut sim = Simulation::new(scene).unwrap();
    let mean_y = |sim: &Simulation| {
        let p = &sim.particles().position;
        p.iter().map(|x| x.y as f64).sum::<f64>() / p.len() as f64
    };
    let y0 = mean_y(&sim);
    sim.advance_to(1.5).unwrap();
    let r = sim.readout();
    let held = r.containers[1].held_particles;
    assert_eq!(r.containers[1].name, "source");
    assert!(
        held as f64 >= 0.98 * r.total_particles as f64,
        "the cup kept {held} of {}",
        r.total_particles
    );
    let dy = mean_y(&sim) - y0;
    assert!(
        (dy - 0.12).abs() < 0.01,
        "the liquid moved {dy} m, the cup 0.12 m"
    );
}

#[test]
fn the_same_bytes_for_one_and_two_threads_with_moving_solids() {
    let run = |threads: usize| {
        let scene = two_cups(0.008, 150.0, 0.6, POUR);
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                let mut sim = Simulation::new(scene).unwrap();
                sim.advance_to(0.6).unwrap();
                sim.particles()
                    .position
                    .iter()
                    .flat_map(|x| x.to_array().map(f32::to_bits))
                    .collect::<Vec<u32>>()
            })
    };
    assert_eq!(run(1), run(2));
}

/// The fluid pairs kept as indices, their gradients recomputed in every pass, give a
/// pour the same bytes as pairs stored with their gradients (DFSPH with surface tension,
/// and the explicit Tait step, which runs the same passes).
#[test]
fn pairs_kept_as_indices_give_the_same_bytes() {
    let run = |preset: &str, storage: &str, duration: f64| {
        let params = format!("pair_storage = \"{storage}\"");
        let scene = two_cups_with(preset, 0.008, &params, 150.0, duration, POUR);
        let mut sim = Simulation::new(scene).unwrap();
        sim.advance_to(duration).unwrap();
        let p = sim.particles();
        p.position
            .iter()
            .chain(&p.velocity)
            .flat_map(|x| x.to_array().map(f32::to_bits))
            .chain(p.pressure.iter().map(|x| x.to_bits()))
            .collect::<Vec<u32>>()
    };
    for (preset, duration) in [("water", 0.6), ("water-wcsph", 0.1)] {
        let stored = run(preset, "gradients", duration);
        assert!(!stored.is_empty());
        assert!(
            stored == run(preset, "indices", duration),
            "{preset}: the runs differ"
        );
    }
}

/// `min_divergence_iterations` = 1 (SPlisHSPlasH's minimum) lets the divergence-free
/// solve stop after one iteration where that meets its tolerance; the default, 2, runs
/// two on every step.
#[test]
fn the_divergence_free_solve_runs_its_minimum_of_iterations() {
    let iterations = |params: &str| {
        let scene = two_cups_with("water", 0.008, params, 150.0, 0.3, POUR);
        let mut sim = Simulation::new(scene).unwrap();
        sim.advance_to(0.3).unwrap();
        let stats = sim.stats();
        (stats.steps, stats.solver.divergence_iterations_total)
    };
    let (steps, total) = iterations("");
    assert!(steps > 10 && total >= 2 * steps, "{total} in {steps} steps");
    let (steps, total) = iterations("min_divergence_iterations = 1");
    assert!(
        total >= steps && total < 2 * steps,
        "{total} in {steps} steps"
    );
}

#[test]
fn a_fill_source_puts_the_volume_at_rest_in_the_cavity() {
    let beside = r#"
[solid.motion]
kind = "keyframes"
keys = [{ time_s = 0.0, position_m = [-0.16, 0.0, 0.0] }]
"#;
    let scene = two_cups(0.006, 200.0, 0.1, beside);
    let sim = Simulation::new(scene).unwrap();
    let p = sim.particles();
    let s = 0.006f64;
    // 200 mL at rest spacing, to within one particle.
    let volume = p.len() as f64 * s.powi(3);
    assert!((volume - 200e-6).abs() <= s.powi(3), "{volume} m³");
    assert!(p.velocity.iter().all(|v| *v == Vec3::ZERO));
    let r = sim.readout();
    assert_eq!(r.containers[1].held_particles, p.len());
    // The fill height read out is the geometry's for that volume.
    assert!(r.containers[1].fill_height_m > 0.0);
}

/// Found in review: a fill took only its own container's material into account, so a
/// cup standing through another's cavity was filled through its wall, and the settling
/// threw the liquid out of it at 3 m/s.
#[test]
fn a_fill_goes_round_the_material_of_other_solids() {
    let s = 0.006;
    let through = r#"
[solid.motion]
kind = "keyframes"
keys = [{ time_s = 0.0, position_m = [0.05, 0.0, 0.0] }]
"#;
    let apart = r#"
[solid.motion]
kind = "keyframes"
keys = [{ time_s = 0.0, position_m = [0.2, 0.0, 0.0] }]
"#;
    let room = |motion: &str| {
        let scene = two_cups(s, 150.0, 0.1, motion);
        let solids = scene.build_solids().unwrap();
        let source = solids.iter().position(|x| x.name == "source").unwrap();
        let points = pour_sph::emitter::fill_positions(&solids, source, usize::MAX, s);
        let states: Vec<_> = solids.iter().map(|x| x.state_at(0.0)).collect();
        for x in &points {
            let d = pour_sph::simulation::solid_distance(&solids, &states, *x);
            assert!(d >= 0.499 * s, "a fill point {d} m from a solid's material");
        }
        points.len()
    };
    let (overlapped, alone) = (room(through), room(apart));
    assert!(
        overlapped < alone,
        "the other cup's wall takes no room: {overlapped} of {alone} points"
    );
    // Filled and settled, nothing is thrown: the first step from rest stays slow.
    let sim = Simulation::new(two_cups(s, 150.0, 0.1, through)).unwrap();
    let first = sim.settling().first_speed_m_s;
    assert!(first < 0.5, "the first settling step reached {first} m/s");
}

#[test]
fn a_mesh_that_is_not_closed_is_refused_with_the_file_and_an_edge() {
    let dir = tempfile::tempdir().unwrap();
    // A cube with its top missing (10 triangles).
    let obj = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n\
               f 1 3 2\nf 1 4 3\nf 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n";
    let mesh = dir.path().join("open.obj");
    std::fs::write(&mesh, obj).unwrap();
    let text = r#"
[liquid]
preset = "water"
[[solid]]
name = "box"
shape = "mesh"
file = "open.obj"
scale = 0.5
[[source]]
kind = "block"
center_m = [0.25, 0.25, 0.8]
count = 8
"#;
    let scene_path = dir.path().join("scene.toml");
    std::fs::write(&scene_path, text).unwrap();
    let e = Scene::from_file(&scene_path, &Overrides::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("open.obj"), "{e}");
    assert!(e.contains("solid[0].file"), "{e}");
    assert!(e.contains("edge"), "{e}");
}

#[test]
fn the_paper_preset_holds_liquid_in_a_mesh_cup() {
    use pour_sph::preset::Preset;
    use pour_sph::validation::fill;
    // The cup's wall (1.6 cm at ×4) is thinner than the reach of its fixed particles: the
    // far side's lining reached through it, and three quarters of the liquid were
    // pushed out (492 of 2000 held, the guard acting on 74 % of particle-steps).
    let r = fill::run_one(
        fill::MESH_CUP,
        &fill::FillConfig {
            preset: Preset::Paper,
            particles: 600,
            duration_s: 2.5,
        },
    )
    .unwrap();
    assert!(r.held >= 594, "{r:?}");
    assert_eq!(r.particles_in_wall, 0, "{r:?}");
    assert!(r.guard_corrections_per_particle_step < 1e-3, "{r:?}");
}

#[test]
fn the_paper_preset_holds_liquid_in_a_cup_at_its_real_size() {
    // The drinking cup at 1× (4 mm walls, 8 cm inside) with `paper` particles of 4 mm.
    // With the lining of the paper's 27 mm particles (15 mm fixed particles) it reached
    // a third of the way across the cavity, and with the paper's wall penalty the floor
    // layer under 15 layers sank through it: 36 % of the liquid was held.
    // `particle_spacing_m` scales the paper's model (`PaperParams::at_spacing`).
    let scene = common::filled_cup("paper", 0.004, 150.0, 0.5);
    let lining = scene.linings()[0];
    assert!(
        (lining.radius_m - 0.015 * 0.004 / 0.0271).abs() < 1e-4,
        "{lining:?}"
    );
    let mut sim = Simulation::new(scene).unwrap();
    sim.advance_to(0.5).unwrap();
    let r = sim.readout();
    let stats = sim.stats();
    assert_eq!(r.containers[0].held_particles, r.total_particles, "{r:?}");
    let particle_steps = stats.steps as f64 * r.total_particles as f64;
    assert!(
        (stats.guard_corrections as f64) < 1e-3 * particle_steps,
        "guard {} of {particle_steps} particle-steps",
        stats.guard_corrections
    );
}

#[test]
fn the_paper_preset_holds_liquid_in_a_glass_thinner_than_its_linings() {
    // `wine-pour`'s glass: 3 mm of wall against fixed particles of 2.2 mm radius at
    // 4 mm particles. It was refused under `paper` (walls had to be two radii thick),
    // a rule the penalty walls no longer need: they take only the fixed particles on
    // the liquid's side of the wall.
    let preset = Overrides {
        preset: Some(pour_sph::preset::Preset::Paper),
        ..Overrides::default()
    };
    Scene::built_in("wine-pour", &preset).expect("wine-pour builds under paper");
    let text = r#"
name = "glass"
duration_s = 0.5
fps = 10
[liquid]
preset = "paper"
[liquid.params]
particle_spacing_m = 0.004
[[solid]]
name = "glass"
shape = "glass"
radius_m = 0.04
height_m = 0.1
wall_thickness_m = 0.003
[[source]]
kind = "fill"
solid = "glass"
volume_ml = 150.0
[domain]
half_width_m = 0.15
height_m = 0.2
"#;
    let scene = Scene::from_toml_in(text, "<test>", None, &Overrides::default()).unwrap();
    assert!(2.0 * scene.linings()[0].radius_m > 0.003);
    let mut sim = Simulation::new(scene).unwrap();
    sim.advance_to(0.5).unwrap();
    let r = sim.readout();
    assert_eq!(r.containers[0].held_particles, r.total_particles, "{r:?}");
    let (solid, state) = (&sim.solids()[0], sim.solid_states()[0]);
    let in_wall = sim
        .particles()
        .position
        .iter()
        .filter(|&&x| solid.shape.material_sdf(state.pose.to_local(x)) < 0.0)
        .count();
    assert_eq!(in_wall, 0);
}

#[test]
fn the_guard_never_puts_a_particle_through_a_thin_wall() {
    // The cup's wall is 4 mm thick (inner radius 41 mm, outer 45 mm). A step that takes
    // a particle from the cavity past the wall's middle must not leave it outside.
    let scene = two_cups(0.006, 50.0, 0.1, "");
    let solids = scene.build_solids().unwrap();
    let cup = solids.iter().position(|s| s.name == "target").unwrap();
    let solids = &solids[cup..=cup];
    let states: Vec<_> = solids.iter().map(|s| s.state_at(0.0)).collect();
    for (x_prev, x_new) in [
        (0.0405, 0.0435),
        (0.0400, 0.0446),
        (0.0455, 0.0425), // from outside, into the wall past its middle: stays outside
    ] {
        let before = Vec3::new(x_prev, 0.0, 0.05);
        let mut x = Vec3::new(x_new, 0.0, 0.05);
        let mut v = Vec3::new(if x_new > x_prev { 1.0 } else { -1.0 }, 0.0, 0.0);
        assert!(pour_sph::boundary::confine(
            solids, &states, before, &mut x, &mut v
        ));
        let d = pour_sph::simulation::solid_distance(solids, &states, x);
        assert!(d >= -1e-6, "{x} is {d} m in the wall");
        let r = x.truncate().length();
        if x_prev < 0.043 {
            assert!(r < 0.0412, "put through the wall, at r = {r} m");
        } else {
            assert!(r > 0.0448, "put through the wall, at r = {r} m");
        }
        assert!(
            v.x.abs() < 1e-6,
            "the velocity into the wall is removed: {v}"
        );
    }
}

/// A box plunged fast into water at rest: every step is short enough that the box
/// moves less than the Courant number times a particle spacing, as the particles
/// themselves do (before, the step only heeded the particles' speeds: the box's first
/// steps into the still water were up to 5 ms, several millimetres each at 2.6 m/s), and
/// no particle is ever inside it.
#[test]
fn a_fast_solid_shortens_the_step() {
    let spacing = 0.01;
    let text = format!(
        r#"
name = "paddle"
duration_s = 0.2
fps = 10
[liquid]
preset = "water"
[liquid.params]
particle_spacing_m = {spacing}
[[solid]]
name = "tank"
shape = "cube"
width_m = 0.24
height_m = 0.12
wall_thickness_m = 0.01
[[solid]]
name = "paddle"
shape = "cube"
width_m = 0.04
height_m = 0.04
wall_thickness_m = 0.01
container = false
[solid.motion]
kind = "keyframes"
keys = [
    {{ time_s = 0.0, position_m = [0.0, 0.0, 0.1] }},
    {{ time_s = 0.05, position_m = [0.0, 0.0, 0.1] }},
    {{ time_s = 0.09, position_m = [0.0, 0.0, 0.03] }},
]
[[source]]
kind = "fill"
solid = "tank"
level_m = 0.06
[domain]
half_width_m = 0.3
height_m = 0.3
"#
    );
    // A fixed step that lets the box jump 10 mm is refused, naming the field and the
    // solid.
    let fixed = text.replace("fps = 10", "fps = 10\ntime_step_s = 0.004");
    let e = Scene::from_toml_in(&fixed, "<test>", None, &Overrides::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("time_step_s") && e.contains("`paddle`"), "{e}");
    // The same plunge, 20 ms long after a 5 s hold in a 10 s run: it falls between
    // even samples of the motion (39 ms apart), and is still found.
    let late = fixed
        .replace("duration_s = 0.2", "duration_s = 10.0")
        .replace("time_s = 0.05,", "time_s = 5.0,")
        .replace("time_s = 0.09,", "time_s = 5.02,");
    assert!(late.contains("time_s = 5.02"));
    let e = Scene::from_toml_in(&late, "<test>", None, &Overrides::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("time_step_s") && e.contains("`paddle`"), "{e}");
    let scene = Scene::from_toml_in(&text, "<test>", None, &Overrides::default()).unwrap();
    let solids = scene.build_solids().unwrap();
    let paddle = &solids[1];
    let mut sim = Simulation::new(scene.clone()).unwrap();
    let n0 = sim.particles().len();
    assert!(n0 > 500, "{n0} particles");
    let (mut fastest, mut worst) = (0.0f32, f32::INFINITY);
    while sim.time_s() < 0.12 {
        let t0 = sim.time_s();
        let speed = paddle.state_at(t0).max_material_speed_m_s();
        sim.step(0.2).unwrap();
        let dt = (sim.time_s() - t0) as f32;
        fastest = fastest.max(speed);
        assert!(
            speed * dt <= 0.4 * spacing * 1.001,
            "at t = {t0:.4} s the paddle moves at {speed} m/s, {} mm in a step of {dt} s",
            speed * dt * 1e3
        );
        let states: Vec<_> = solids.iter().map(|s| s.state_at(sim.time_s())).collect();
        for &x in &sim.particles().position {
            let d = pour_sph::simulation::solid_distance(&solids, &states, x);
            worst = worst.min(d);
        }
    }
    assert!(fastest > 2.0, "the paddle's top speed {fastest} m/s");
    assert!(worst > -1e-5, "a particle is {worst} m inside a solid");
    assert_eq!(sim.particles().len(), n0);
}
