//! Runs a built-in scene and prints how it settles.
fn main() {
    let name = std::env::args().nth(1).unwrap_or("cube".into());
    let secs: usize = std::env::args()
        .nth(2)
        .map(|s| s.parse().unwrap())
        .unwrap_or(5);
    let scene = pour_sph::scene::Scene::built_in(&name, &Default::default()).unwrap();
    let mut sim = pour_sph::simulation::Simulation::new(scene).unwrap();
    let t0 = std::time::Instant::now();
    for f in 1..=secs * 2 {
        sim.advance_to(f as f64 * 0.5).unwrap();
        let p = sim.particles();
        let v = sim.scene().vessel().expect("one vessel");
        let (mx, mean) = pour_sph::simulation::density_error(p, 1000.0);
        let out = p.position.iter().filter(|x| !v.holds(**x)).count();
        let (imax, vmax) = p
            .velocity
            .iter()
            .enumerate()
            .map(|(i, v)| (i, v.length()))
            .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
        println!(
            "t={:.1} n={} KE={:.4} err max {:.2} mean {:.2} out {} guard {} vmax {:.3} at {:?} wall {:.1}s",
            sim.time_s(),
            p.len(),
            p.kinetic_energy(),
            mx,
            mean,
            out,
            sim.stats().guard_corrections,
            vmax,
            p.position.get(imax),
            t0.elapsed().as_secs_f64()
        );
    }
}
