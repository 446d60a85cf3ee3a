//! Runs a built-in scene and prints how it settles.
fn main() {
    let name = std::env::args().nth(1).unwrap_or("cube".into());
    let scene = pour::scene::Scene::built_in(&name, &Default::default()).unwrap();
    let mut sim = pour::simulation::Simulation::new(scene);
    let t0 = std::time::Instant::now();
    for f in 1..=20 {
        sim.advance_to(f as f64 * 0.25).unwrap();
        let p = sim.particles();
        let v = sim.scene().vessel;
        let (mx, mean) = pour::simulation::density_error(p, 1000.0);
        let out = p.position.iter().filter(|x| !v.holds(**x)).count();
        let zmin = p.position.iter().map(|x| x.z).fold(f32::INFINITY, f32::min);
        let zmax = p
            .position
            .iter()
            .map(|x| x.z)
            .fold(f32::NEG_INFINITY, f32::max);
        println!(
            "t={:.2} n={} steps={} KE={:.4} err max {:.3} mean {:.3} outside {} zmin {:.3} zmax {:.3} guard {} dt {:.5}..{:.5} wall {:.2}s",
            sim.time_s(),
            p.len(),
            sim.stats().steps,
            p.kinetic_energy(),
            mx,
            mean,
            out,
            zmin,
            zmax,
            sim.stats().guard_corrections,
            sim.stats().min_time_step_s,
            sim.stats().max_time_step_s,
            t0.elapsed().as_secs_f64()
        );
    }
}
