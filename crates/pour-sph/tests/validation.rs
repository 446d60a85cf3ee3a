//! Small, fast versions of the validation cases, with tolerances that a broken solver
//! (a flipped pressure sign, a missing boundary term) does not meet.

use pour_sph::preset::{LiquidModel, Preset};
use pour_sph::validation::{dam_break, fill, hydrostatic};

fn with_spacing(preset: Preset, spacing_m: f32) -> LiquidModel {
    dam_break::with_spacing(preset.defaults(), spacing_m)
}

#[test]
fn hydrostatic_tank_has_rest_density_and_linear_pressure() {
    assert_hydrostatic(Preset::Water, 0.2);
}

#[test]
fn hydrostatic_tank_with_the_tait_equation() {
    // A narrower tank: the explicit Tait step is 25 times shorter than DFSPH's.
    assert_hydrostatic(Preset::WaterWcsph, 0.1);
}

fn assert_hydrostatic(preset: Preset, width_m: f64) {
    let r = hydrostatic::run(
        &hydrostatic::HydrostaticConfig {
            model: with_spacing(preset, 0.01),
            width_m,
            depth_m: 0.1,
            duration_s: 0.8,
            settle_threshold_j_per_kg: 1.0e-3,
        },
        preset.name(),
    )
    .unwrap();
    // 0.1 % for DFSPH; 1.2 % for the explicit Tait step at 1 cm with the density-map
    // walls (0.04 % with Akinci particles at 5 mm).
    assert!(
        r.interior_mean_density_error < 0.015,
        "{}",
        r.interior_mean_density_error
    );
    assert!(
        r.pressure_slope_relative_error.abs() < 0.10,
        "slope {} vs {}",
        r.pressure_slope_pa_per_m,
        r.expected_slope_pa_per_m
    );
    // What the solver's own pressure gradient needs on the settled arrangement: a few
    // per cent off ρ0 g (+1.9 % for DFSPH at 5 mm; −2.0 % on the starting lattice).
    let balance = r
        .balance_slope_relative_error
        .expect("a DFSPH or Tait tank");
    assert!(balance.is_finite() && balance.abs() < 0.05, "{balance}");
    // Tait at 1 cm with the density-map walls: −2.2 % (the tank's walls press it).
    assert!(r.mean_compression.abs() < 0.03, "{}", r.mean_compression);
    // The free surface stays where the volume puts it (no collapse, no blow-up).
    assert!(
        (r.top_height_m - r.surface_height_m).abs() < 0.01,
        "{} vs {}",
        r.top_height_m,
        r.surface_height_m
    );
    assert!(
        r.settle_time_s.is_some(),
        "{:?}",
        r.kinetic_energy_series.last()
    );
    // The pressure is averaged over the last half of the run (41 samples of 0.01 s).
    assert_eq!(r.average_samples, 41);
    assert!(r.floor_layer_particles > 0);
    assert!(r.floor_layer_depth_m > 0.5 * r.surface_height_m);
    assert!(r.floor_layer_expected_pa > 0.0 && r.floor_layer_pressure_pa > 0.0);
    // The layer on the floor carries ρ0 g h within the 5 % with DFSPH, whose
    // walls' pressure is extrapolated from the liquid (+1.25 % here; +20 % with the
    // particle's own pressure mirrored). The Tait step keeps the mirrored pressure
    // (+109 %, docs/validation.md): only reported.
    if preset == Preset::Water {
        assert!(
            r.floor_layer_pressure_relative_error.abs() < 0.05,
            "floor layer {} Pa vs {} Pa",
            r.floor_layer_pressure_pa,
            r.floor_layer_expected_pa
        );
    }
    // Ten layers of 1 cm, each reported (the surface layer may spread over two bins).
    assert!(r.layers.len() >= 9, "{}", r.layers.len());
}

#[test]
fn coarse_dam_break_front_follows_martin_and_moyce() {
    assert_dam_break(Preset::Water);
}

#[test]
fn coarse_dam_break_with_the_tait_equation() {
    assert_dam_break(Preset::WaterWcsph);
}

fn assert_dam_break(preset: Preset) {
    let run = dam_break::run(
        &dam_break::DamBreakConfig {
            model: preset.defaults(),
            particles_across: 10,
            thickness_particles: 4,
            duration_s: 0.2,
            sample_interval_s: 0.0025,
        },
        preset.name(),
    )
    .unwrap();
    assert!(run.front.len() >= 12, "{:?}", run.front);
    let near_2 = run
        .front
        .iter()
        .find(|p| (p.x - 1.98).abs() < 0.01)
        .expect("the T = 1.98 point");
    // The walls are density maps, smooth and without friction: at 10 particles across
    // the column the front runs 16-31 % ahead of the experiment at T = 1.98 and up to
    // 50 % early on (it was 10-20 % with the bumpier Akinci boundary particles; 26 % at
    // most at 20 across, docs/validation.md), the residual height up to 29 % (Tait). A
    // flipped pressure or a missing wall term is off by far more.
    assert!(near_2.relative_error.abs() < 0.35, "{near_2:?}");
    assert!(run.front_max_abs_relative_error < 0.55, "{:?}", run.front);
    // The residual height at 10 across: within 40 % with Tait (33 %); with DFSPH the column
    // leaves the back wall early (up to 79 % off, 28 % at 20 across): not asserted here,
    // reported in docs/validation.md.
    if preset == Preset::WaterWcsph {
        assert!(
            run.residual_max_abs_relative_error < 0.40,
            "{:?}",
            run.residual_height
        );
    }
}

#[test]
fn fill_height_matches_the_geometry() {
    // The glass: 1000 particles of 2 cm (8 litres) settle about 9 spacings deep.
    let r = fill::run_one(
        "glass",
        &fill::FillConfig {
            preset: Preset::Water,
            particles: 1000,
            duration_s: 3.0,
        },
    )
    .unwrap();
    // Splashes still in the air at 3 s are not held: 978 with the per-step divergence
    // tolerance (983 with the earlier, 300× stricter per-second one).
    assert!(r.held >= 970, "{r:?}");
    assert_eq!(r.particles_in_wall, 0);
    assert!(r.depth_relative_error.abs() < 0.08, "{r:?}");
    // At 3 s the water still sloshes (about 0.3 J/kg), so the surface is not flat; a
    // flipped pressure or a missing wall term gives errors of tens of percent.
    assert!(r.volume_relative_error.abs() < 0.15, "{r:?}");
}

#[test]
fn a_tilted_cup_keeps_about_what_its_geometry_holds() {
    use pour_sph::validation::tilt;
    let config = tilt::TiltConfig::quick();
    let r = tilt::run_one(45.0, config.spacings_m[0], &config).unwrap();
    // It spilled, it is at rest, the walls held the rest (the guard acted on 19
    // particle-steps of some 10⁶ at 6 mm; 0 at 4 mm).
    assert!(r.held_m3 < 0.97 * r.initial_m3, "{r:?}");
    assert!(r.final_specific_kinetic_energy_j_per_kg < 1e-2, "{r:?}");
    assert!(r.guard_corrections < r.particle_count as u64 / 10, "{r:?}");
    // The cup starts with a quarter more than its geometry keeps at the angle (a full
    // cup would hold 1.46 times it at 45°), to within the fill's lattice.
    let start = r.initial_m3 / r.geometric_m3;
    assert!(
        (start - 1.25).abs() < 0.05,
        "started with {start} times the geometry"
    );
    // Still draining at 1.2 s: some of what it holds stands above the spill level, a
    // part of the held volume; what stands more than a spacing above is a part of that.
    assert!(
        r.above_level_m3 > 0.0 && r.above_level_m3 < r.held_m3,
        "{r:?}"
    );
    assert!(r.above_level_by_a_spacing_m3 <= r.above_level_m3, "{r:?}");
    // Held exceeds the geometry (the cavity below the lip's crest): the top layer's
    // centres settle at the crest and their volume stands half a spacing above it
    // (docs/validation.md).
    assert!(
        r.relative_error > -0.05 && r.relative_error < 0.35,
        "held {} vs geometry {}",
        r.held_m3,
        r.geometric_m3
    );
}
