//! The DFSPH presets: every built-in scene runs with `water`, nothing passes through a
//! wall, the constant-density solve meets its tolerance, and iteration counts are kept.

use pour_sph::preset::Preset;
use pour_sph::scene::{Overrides, Scene};
use pour_sph::simulation::Simulation;
use pour_sph::summary::RunSummary;

fn run(name: &str, preset: Preset, particles: usize, duration_s: f64) -> Simulation {
    let overrides = Overrides {
        particles: Some(particles),
        duration_s: Some(duration_s),
        preset: Some(preset),
        ..Default::default()
    };
    let scene = Scene::built_in(name, &overrides).unwrap();
    let vessel = scene.vessel().expect("one vessel");
    let mut sim = Simulation::new(scene).unwrap();
    for frame in 1..=(duration_s * 25.0).round() as usize {
        sim.advance_to(frame as f64 / 25.0)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        for &x in &sim.particles().position {
            assert!(
                !vessel.in_wall(x),
                "{name}: a particle at {x:?} is inside the wall"
            );
            assert!(
                x.z >= vessel.outer_bottom_z(),
                "{name}: below the floor: {x:?}"
            );
        }
    }
    sim
}

#[test]
fn every_built_in_scene_runs_with_water() {
    for name in ["glass", "bowl", "cube", "trapezoid"] {
        let mut sim = run(name, Preset::Water, 400, 1.2);
        let stats = sim.stats();
        assert!(stats.steps > 0);
        let s = stats.solver;
        assert!(
            s.density_iterations_total >= 2 * stats.steps,
            "{name}: {s:?}"
        );
        // Both solves run their minimum of 2 iterations at least.
        assert!(
            s.divergence_iterations_total >= 2 * stats.steps,
            "{name}: {s:?}"
        );
        assert!(
            s.max_density_error_after_solve <= 0.001 + 1e-6 || s.density_solves_at_limit > 0,
            "{name}: the solve stopped above its tolerance without reaching its limit: {s:?}"
        );
        assert_eq!(s.density_solves_at_limit, 0, "{name}: {s:?}");
        let summary = RunSummary::of(&mut sim, 1, 0.0);
        assert!(summary.density_map_nodes > 1000, "{name}");
        assert!(summary.density_iterations_mean >= 2.0, "{name}");
        assert_eq!(summary.particles_in_wall, 0, "{name}");
        let json = serde_json::to_string(&summary).unwrap();
        assert!(json.contains("\"density_iterations_total\""), "{name}");
    }
}

#[test]
fn every_built_in_scene_runs_with_the_tait_equation() {
    for name in ["glass", "bowl", "cube", "trapezoid"] {
        let mut sim = run(name, Preset::WaterWcsph, 300, 0.8);
        let stats = sim.stats();
        let p = sim.scene().liquid.params.dfsph().copied().unwrap();
        // Explicit: no iterations, and steps within the sound speed's Courant limit.
        assert_eq!(stats.solver.density_iterations_total, 0, "{name}");
        assert!(
            stats.max_time_step_s
                <= (p.courant_number * p.particle_spacing_m / p.sound_speed_m_s) as f64 + 1e-9,
            "{name}: {stats:?}"
        );
        // c = 40 m/s keeps the liquid within a few percent of ρ0 on average, impacts
        // included (a flipped pressure sign collapses it).
        assert!(
            stats.solver.max_density_error_after_solve < 0.05,
            "{name}: {stats:?}"
        );
        let summary = RunSummary::of(&mut sim, 1, 0.0);
        assert_eq!(summary.particles_in_wall, 0, "{name}");
        assert!(summary.density_map_nodes > 1000, "{name}");
    }
}

#[test]
fn water_and_wine_differ_where_they_really_differ() {
    let (water, wine) = (Preset::Water.defaults(), Preset::Wine.defaults());
    let (w, v) = (water.dfsph().unwrap(), wine.dfsph().unwrap());
    assert_eq!(w.rest_density_kg_m3, 998.2);
    assert!(v.rest_density_kg_m3 < w.rest_density_kg_m3);
    assert!(v.kinematic_viscosity_m2_s > w.kinematic_viscosity_m2_s);
    assert!(v.surface_tension_n_m < w.surface_tension_n_m);
    assert_eq!(w.particle_mass_kg(), 998.2 * 0.02f32.powi(3));
    let sim = run("cube", Preset::Wine, 200, 0.4);
    assert!((sim.particles().mass_kg - v.particle_mass_kg()).abs() < 1e-9);
}

#[test]
fn the_paper_preset_is_unchanged_by_the_new_presets() {
    let scene = Scene::built_in("cube", &Overrides::default()).unwrap();
    let p = scene
        .liquid
        .params
        .paper()
        .expect("the cube scene is the paper preset");
    assert_eq!(*p, pour_sph::preset::PaperParams::default());
}

#[test]
fn liquid_params_are_checked_against_the_chosen_preset() {
    let base = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenes/cube.toml"
    ))
    .unwrap()
    .replace("preset = \"paper\"", "preset = \"water\"");
    let ok = format!("{base}\n[liquid.params]\nparticle_spacing_m = 0.03\n");
    let scene = Scene::from_toml(&ok, "cube.toml", &Overrides::default()).unwrap();
    assert_eq!(scene.liquid.params.rest_spacing_m(), 0.03);
    let wrong = format!("{base}\n[liquid.params]\ngas_stiffness = 3.0\n");
    let e = Scene::from_toml(&wrong, "cube.toml", &Overrides::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("cube.toml") && e.contains("liquid.params.gas_stiffness"),
        "{e}"
    );
    assert!(e.contains("water"), "{e}");
    let bad = format!("{base}\n[liquid.params]\nmax_density_error = -1.0\n");
    let e = Scene::from_toml(&bad, "cube.toml", &Overrides::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("liquid.params.max_density_error"), "{e}");
    let tait = base.replace("preset = \"water\"", "preset = \"water-wcsph\"");
    let bad = format!("{tait}\n[liquid.params]\nsound_speed_m_s = -1.0\n");
    let e = Scene::from_toml(&bad, "cube.toml", &Overrides::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("liquid.params.sound_speed_m_s"), "{e}");
    // An explicit step beyond the sound's Courant limit is refused, naming the field.
    let fast = format!("time_step_s = 0.002\n{tait}");
    let e = Scene::from_toml(&fast, "cube.toml", &Overrides::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("time_step_s") && e.contains("sound speed"),
        "{e}"
    );
    let typed = format!("{base}\n[liquid.params]\nmin_iterations = \"two\"\n");
    let e = Scene::from_toml(&typed, "cube.toml", &Overrides::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("cube.toml") && e.contains("liquid.params"),
        "{e}"
    );
}

/// Found in review (from Python): a step to a time 1.5 ns ahead (a float32 time) threw
/// `cup-to-cup`'s water at 3 km/s, and a step to an earlier time integrated backwards.
/// Now the first moves the clock alone and the second does nothing; a real step after
/// them is as before.
#[test]
fn a_sliver_or_a_step_back_leaves_the_liquid_as_it_is() {
    let overrides = Overrides {
        particles: Some(400),
        ..Default::default()
    };
    let mut sim = Simulation::new(Scene::built_in("cup-to-cup", &overrides).unwrap()).unwrap();
    sim.advance_to(0.1).unwrap();
    let (positions, steps) = (sim.particles().position.clone(), sim.stats().steps);
    let min = sim.min_step_s();
    assert!((min - 0.01 * 0.004).abs() < 1e-9, "{min}");
    sim.step(0.05).unwrap();
    assert_eq!(sim.time_s(), 0.1);
    sim.step(0.1 + 1.5e-9).unwrap();
    sim.advance_to(0.1 + 0.5 * min).unwrap();
    assert_eq!(sim.time_s(), 0.1 + 0.5 * min);
    assert_eq!(sim.stats().steps, steps, "a sliver took a step");
    assert_eq!(sim.particles().position, positions);
    sim.advance_to(0.2).unwrap();
    let fastest = sim.particles().max_speed();
    assert!(fastest < 1.0, "{fastest} m/s after the slivers");
}

/// Found in review: with a longest step under the sliver threshold, a frame's last
/// steps were skipped. The threshold is never above the liquid's own longest step.
#[test]
fn a_liquid_set_to_step_short_is_not_skipped() {
    let overrides = Overrides {
        particles: Some(200),
        ..Default::default()
    };
    let mut scene = Scene::built_in("cup-to-cup", &overrides).unwrap();
    if let pour_sph::preset::LiquidModel::Dfsph(p) = &mut scene.liquid.params {
        p.max_time_step_s = 1.0e-5;
    }
    let mut sim = Simulation::new(scene).unwrap();
    assert!(sim.min_step_s() <= 1.0e-5, "{}", sim.min_step_s());
    let steps = sim.stats().steps;
    sim.advance_to(1.0e-4).unwrap();
    assert!(
        sim.stats().steps - steps >= 10,
        "{} steps",
        sim.stats().steps - steps
    );
}
