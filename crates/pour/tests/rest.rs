//! Each built-in scene run to rest: particles and mass kept, nothing inside a wall or
//! below the floor, everything that did not spill in the vessel, motion settled.

use pour::scene::{Overrides, Scene};
use pour::simulation::Simulation;

const REST_S: f64 = 8.0;

fn run_to_rest(name: &str) {
    let overrides = Overrides {
        duration_s: Some(REST_S),
        ..Default::default()
    };
    let scene = Scene::built_in(name, &overrides).unwrap();
    let vessel = scene.vessel;
    let n = scene.particle_count();
    let mut sim = Simulation::new(scene);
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
    let vessel = scene.vessel;
    let r = scene.liquid.params.particle_radius_m();
    let mut sim = Simulation::new(scene);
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
        neighbors: Some(pour::neighbors::NeighborMethod::PaperBlock),
        ..Default::default()
    };
    let scene = Scene::built_in("cube", &overrides).unwrap();
    let mut sim = Simulation::new(scene);
    sim.advance_to(1.0).unwrap();
    let stats = sim.neighbor_stats();
    assert!(stats.missed_pairs > 0 && stats.exact_pairs > stats.missed_pairs);
    assert_eq!(sim.particles().len(), 2000);
}
