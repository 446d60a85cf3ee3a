//! A pour with a moving container against the same pour with the container at rest, at
//! the same particle count: the cost per particle-step of each, side by side.
//!
//! The scene: the built-in drinking cup (`meshes/cup.obj`: 9 cm across, 10 cm tall, 4 mm
//! walls) standing at the origin in a domain 0.5 m across and 0.45 m tall, filled with
//! `--volume-ml` of liquid at rest by a `fill` source. The particle spacing is chosen so
//! that the fill holds about `n` particles, s = (V/n)^⅓, and the preset's parameters
//! follow it (`water`: its spacing; `paper`: `PaperParams::at_spacing`, the mass, the
//! support radius and the walls' penalty scaled with the spacing, and the default
//! fixed-particle lining, which scales with the particles).
//! It is built twice:
//!
//! - **static**: the cup stays where it stands;
//! - **moving**: the cup follows the first segment of the built-in `cup-to-cup` scene's
//!   keyframes, lifted 15 cm, moved 2 cm along x and tilted 30° about y over 0.8 s
//!   (Hermite position, eased slerp: at rest at both keys, fastest at 0.4 s, 0.28 m/s
//!   and 56 °/s). Over the default span (0.15 s to 0.25 s) it turns from 3° to 7°; the
//!   liquid sloshes but stays in the cup (the `held` column), so both cases simulate the
//!   same particles in a comparable state.
//!
//! Each case runs once untimed from the fill to the end of the warm-up; its state is
//! kept as a checkpoint, and every repetition restores it and times the span. Within a
//! repetition the two cases and the thread counts alternate, in an order rotated from
//! one repetition to the next; the table gives medians, and the ratio moving / static
//! is the median of the ratios of the two cases within each repetition. The solver's
//! iteration counts are reported apart (the moving liquid may need more iterations per
//! step), with the wall time per particle-iteration, Σ(constant-density and
//! divergence-free iterations) × particles, to compare the cost of one iteration.

use crate::stats::{median, pool, timed};
use anyhow::Context;
use pour_sph::scene::Scene;
use pour_sph::simulation::Simulation;

/// Options of `pour-bench moving-pour`.
#[derive(clap::Args)]
pub struct MovingPourArgs {
    /// Particle counts of the fill (about; the spacing follows).
    #[arg(long, value_delimiter = ',', default_values_t = [5_000, 20_000])]
    pub sizes: Vec<usize>,
    /// Thread counts, each in its own rayon pool, alternated.
    #[arg(long, value_delimiter = ',', default_values_t = [1, 2])]
    pub threads: Vec<usize>,
    /// Presets: `water` (DFSPH, density-map walls) and `paper` (penalty walls).
    #[arg(long, value_delimiter = ',', default_values_t = ["water".to_string()])]
    pub presets: Vec<String>,
    /// Cases: `static` and `moving` (one alone for a profile).
    #[arg(long, value_delimiter = ',', default_values_t = [
        "static".to_string(), "moving".to_string()
    ])]
    pub cases: Vec<String>,
    /// Timed repetitions of each case and thread count.
    #[arg(long, default_value_t = 5)]
    pub reps: usize,
    /// Simulated time before the timed span (s), untimed.
    #[arg(long, default_value_t = 0.15)]
    pub warm_up_s: f64,
    /// Simulated time that is timed (s).
    #[arg(long, default_value_t = 0.1)]
    pub span_s: f64,
    /// Liquid in the cup (mL; the cup holds about 500).
    #[arg(long, default_value_t = 300.0)]
    pub volume_ml: f64,
    /// A fixed time step (s) for both cases; without it each takes the preset's
    /// adaptive step (the moving liquid's is shorter).
    #[arg(long)]
    pub time_step_s: Option<f64>,
    /// A folder for the warm-ups' checkpoints: one found there is loaded instead of
    /// run again (for a profiler, which then runs the timed span alone).
    #[arg(long)]
    pub warm_up_dir: Option<std::path::PathBuf>,
}

/// The container at rest or moving.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Case {
    Static,
    Moving,
}

impl Case {
    fn parse(name: &str) -> anyhow::Result<Self> {
        match name {
            "static" => Ok(Case::Static),
            "moving" => Ok(Case::Moving),
            other => anyhow::bail!("unknown case `{other}` (static, moving)"),
        }
    }

    fn name(self) -> &'static str {
        match self {
            Case::Static => "static",
            Case::Moving => "moving",
        }
    }

    /// The cup's placement or its `[solid.motion]` table.
    fn motion_toml(self) -> &'static str {
        match self {
            Case::Static => "position_m = [0.0, 0.0, 0.0]\n",
            Case::Moving => {
                "[solid.motion]\nkind = \"keyframes\"\nkeys = [\n    \
                 { time_s = 0.0, position_m = [0.0, 0.0, 0.0], euler_deg = [0.0, 0.0, 0.0] },\n    \
                 { time_s = 0.8, position_m = [0.02, 0.0, 0.15], euler_deg = [0.0, 30.0, 0.0] },\n]\n"
            }
        }
    }
}

/// The liquid model.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Preset {
    Water,
    Paper,
}

impl Preset {
    fn parse(name: &str) -> anyhow::Result<Self> {
        match name {
            "water" => Ok(Preset::Water),
            "paper" => Ok(Preset::Paper),
            other => anyhow::bail!("unknown preset `{other}` (water, paper)"),
        }
    }

    fn name(self) -> &'static str {
        match self {
            Preset::Water => "water",
            Preset::Paper => "paper",
        }
    }

    /// The `[liquid]` table at spacing `s` (m): `particle_spacing_m` scales `paper`
    /// too (`PaperParams::at_spacing`).
    fn liquid_toml(self, s: f64) -> String {
        format!(
            "[liquid]\npreset = \"{}\"\n[liquid.params]\nparticle_spacing_m = {s}\n",
            self.name()
        )
    }
}

/// The cup scene of `case` for about `n` particles of `preset`, run to `duration_s`.
fn cup_scene(
    preset: Preset,
    case: Case,
    n: usize,
    volume_ml: f64,
    duration_s: f64,
    time_step_s: Option<f64>,
) -> anyhow::Result<Scene> {
    let s = (volume_ml * 1e-6 / n.max(1) as f64).cbrt();
    let step = time_step_s.map_or_else(String::new, |dt| format!("time_step_s = {dt}\n"));
    let text = format!(
        "name = \"moving-pour\"\nduration_s = {duration_s}\nneighbors = \"exact\"\n{step}{liquid}\
         [[solid]]\nname = \"cup\"\nshape = \"mesh\"\nfile = \"<built-in>/meshes/cup.obj\"\n\
         {motion}\
         [[source]]\nkind = \"fill\"\nsolid = \"cup\"\nvolume_ml = {volume_ml}\n\
         [domain]\nhalf_width_m = 0.25\nheight_m = 0.45\n",
        liquid = preset.liquid_toml(s),
        motion = case.motion_toml(),
    );
    Ok(Scene::from_toml(&text, "<bench>", &Default::default())?)
}

/// One timed span.
#[derive(Clone, Copy, Debug)]
struct Sample {
    wall_s: f64,
    steps: u64,
    simulated_s: f64,
    density_iterations: u64,
    divergence_iterations: u64,
    guard_corrections: u64,
    /// Share of the particles the cup holds at the end.
    held: f64,
}

/// Runs `sim` to `t_end` (s): the timed span, a function of its own so that a profiler
/// can count it alone (`--toggle-collect`).
#[inline(never)]
fn timed_span(sim: &mut Simulation, t_end: f64) -> pour_sph::Result<()> {
    sim.advance_to(t_end)
}

/// The share of the particles that the cup holds now.
fn held_share(sim: &Simulation) -> f64 {
    let (solids, states) = (sim.solids(), sim.solid_states());
    let Some(k) = solids.iter().position(|s| s.name == "cup") else {
        return 0.0;
    };
    let p = &sim.particles().position;
    let held = p
        .iter()
        .filter(|&&x| solids[k].holds(&states[k], x))
        .count();
    held as f64 / p.len().max(1) as f64
}

/// Restores `checkpoint` of `scene` and times the span from the warm-up's end, in `pool`.
fn run_once(
    scene: &Scene,
    checkpoint: &[u8],
    args: &MovingPourArgs,
    pool: &rayon::ThreadPool,
) -> anyhow::Result<Sample> {
    let mut sim = Simulation::from_checkpoint(scene.clone(), checkpoint, "<warm-up>")?;
    // The meshes' lazily built coarse distance (the guard's quick test) is built here,
    // not in the first timed step.
    for solid in sim.solids() {
        solid.shape.may_touch_material(glam::Vec3::ZERO);
    }
    let (t0, s0) = (sim.time_s(), sim.stats());
    let (r, wall_s) = timed(|| pool.install(|| timed_span(&mut sim, args.warm_up_s + args.span_s)));
    r.context("the timed span")?;
    let s1 = sim.stats();
    Ok(Sample {
        wall_s,
        steps: s1.steps - s0.steps,
        simulated_s: sim.time_s() - t0,
        density_iterations: s1.solver.density_iterations_total - s0.solver.density_iterations_total,
        divergence_iterations: s1.solver.divergence_iterations_total
            - s0.solver.divergence_iterations_total,
        guard_corrections: s1.guard_corrections - s0.guard_corrections,
        held: held_share(&sim),
    })
}

/// The checkpoint of `scene` at the end of the warm-up, run in `pool` or read from
/// `--warm-up-dir` (file `name` there, written when missing); and its particle count.
fn warm_up(
    scene: &Scene,
    args: &MovingPourArgs,
    pool: &rayon::ThreadPool,
    name: &str,
) -> anyhow::Result<(Vec<u8>, usize)> {
    let file = args.warm_up_dir.as_ref().map(|d| {
        let step = args
            .time_step_s
            .map_or_else(|| "adaptive".into(), |dt| dt.to_string());
        d.join(format!("{name}-{}-{step}.ck", args.warm_up_s))
    });
    if let Some(bytes) = file.as_ref().and_then(|f| std::fs::read(f).ok()) {
        let sim = Simulation::from_checkpoint(scene.clone(), &bytes, name)?;
        return Ok((bytes, sim.particles().len()));
    }
    let mut sim = Simulation::new(scene.clone())?;
    pool.install(|| sim.advance_to(args.warm_up_s))
        .with_context(|| format!("warming up {name}"))?;
    let bytes = sim.checkpoint();
    if let Some(f) = &file {
        std::fs::write(f, &bytes).with_context(|| format!("writing {}", f.display()))?;
    }
    Ok((bytes, sim.particles().len()))
}

/// One case at one size and thread count, over the repetitions.
struct Series {
    case: Case,
    threads: usize,
    samples: Vec<Sample>,
}

impl Series {
    fn median_of(&self, f: impl Fn(&Sample) -> f64) -> f64 {
        median(&self.samples.iter().map(f).collect::<Vec<_>>())
    }
}

/// Wall time per particle-step (s).
fn per_particle_step(s: &Sample, particles: usize) -> f64 {
    s.wall_s / (particles as f64 * s.steps.max(1) as f64)
}

/// Wall time per particle-iteration of the pressure solves (s); infinite without any.
fn per_particle_iteration(s: &Sample, particles: usize) -> f64 {
    let it = s.density_iterations + s.divergence_iterations;
    s.wall_s / (particles as f64 * it as f64)
}

/// The size's results: preset, particles, spacing (m), the series.
type Block = (Preset, usize, f64, Vec<Series>);

/// Runs the benchmark and prints a table and one JSON line per preset, size, case and
/// thread count.
pub fn run(args: &MovingPourArgs) -> anyhow::Result<()> {
    let presets: Vec<Preset> = args
        .presets
        .iter()
        .map(|p| Preset::parse(p))
        .collect::<anyhow::Result<_>>()?;
    let cases: Vec<Case> = args
        .cases
        .iter()
        .map(|c| Case::parse(c))
        .collect::<anyhow::Result<_>>()?;
    anyhow::ensure!(args.reps > 0, "--reps must be at least 1");
    anyhow::ensure!(
        args.span_s > 0.0 && args.warm_up_s >= 0.0,
        "--span-s must be positive and --warm-up-s not negative"
    );
    let pools: Vec<rayon::ThreadPool> = args
        .threads
        .iter()
        .map(|&t| pool(t))
        .collect::<anyhow::Result<_>>()?;
    let widest = (0..pools.len())
        .max_by_key(|&k| args.threads[k])
        .context("--threads is empty")?;
    println!(
        "moving pour: a cup of {} mL, static against moving (cup-to-cup's lift and tilt), \
         warm-up {} s, timed span {} s, time step {}, {} repetitions, cases and thread \
         counts alternated",
        args.volume_ml,
        args.warm_up_s,
        args.span_s,
        args.time_step_s
            .map_or_else(|| "adaptive".to_string(), |dt| format!("{dt} s")),
        args.reps
    );
    let end = args.warm_up_s + args.span_s;
    let mut blocks: Vec<Block> = Vec::new();
    for &preset in &presets {
        for &n in &args.sizes {
            // The warm-up of each case, once, in the widest pool (results do not depend
            // on the thread count).
            let mut built = Vec::new();
            for &case in &cases {
                let name = format!("{}-{}-{n}", preset.name(), case.name());
                // The scene lasts the motion's 0.8 s at least, whatever the span, so that
                // a warm-up's checkpoint serves every span.
                let duration = end.max(0.8);
                let scene = cup_scene(preset, case, n, args.volume_ml, duration, args.time_step_s)
                    .with_context(|| format!("the {} {} scene", preset.name(), case.name()))?;
                let (checkpoint, particles) = warm_up(&scene, args, &pools[widest], &name)?;
                built.push((case, scene, checkpoint, particles));
            }
            let particles = built.first().map_or(0, |b| b.3);
            anyhow::ensure!(
                built.iter().all(|b| b.3 == particles),
                "the cases hold different particle counts"
            );
            let spacing = (args.volume_ml * 1e-6 / n.max(1) as f64).cbrt();
            eprintln!(
                "{}: {particles} particles, spacing {:.2} mm",
                preset.name(),
                1e3 * spacing
            );
            let jobs: Vec<(usize, usize)> = (0..built.len())
                .flat_map(|c| (0..pools.len()).map(move |t| (c, t)))
                .collect();
            let mut series: Vec<Series> = jobs
                .iter()
                .map(|&(c, t)| Series {
                    case: built[c].0,
                    threads: args.threads[t],
                    samples: Vec::new(),
                })
                .collect();
            for rep in 0..args.reps {
                for k in 0..jobs.len() {
                    let slot = (k + rep) % jobs.len();
                    let (c, t) = jobs[slot];
                    let (case, scene, checkpoint, _) = &built[c];
                    let sample =
                        run_once(scene, checkpoint, args, &pools[t]).with_context(|| {
                            format!(
                                "{} at {n} particles, {} threads",
                                case.name(),
                                args.threads[t]
                            )
                        })?;
                    eprintln!(
                        "  rep {rep}: {:<6} {} threads: {:.3} s wall, {} steps",
                        case.name(),
                        args.threads[t],
                        sample.wall_s,
                        sample.steps
                    );
                    series[slot].samples.push(sample);
                }
            }
            blocks.push((preset, particles, spacing, series));
        }
    }
    report(&blocks);
    Ok(())
}

/// The median over repetitions of moving / static of `f`, paired within each repetition.
fn paired_ratio(moving: &Series, fixed: &Series, f: impl Fn(&Sample) -> f64) -> f64 {
    let ratios: Vec<f64> = moving
        .samples
        .iter()
        .zip(&fixed.samples)
        .map(|(m, s)| f(m) / f(s))
        .collect();
    median(&ratios)
}

fn report(blocks: &[Block]) {
    println!();
    println!(
        "| preset | particles | threads | case | steps | mean Δt (ms) | ns per particle-step | density iterations/step | divergence iterations/step | ns per particle-iteration | held at end (%) | guard corrections | moving / static per particle-step | moving / static per particle-iteration |"
    );
    println!("|---|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    let mut json = Vec::new();
    for (preset, particles, spacing, series) in blocks {
        let n = *particles;
        for s in series {
            let partner = series
                .iter()
                .find(|o| o.case == Case::Static && o.threads == s.threads);
            let ratios = partner.filter(|_| s.case == Case::Moving).map(|fixed| {
                (
                    paired_ratio(s, fixed, |x| per_particle_step(x, n)),
                    paired_ratio(s, fixed, |x| per_particle_iteration(x, n)),
                )
            });
            let steps = s.median_of(|x| x.steps as f64);
            let dt = s.median_of(|x| x.simulated_s / x.steps.max(1) as f64);
            let ns = 1e9 * s.median_of(|x| per_particle_step(x, n));
            let ns_it = 1e9 * s.median_of(|x| per_particle_iteration(x, n));
            let dens = s.median_of(|x| x.density_iterations as f64 / x.steps.max(1) as f64);
            let div = s.median_of(|x| x.divergence_iterations as f64 / x.steps.max(1) as f64);
            let held = 100.0 * s.median_of(|x| x.held);
            let guard = s.median_of(|x| x.guard_corrections as f64);
            let fmt = |v: Option<f64>| v.map_or_else(|| "–".to_string(), |r| format!("{r:.3}"));
            let iter_cell = |v: f64| {
                if v.is_finite() {
                    format!("{v:.1}")
                } else {
                    "–".to_string()
                }
            };
            println!(
                "| {} | {n} | {} | {} | {steps:.0} | {:.3} | {ns:.0} | {dens:.2} | {div:.2} | {} | {held:.1} | {guard:.0} | {} | {} |",
                preset.name(),
                s.threads,
                s.case.name(),
                1e3 * dt,
                iter_cell(ns_it),
                fmt(ratios.map(|r| r.0)),
                fmt(ratios.map(|r| r.1).filter(|r| r.is_finite())),
            );
            json.push(serde_json::json!({
                "bench": "moving-pour",
                "preset": preset.name(),
                "particles": n,
                "spacing_m": spacing,
                "threads": s.threads,
                "case": s.case.name(),
                "steps_median": steps,
                "ns_per_particle_step_median": ns,
                "density_iterations_per_step_median": dens,
                "divergence_iterations_per_step_median": div,
                "held_at_end_median": held / 100.0,
                "ratio_moving_over_static_per_particle_step": ratios.map(|r| r.0),
                "ratio_moving_over_static_per_particle_iteration":
                    ratios.map(|r| r.1).filter(|r| r.is_finite()),
                "wall_s": s.samples.iter().map(|x| x.wall_s).collect::<Vec<_>>(),
                "steps": s.samples.iter().map(|x| x.steps).collect::<Vec<_>>(),
            }));
        }
    }
    println!();
    for line in json {
        println!("{line}");
    }
}
