//! A solver from outside the library, driven by the simulation through the `Solver`
//! trait: everything a pressure solver needs is in the trait and its step context.

use pour_sph::boundary::Guard;
use pour_sph::math::{Real, Vec3};
use pour_sph::neighbors::NeighborSearch;
use pour_sph::particles::Particles;
use pour_sph::preset::Preset;
use pour_sph::scene::{Overrides, Scene, Source};
use pour_sph::simulation::Simulation;
use pour_sph::solver::{Solver, StabilityLimit, StepContext, StepOutcome, land_on};

/// Free fall: a = g, symplectic Euler with a fixed step, no pressure; the guard keeps
/// the particles out of the solids.
#[derive(Clone, Debug)]
struct Ballistic {
    dt_s: f64,
    steps: u64,
}

impl Solver for Ballistic {
    fn refresh_density(&mut self, particles: &mut Particles, _search: &NeighborSearch) {
        particles.density.fill(1000.0);
    }

    fn step(&mut self, ctx: StepContext<'_>) -> StepOutcome {
        let (dt_s, last) = land_on(self.dt_s, ctx.remaining_s);
        let guard = Guard::at(ctx.solids, ctx.next_states, ctx.time_s + dt_s);
        let p = ctx.particles;
        let dt = dt_s as Real;
        let mut corrections = 0;
        for (x, v) in p.position.iter_mut().zip(p.velocity.iter_mut()) {
            let x_prev = *x;
            *v += Vec3::new(0.0, 0.0, -9.81) * dt;
            *x += *v * dt;
            corrections += guard.apply(x_prev, x, v) as u64;
        }
        p.velocity_half.copy_from_slice(&p.velocity);
        self.steps += 1;
        StepOutcome {
            dt_s,
            last,
            guard_corrections: corrections,
            solve: None,
        }
    }

    fn stability_limits(&self) -> Vec<StabilityLimit> {
        Vec::new()
    }
}

fn falling_block() -> Scene {
    let overrides = Overrides {
        preset: Some(Preset::Water),
        particles: Some(64),
        ..Default::default()
    };
    let mut scene = Scene::built_in("cube", &overrides).expect("built-in scene");
    if let Source::Block { center_m, .. } = &mut scene.sources[0] {
        *center_m = Vec3::new(0.0, 0.0, 0.6);
    }
    scene
}

#[test]
fn a_solver_of_ones_own_falls_as_free_fall_and_the_guard_stops_it_at_the_floor() {
    let scene = falling_block();
    let dt = 1.0e-4;
    let mut sim = Simulation::with_solver(
        scene,
        Box::new(move |_solids, _states| Box::new(Ballistic { dt_s: dt, steps: 0 })),
    )
    .expect("scene");
    let z0: Vec<Real> = sim.particles().position.iter().map(|x| x.z).collect();
    let t = 0.2;
    sim.advance_to(t).expect("stable");
    assert_eq!(sim.time_s(), t, "steps land on the interval's end");
    // Symplectic Euler: z_n = z0 − g Δt² n(n+1)/2 = z0 − g t²/2 − g t Δt/2.
    let drop = 9.81 * t * t / 2.0 + 9.81 * t * dt / 2.0;
    for (x, z0) in sim.particles().position.iter().zip(&z0) {
        assert!(
            ((z0 - x.z) as f64 - drop).abs() < 1e-4,
            "{} vs {drop}",
            z0 - x.z
        );
    }
    // 0.2 s in whole steps of at most 10⁻⁴ s (rounding may add one).
    assert!(
        (2000..=2001).contains(&sim.stats().steps),
        "{:?}",
        sim.stats()
    );
    // Long enough to land: the guard holds every particle out of the material.
    sim.advance_to(1.0).expect("stable");
    assert!(sim.stats().guard_corrections > 0);
    for x in &sim.particles().position {
        assert!(
            sim.solid_distance(*x) >= -1e-5,
            "a particle inside a solid at {x}"
        );
    }
}
