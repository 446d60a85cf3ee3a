//! One step of pour's `paper` preset (neighbour search, density, forces, integration) on
//! a block of liquid settling in a cube vessel, as particle-steps per second, with the
//! thread counts alternated, and the memory it takes. Each repetition starts again from
//! the scene, so that every size is timed in the same physical state (the `paper` block
//! falls and compresses, and the neighbours per particle, hence the cost of a step, grow
//! several-fold as it does).

use crate::stats::{median, peak_rss_bytes, pool, timed};
use pour_sph::preset::PaperParams;
use pour_sph::scene::Scene;
use pour_sph::simulation::Simulation;

/// Options of `pour-bench paper-step`.
#[derive(clap::Args)]
pub struct PaperStepArgs {
    /// Particle counts to run.
    #[arg(long, value_delimiter = ',', default_values_t = [10_000, 100_000, 1_000_000])]
    pub sizes: Vec<usize>,
    /// Thread counts, each in its own rayon pool, alternated.
    #[arg(long, value_delimiter = ',', default_values_t = [1, 2])]
    pub threads: Vec<usize>,
    /// Timed repetitions per thread count (after warm-up steps).
    #[arg(long, default_value_t = 5)]
    pub reps: usize,
}

/// A block of `n` particles at rest in a cube vessel just wide enough, `paper` preset
/// (the liquid of a dam break at rest).
pub(crate) fn block_scene(n: usize) -> anyhow::Result<Scene> {
    let s = PaperParams::default().rest_spacing_m();
    let side = (n as f32).cbrt().ceil() * s;
    let text = format!(
        "name = \"bench\"\nduration_s = 1.0\n[vessel]\nshape = \"cube\"\nwidth_m = {width}\n\
         height_m = {height}\n[[source]]\nkind = \"block\"\ncenter_m = [0.0, 0.0, {z}]\n\
         count = {n}\n",
        width = side + 4.0 * s,
        height = side + 4.0 * s,
        z = 0.03 + 0.5 * side + s,
    );
    Ok(Scene::from_toml(&text, "<bench>", &Default::default())?)
}

/// Steps taken, untimed, before each timed repetition.
const WARM_UP_STEPS: usize = 3;

/// Bytes of the per-particle arrays of the simulation (capacity).
fn particle_bytes(sim: &Simulation) -> usize {
    let p = sim.particles();
    let v3 = std::mem::size_of::<glam::Vec3>();
    v3 * (p.position.capacity()
        + p.velocity.capacity()
        + p.velocity_half.capacity()
        + p.acceleration.capacity()
        + p.normal.capacity())
        + 4 * (p.density.capacity() + p.pressure.capacity())
}

/// Runs the benchmark and prints a table and one JSON line per size and thread count.
pub fn run(args: &PaperStepArgs) -> anyhow::Result<()> {
    println!(
        "paper step, block at rest in a cube vessel, {} repetitions per thread count",
        args.reps
    );
    let pools: Vec<rayon::ThreadPool> = args
        .threads
        .iter()
        .map(|&t| pool(t))
        .collect::<anyhow::Result<_>>()?;
    println!();
    println!(
        "| particles | threads | step median (ms) | particle-steps/s | ns per particle-step | particle arrays (MiB) | peak RSS (MiB) | mean neighbours |"
    );
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|");
    let mut json = Vec::new();
    for &n in &args.sizes {
        let scene = block_scene(n)?;
        let steps_per_sample = (20_000 / n.max(1)).clamp(1, 5);
        let mut times = vec![Vec::new(); pools.len()];
        let mut slot = None;
        for _ in 0..args.reps {
            // Every repetition starts from the same state, a few steps after the start
            // (the block falls and compresses, which changes the cost of a step). The
            // last one is dropped first, so that the peak RSS is that of one simulation.
            slot = None;
            let sim = slot.insert(Simulation::new(scene.clone()).expect("a checked scene"));
            for _ in 0..WARM_UP_STEPS {
                pools[pools.len() - 1].install(|| sim.step(f64::INFINITY))?;
            }
            for (k, p) in pools.iter().enumerate() {
                let (r, t) = timed(|| {
                    p.install(|| -> pour_sph::Result<()> {
                        for _ in 0..steps_per_sample {
                            sim.step(f64::INFINITY)?;
                        }
                        Ok(())
                    })
                });
                r?;
                times[k].push(t / steps_per_sample as f64);
            }
        }
        let Some(sim) = slot.as_mut() else {
            anyhow::bail!("no repetitions");
        };
        let particles = sim.particles().len();
        let neighbors = sim.neighbor_stats().mean_exact_neighbors;
        let rss = peak_rss_bytes().unwrap_or(0) as f64 / (1 << 20) as f64;
        let arrays = particle_bytes(sim) as f64 / (1 << 20) as f64;
        for (k, &threads) in args.threads.iter().enumerate() {
            let step = median(&times[k]);
            let rate = particles as f64 / step;
            println!(
                "| {particles} | {threads} | {:.2} | {rate:.0} | {:.0} | {arrays:.1} | {rss:.0} | {neighbors:.1} |",
                1e3 * step,
                1e9 / rate
            );
            json.push(serde_json::json!({
                "bench": "paper-step",
                "particles": particles,
                "threads": threads,
                "step_median_s": step,
                "particle_steps_per_s": rate,
                "particle_arrays_bytes": particle_bytes(sim),
                "peak_rss_bytes": peak_rss_bytes(),
                "mean_neighbors_at_end": neighbors,
                "step_times_s": times[k],
            }));
        }
    }
    println!();
    for line in json {
        println!("{line}");
    }
    Ok(())
}
