//! `pour bench`: medians of one `paper` step and of the neighbour search alone, at
//! several particle counts, measured side by side in one run.

use anyhow::Result;
use clap::Args;
use pour_sph::neighbors::{NeighborMethod, NeighborSearch};
use pour_sph::scene::Scene;
use pour_sph::simulation::Simulation;
use rayon::prelude::*;
use std::time::Instant;

/// Options of `pour bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Particle counts, comma-separated.
    #[arg(long, value_delimiter = ',', default_values_t = vec![2_000usize, 20_000, 200_000])]
    pub sizes: Vec<usize>,
    /// Timed repetitions per case (the median is reported).
    #[arg(long, default_value_t = 7)]
    pub repeats: usize,
}

/// The largest block `pour bench` builds (about 2 GiB with the neighbour lists).
const MAX_BENCH_PARTICLES: usize = 10_000_000;

/// A block of `n` particles at rest in an open box just wide enough: the liquid of a
/// dam break at rest, `paper` preset.
fn block_scene(n: usize) -> Result<Scene> {
    let s = pour_sph::preset::PaperParams::default().rest_spacing_m();
    let side = (n as f32).cbrt().ceil() * s;
    let width = side + 4.0 * s;
    let text = format!(
        "name = \"bench\"\nduration_s = 1.0\n[vessel]\nshape = \"cube\"\nwidth_m = {width}\nheight_m = {height}\n\
         [[source]]\nkind = \"block\"\ncenter_m = [0.0, 0.0, {z}]\ncount = {n}\n",
        height = side + 4.0 * s,
        z = 0.03 + 0.5 * side + s,
    );
    Ok(Scene::from_toml(&text, "<bench>", &Default::default())?)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Runs `pour bench`.
pub fn run(args: &BenchArgs) -> Result<()> {
    if let Some(n) = args
        .sizes
        .iter()
        .find(|&&n| !(1..=MAX_BENCH_PARTICLES).contains(&n))
    {
        anyhow::bail!("--sizes: {n} particles: expected 1 to {MAX_BENCH_PARTICLES}");
    }
    let repeats = args.repeats.max(1);
    crate::outln!(
        "pour bench: {} threads, median of {repeats}; `paper` preset, block at rest in a box",
        rayon::current_num_threads()
    );
    crate::outln!(
        "{:>9} | {:>12} {:>14} | {:>12} {:>12} {:>7}",
        "particles",
        "step (ms)",
        "particle-st/s",
        "exact (ms)",
        "block (ms)",
        "ex/blk"
    );
    for &n in &args.sizes {
        let scene = block_scene(n)?;
        let h = scene.liquid.params.support_radius_m();
        let mut sim = Simulation::new(scene)?;
        // Let the block start to settle so the neighbourhoods are not a perfect lattice.
        for _ in 0..5 {
            sim.step(f64::INFINITY)?;
        }
        let steps_per_sample = (200_000 / n).clamp(1, 50);
        let step_ms = median(
            (0..repeats)
                .map(|_| {
                    let t = Instant::now();
                    for _ in 0..steps_per_sample {
                        if sim.step(f64::INFINITY).is_err() {
                            break;
                        }
                    }
                    t.elapsed().as_secs_f64() * 1e3 / steps_per_sample as f64
                })
                .collect(),
        );
        let positions = sim.particles().position.clone();
        let mut search_ms = [0.0; 2];
        let mut exact = NeighborSearch::new(NeighborMethod::Exact, h);
        let mut block = NeighborSearch::new(NeighborMethod::PaperBlock, h);
        let mut samples = [Vec::new(), Vec::new()];
        // Alternate the two methods so that both see the same machine state.
        for _ in 0..repeats {
            for (k, search) in [&mut exact, &mut block].into_iter().enumerate() {
                let t = Instant::now();
                search.update(&positions);
                let pairs: usize = positions
                    .par_iter()
                    .with_min_len(512)
                    .map(|&x| {
                        let mut c = 0usize;
                        search
                            .for_each_neighbor(x, &positions, |_, _, q2| c += (q2 >= 0.0) as usize);
                        c
                    })
                    .sum();
                std::hint::black_box(pairs);
                samples[k].push(t.elapsed().as_secs_f64() * 1e3);
            }
        }
        for k in 0..2 {
            search_ms[k] = median(std::mem::take(&mut samples[k]));
        }
        let throughput = n as f64 / (step_ms * 1e-3);
        crate::outln!(
            "{n:>9} | {step_ms:>12.3} {throughput:>14.0} | {:>12.3} {:>12.3} {:>7.2}",
            search_ms[0],
            search_ms[1],
            search_ms[0] / search_ms[1]
        );
        crate::outln!(
            "{{\"case\":\"paper-step\",\"particles\":{n},\"threads\":{},\"step_ms\":{step_ms:.4},\"particle_steps_per_s\":{throughput:.0},\"search_exact_ms\":{:.4},\"search_block_ms\":{:.4}}}",
            rayon::current_num_threads(),
            search_ms[0],
            search_ms[1]
        );
    }
    Ok(())
}
