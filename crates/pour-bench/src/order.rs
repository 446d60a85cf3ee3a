//! The memory order of the particles: pour's `paper` step from a shuffled memory order
//! (as particles are after mixing), kept in creation order, reordered every 16 steps
//! into the grid's cell order (x-rows of h/2 cells), or into Z-order (Morton) over cells
//! of edge h. The orders are alternated within each repetition; each sample is 16
//! steps, so it holds exactly one reordering.

use crate::paper_step::block_scene;
use crate::stats::{median, pool, timed};
use pour_sph::simulation::{ParticleOrder, Simulation};

/// Options of `pour-bench order`.
#[derive(clap::Args)]
pub struct OrderArgs {
    /// Particle counts to run.
    #[arg(long, value_delimiter = ',', default_values_t = [10_000, 100_000, 1_000_000])]
    pub sizes: Vec<usize>,
    /// Thread counts, each in its own rayon pool.
    #[arg(long, value_delimiter = ',', default_values_t = [2])]
    pub threads: Vec<usize>,
    /// Timed repetitions per order and thread count.
    #[arg(long, default_value_t = 3)]
    pub reps: usize,
}

/// Steps per timed sample: one reordering period.
const STEPS_PER_SAMPLE: usize = 16;

/// A fixed pseudo-random permutation of `0..n` (Fisher–Yates with a 64-bit LCG).
fn shuffled(n: usize) -> Vec<u32> {
    let mut order: Vec<u32> = (0..n as u32).collect();
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    for i in (1..n).rev() {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        let j = ((state >> 33) % (i as u64 + 1)) as usize;
        order.swap(i, j);
    }
    order
}

/// Runs the benchmark and prints a table and one JSON line per size, order and thread
/// count.
pub fn run(args: &OrderArgs) -> anyhow::Result<()> {
    let orders = [
        ("creation", ParticleOrder::Creation),
        ("cells", ParticleOrder::Cells),
        ("morton", ParticleOrder::Morton),
    ];
    let pools: Vec<rayon::ThreadPool> = args
        .threads
        .iter()
        .map(|&t| pool(t))
        .collect::<anyhow::Result<_>>()?;
    println!(
        "paper step from a shuffled memory order, {} repetitions of {STEPS_PER_SAMPLE} steps",
        args.reps
    );
    println!();
    println!("| particles | threads | order | step median (ms) | particle-steps/s | vs cells |");
    println!("|---:|---:|---|---:|---:|---:|");
    let mut json = Vec::new();
    for &n in &args.sizes {
        let scene = block_scene(n)?;
        let mut times = vec![vec![Vec::new(); orders.len()]; pools.len()];
        let mut particles = 0;
        for _ in 0..args.reps {
            for (t, p) in pools.iter().enumerate() {
                for (o, &(_, order)) in orders.iter().enumerate() {
                    let mut sim = Simulation::new(scene.clone()).expect("a checked scene");
                    particles = sim.particles().len();
                    anyhow::ensure!(sim.permute_particles(&shuffled(particles)));
                    sim.set_particle_order(order);
                    // Step 0 reorders (when the order asks for it); time the next 16.
                    p.install(|| sim.step(f64::INFINITY))?;
                    let (r, secs) = timed(|| {
                        p.install(|| -> pour_sph::Result<()> {
                            for _ in 0..STEPS_PER_SAMPLE {
                                sim.step(f64::INFINITY)?;
                            }
                            Ok(())
                        })
                    });
                    r?;
                    times[t][o].push(secs / STEPS_PER_SAMPLE as f64);
                }
            }
        }
        for (t, &threads) in args.threads.iter().enumerate() {
            let cells = median(&times[t][1]);
            for (o, &(name, _)) in orders.iter().enumerate() {
                let step = median(&times[t][o]);
                let rate = particles as f64 / step;
                println!(
                    "| {particles} | {threads} | {name} | {:.2} | {rate:.0} | {:.2} |",
                    1e3 * step,
                    step / cells
                );
                json.push(serde_json::json!({
                    "bench": "order",
                    "particles": particles,
                    "threads": threads,
                    "order": name,
                    "step_median_s": step,
                    "particle_steps_per_s": rate,
                    "time_vs_cells": step / cells,
                    "step_times_s": times[t][o],
                }));
            }
        }
    }
    println!();
    for line in json {
        println!("{line}");
    }
    Ok(())
}
