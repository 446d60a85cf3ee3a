//! A dam break, simulated by three contenders in one benchmark run, alternately: pour's
//! `paper` preset (Müller, Charypar & Gross 2003 WCSPH with the paper's penalty walls),
//! pour's DFSPH (`water`: Bender & Koschier 2015/2017 with the cubic spline and Akinci et
//! al. 2012 boundary particles) and salva3d 0.11's DFSPH on the same particles and walls
//! ([`crate::salva_dam`] says what is matched).
//!
//! The scene: a column of liquid on a cubic lattice of spacing s = 0.025 m, w particles
//! wide (x), 2w tall (z) and d deep (y), w = round((n/2)^⅓) and d = round(n/(2w²)) so that
//! it holds about n particles, standing in the corner x = 0 of a box 4w·s long, d·s deep
//! (the column spans it) and 3w·s tall (1.5 × the column). The DFSPH walls are the box's
//! floor and four sides sampled with particles s apart (`AkinciBoundary::for_box`, the
//! samples s/2 behind the wall surfaces); salva gets the same samples as a `Boundary`.
//! The box's top is not sampled: the liquid stays far below it during the run (pour's
//! geometric guard closes it all the same). The pour contenders run in
//! [`pour_sph::validation::tank::Tank`], the box tank of pour's validation cases.
//!
//! Every repetition runs each contender and thread count once, in a child process of
//! this program of its own (a fresh heap, and a peak RSS that is that contender's):
//! it builds the scene, runs untimed to the end of the warm-up, then times the span.
//! Contenders and thread counts alternate within the repetition, in an order rotated
//! from one repetition to the next, and the table gives medians. Each contender takes
//! its own time steps: the DFSPH ones the CFL step λ s/|v|max (λ = 0.4, at most 5 ms),
//! `paper` its own stable step (sound speed, acceleration, at most 4 ms).

use crate::salva_dam::SalvaDam;
use crate::stats::{median, peak_rss_bytes, pool, timed};
use anyhow::Context;
use glam::Vec3;
use pour_sph::boundary::AkinciBoundary;
use pour_sph::kernel::CubicSpline;
use pour_sph::math::Aabb;
use pour_sph::preset::{DfsphParams, LiquidModel, PairStorage, PaperParams};
use pour_sph::validation::dam_break::with_spacing;
use pour_sph::validation::tank::{Tank, lattice};

/// Options of `pour-bench dam-break`.
#[derive(clap::Args)]
pub struct DamBreakArgs {
    /// Particle counts of the column (about; see the module's doc).
    #[arg(long, value_delimiter = ',', default_values_t = [10_000, 100_000, 1_000_000])]
    pub sizes: Vec<usize>,
    /// Thread counts, each in its own rayon pool.
    #[arg(long, value_delimiter = ',', default_values_t = [1, 2])]
    pub threads: Vec<usize>,
    /// Contenders to run: `paper`, `dfsph` (pour's `water` DFSPH), `salva`.
    #[arg(long, value_delimiter = ',', default_values_t = [
        "paper".to_string(), "dfsph".to_string(), "salva".to_string()
    ])]
    pub contenders: Vec<String>,
    /// Largest column that salva runs (particles; larger sizes run pour alone).
    #[arg(long, default_value_t = usize::MAX)]
    pub salva_max_particles: usize,
    /// Timed repetitions of each contender and thread count.
    #[arg(long, default_value_t = 3)]
    pub reps: usize,
    /// Simulated time before the timed span (s), untimed.
    #[arg(long, default_value_t = 0.02)]
    pub warm_up_s: f64,
    /// Simulated time that is timed (s).
    #[arg(long, default_value_t = 0.04)]
    pub span_s: f64,
    /// Particle spacing s (m).
    #[arg(long, default_value_t = 0.025)]
    pub spacing_m: f32,
    /// Iteration limit of pour's constant-density solve (its divergence-free solve gets
    /// half): the preset's 100 by default; lower values are a what-if, not the preset.
    #[arg(long, default_value_t = DfsphParams::water().max_iterations)]
    pub pour_max_iterations: u32,
    /// How pour's DFSPH stores its fluid pairs: `gradients` (the preset's) or `indices`
    /// (memory and speed only; the same results).
    #[arg(long, default_value = "gradients")]
    pub pair_storage: PairStorage,
    /// Internal: run the first contender once at the first size and thread count in
    /// this process and print its sample as one JSON line (what each child run does).
    #[arg(long, hide = true)]
    pub one: bool,
}

/// The rest density of the bench's water (kg/m³).
const REST_DENSITY_KG_M3: f32 = 1000.0;
/// Gravity (m/s², along −z).
const GRAVITY_M_S2: f32 = 9.81;

/// Which solver.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Paper,
    Dfsph,
    Salva,
}

impl Kind {
    fn parse(name: &str) -> anyhow::Result<Self> {
        match name {
            "paper" => Ok(Kind::Paper),
            "dfsph" => Ok(Kind::Dfsph),
            "salva" => Ok(Kind::Salva),
            other => anyhow::bail!("unknown contender `{other}` (paper, dfsph, salva)"),
        }
    }

    fn cli_name(self) -> &'static str {
        match self {
            Kind::Paper => "paper",
            Kind::Dfsph => "dfsph",
            Kind::Salva => "salva",
        }
    }

    fn name(self) -> &'static str {
        match self {
            Kind::Paper => "pour paper",
            Kind::Dfsph => "pour DFSPH",
            Kind::Salva => "salva3d DFSPH",
        }
    }
}

/// The dam-break geometry for about `n` particles of spacing `s` (m).
struct DamScene {
    liquid: Vec<Vec3>,
    bounds: Aabb,
    wall_height_m: f32,
    /// Particles across the column's width, depth and height.
    column: [usize; 3],
}

impl DamScene {
    fn new(n: usize, s: f32) -> Self {
        let w = ((n as f64 / 2.0).cbrt().round() as usize).max(1);
        let d = ((n as f64 / (2 * w * w) as f64).round() as usize).max(1);
        let column = [w, d, 2 * w];
        let bounds = Aabb {
            min: Vec3::ZERO,
            max: Vec3::new(4.0 * w as f32 * s, d as f32 * s, 3.0 * w as f32 * s),
        };
        Self {
            liquid: lattice(Vec3::ZERO, column, s),
            bounds,
            wall_height_m: bounds.max.z - bounds.min.z,
            column,
        }
    }
}

/// pour's DFSPH parameters of the bench: `water` at spacing `s`, ρ0 = 1000 kg/m³,
/// g = 9.81 m/s²; the tolerances and limits of the preset (0.1 %, 0.1 %/s, 2–100).
fn dfsph_params(s: f32) -> DfsphParams {
    DfsphParams {
        particle_spacing_m: s,
        rest_density_kg_m3: REST_DENSITY_KG_M3,
        gravity_m_s2: GRAVITY_M_S2,
        ..DfsphParams::water()
    }
}

/// pour's `paper` preset at spacing `s` as the validation's dam break scales it: mass
/// ρ0 s³ and the support radius at the paper's ratio to the spacing (0.0457 m at
/// 0.0271 m, so 0.0421 m at 0.025 m); g = 9.81 m/s², everything else the preset's.
fn paper_model(s: f32) -> LiquidModel {
    with_spacing(
        LiquidModel::Paper(PaperParams {
            rest_density_kg_m3: REST_DENSITY_KG_M3,
            gravity_m_s2: GRAVITY_M_S2,
            ..PaperParams::default()
        }),
        s,
    )
}

/// A running contender.
enum Contender {
    Pour(Box<Tank>),
    Salva(Box<SalvaDam>),
}

impl Contender {
    fn new(
        kind: Kind,
        scene: &DamScene,
        s: f32,
        pour_max_iterations: u32,
        pair_storage: PairStorage,
    ) -> anyhow::Result<Self> {
        let model = match kind {
            Kind::Paper => paper_model(s),
            Kind::Dfsph => LiquidModel::Dfsph(DfsphParams {
                max_iterations: pour_max_iterations,
                pair_storage,
                ..dfsph_params(s)
            }),
            Kind::Salva => {
                let params = dfsph_params(s);
                let kernel = CubicSpline::new(params.support_radius_m());
                let walls = AkinciBoundary::for_box(scene.bounds, scene.wall_height_m, s, &kernel);
                return Ok(Contender::Salva(Box::new(SalvaDam::new(
                    params,
                    &scene.liquid,
                    walls.positions(),
                ))));
            }
        };
        let tank = Tank::new(model, scene.bounds, scene.wall_height_m, &scene.liquid)
            .context("building pour's tank")?;
        Ok(Contender::Pour(Box::new(tank)))
    }

    fn advance_to(&mut self, t_end_s: f64) -> anyhow::Result<()> {
        match self {
            Contender::Pour(t) => t.advance_to(t_end_s).context("pour's tank"),
            Contender::Salva(w) => w.advance_to(t_end_s),
        }
    }

    fn steps(&self) -> u64 {
        match self {
            Contender::Pour(t) => t.steps(),
            Contender::Salva(w) => w.steps(),
        }
    }

    fn time_s(&self) -> f64 {
        match self {
            Contender::Pour(t) => t.time_s(),
            Contender::Salva(w) => w.time_s(),
        }
    }

    /// (constant-density, divergence-free) iterations summed over all steps, where the
    /// solver reports them.
    fn iterations(&self, kind: Kind) -> Option<(u64, u64)> {
        match self {
            Contender::Pour(t) if kind == Kind::Dfsph => {
                let s = t.solver_stats();
                Some((s.density_iterations_total, s.divergence_iterations_total))
            }
            _ => None,
        }
    }

    /// Mean (ρ/ρ0 − 1)⁺ at the current positions, by the contender's own density sum
    /// (pour: its solver's, walls included; salva: [`SalvaDam::density_error`]).
    fn density_error(&mut self) -> anyhow::Result<f64> {
        match self {
            Contender::Pour(t) => {
                t.refresh_density().context("pour's density")?;
                let p = t.particles();
                let rho0 = REST_DENSITY_KG_M3;
                let sum: f64 = p
                    .density
                    .iter()
                    .map(|&rho| (rho / rho0 - 1.0).max(0.0) as f64)
                    .sum();
                Ok(sum / p.len().max(1) as f64)
            }
            Contender::Salva(w) => w.density_error(),
        }
    }
}

/// One timed span of one contender.
#[derive(Clone, Copy, Debug)]
struct Sample {
    wall_s: f64,
    steps: u64,
    simulated_s: f64,
    density_iterations: Option<f64>,
    divergence_iterations: Option<f64>,
    density_error: f64,
    peak_rss_bytes: Option<u64>,
}

impl Sample {
    fn to_json(self) -> serde_json::Value {
        serde_json::json!({
            "wall_s": self.wall_s,
            "steps": self.steps,
            "simulated_s": self.simulated_s,
            "density_iterations": self.density_iterations,
            "divergence_iterations": self.divergence_iterations,
            "density_error": self.density_error,
            "peak_rss_bytes": self.peak_rss_bytes,
        })
    }

    fn from_json(v: &serde_json::Value) -> anyhow::Result<Self> {
        let num = |key: &str| {
            v.get(key)
                .and_then(serde_json::Value::as_f64)
                .with_context(|| format!("`{key}` missing from the child's sample"))
        };
        let opt = |key: &str| v.get(key).and_then(serde_json::Value::as_f64);
        Ok(Self {
            wall_s: num("wall_s")?,
            steps: num("steps")? as u64,
            simulated_s: num("simulated_s")?,
            density_iterations: opt("density_iterations"),
            divergence_iterations: opt("divergence_iterations"),
            density_error: num("density_error")?,
            peak_rss_bytes: opt("peak_rss_bytes").map(|b| b as u64),
        })
    }
}

/// Builds contender `kind`, runs it untimed to the end of the warm-up and timed over the
/// span, in `pool`; the peak RSS is this process's (one contender per process).
fn run_once(
    kind: Kind,
    scene: &DamScene,
    args: &DamBreakArgs,
    pool: &rayon::ThreadPool,
) -> anyhow::Result<Sample> {
    pool.install(|| {
        let mut c = Contender::new(
            kind,
            scene,
            args.spacing_m,
            args.pour_max_iterations,
            args.pair_storage,
        )?;
        c.advance_to(args.warm_up_s)?;
        let (steps0, t0, it0) = (c.steps(), c.time_s(), c.iterations(kind));
        let (r, wall_s) = timed(|| c.advance_to(args.warm_up_s + args.span_s));
        r?;
        let steps = c.steps() - steps0;
        let per_step = |a: u64, b: u64| (b - a) as f64 / steps.max(1) as f64;
        let (density_iterations, divergence_iterations) = match (it0, c.iterations(kind)) {
            (Some(a), Some(b)) => (Some(per_step(a.0, b.0)), Some(per_step(a.1, b.1))),
            _ => (None, None),
        };
        let density_error = c.density_error()?;
        Ok(Sample {
            wall_s,
            steps,
            simulated_s: c.time_s() - t0,
            density_iterations,
            divergence_iterations,
            density_error,
            peak_rss_bytes: peak_rss_bytes(),
        })
    })
}

/// Runs one contender once in a new process of this program (`--one`), so that each
/// run starts from a fresh heap and its peak RSS is its own.
fn run_in_child(
    kind: Kind,
    n: usize,
    threads: usize,
    args: &DamBreakArgs,
) -> anyhow::Result<Sample> {
    let exe = std::env::current_exe().context("finding this program to run a child")?;
    let out = std::process::Command::new(exe)
        .args(["dam-break", "--one", "--contenders", kind.cli_name()])
        .arg(format!("--sizes={n}"))
        .arg(format!("--threads={threads}"))
        .arg(format!("--warm-up-s={}", args.warm_up_s))
        .arg(format!("--span-s={}", args.span_s))
        .arg(format!("--spacing-m={}", args.spacing_m))
        .arg(format!(
            "--pour-max-iterations={}",
            args.pour_max_iterations
        ))
        .arg(format!("--pair-storage={}", args.pair_storage.name()))
        .stderr(std::process::Stdio::inherit())
        .output()
        .context("starting a child run")?;
    anyhow::ensure!(
        out.status.success(),
        "the child run failed ({})",
        out.status
    );
    let text = String::from_utf8(out.stdout).context("the child's output is not UTF-8")?;
    let line = text.lines().last().context("the child printed nothing")?;
    Sample::from_json(&serde_json::from_str(line).context("parsing the child's sample")?)
}

/// Medians of one contender at one size and thread count.
struct Summary {
    kind: Kind,
    threads: usize,
    samples: Vec<Sample>,
}

impl Summary {
    fn median_of(&self, f: impl Fn(&Sample) -> f64) -> f64 {
        median(&self.samples.iter().map(f).collect::<Vec<_>>())
    }

    fn median_opt(&self, f: impl Fn(&Sample) -> Option<f64>) -> Option<f64> {
        let v: Vec<f64> = self.samples.iter().filter_map(f).collect();
        (!v.is_empty()).then(|| median(&v))
    }

    /// Wall time per simulated second (s/s).
    fn wall_per_simulated_s(&self) -> f64 {
        self.median_of(|s| s.wall_s / s.simulated_s)
    }
}

fn fmt_opt(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "–".to_string(), |x| format!("{x:.digits$}"))
}

/// Runs the benchmark and prints a table and one JSON line per contender, size and
/// thread count.
pub fn run(args: &DamBreakArgs) -> anyhow::Result<()> {
    let kinds: Vec<Kind> = args
        .contenders
        .iter()
        .map(|c| Kind::parse(c))
        .collect::<anyhow::Result<_>>()?;
    anyhow::ensure!(args.reps > 0, "--reps must be at least 1");
    if args.one {
        let (Some(&kind), Some(&n), Some(&threads)) =
            (kinds.first(), args.sizes.first(), args.threads.first())
        else {
            anyhow::bail!("--one needs a contender, a size and a thread count");
        };
        let sample = run_once(
            kind,
            &DamScene::new(n, args.spacing_m),
            args,
            &pool(threads)?,
        )?;
        println!("{}", sample.to_json());
        return Ok(());
    }
    anyhow::ensure!(
        args.span_s > 0.0 && args.warm_up_s >= 0.0,
        "--span-s must be positive and --warm-up-s not negative"
    );
    println!(
        "dam break, spacing {} m, warm-up {} s, timed span {} s, {} repetitions, contenders \
         and thread counts alternated (medians); pour DFSPH iteration limit {}, pairs stored: {}",
        args.spacing_m,
        args.warm_up_s,
        args.span_s,
        args.reps,
        args.pour_max_iterations,
        args.pair_storage.name()
    );
    let mut rows = Vec::new();
    for &n in &args.sizes {
        let scene = DamScene::new(n, args.spacing_m);
        let walls = AkinciBoundary::for_box(
            scene.bounds,
            scene.wall_height_m,
            args.spacing_m,
            &CubicSpline::new(2.0 * args.spacing_m),
        )
        .len();
        let here: Vec<Kind> = kinds
            .iter()
            .copied()
            .filter(|&k| k != Kind::Salva || scene.liquid.len() <= args.salva_max_particles)
            .collect();
        eprintln!(
            "{} particles (column {} × {} × {}), {walls} wall particles",
            scene.liquid.len(),
            scene.column[0],
            scene.column[1],
            scene.column[2]
        );
        let mut jobs: Vec<(Kind, usize)> = Vec::new();
        for &k in &here {
            for &t in &args.threads {
                jobs.push((k, t));
            }
        }
        let mut summaries: Vec<Summary> = jobs
            .iter()
            .map(|&(kind, threads)| Summary {
                kind,
                threads,
                samples: Vec::new(),
            })
            .collect();
        for rep in 0..args.reps {
            for k in 0..jobs.len() {
                let slot = (k + rep) % jobs.len();
                let (kind, t) = jobs[slot];
                let sample = run_in_child(kind, n, t, args)
                    .with_context(|| format!("{} at {n} particles, {t} threads", kind.name()))?;
                eprintln!(
                    "  rep {rep}: {:<14} {} threads: {:.3} s wall, {} steps",
                    kind.name(),
                    t,
                    sample.wall_s,
                    sample.steps
                );
                summaries[slot].samples.push(sample);
            }
        }
        rows.push((scene.liquid.len(), walls, summaries));
    }
    report(&rows);
    Ok(())
}

fn report(rows: &[(usize, usize, Vec<Summary>)]) {
    println!();
    println!(
        "| particles | threads | contender | steps | mean Δt (ms) | wall per simulated s (s) | particle-steps/s | density iterations/step | divergence iterations/step | density error (ρ/ρ0 − 1)⁺ at end (%) | peak RSS (MiB) | time pour / salva | throughput pour / salva |"
    );
    println!("|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    let mut json = Vec::new();
    for (particles, walls, summaries) in rows {
        for s in summaries {
            let salva = summaries
                .iter()
                .find(|o| o.kind == Kind::Salva && o.threads == s.threads)
                .map(Summary::wall_per_simulated_s);
            let wall = s.wall_per_simulated_s();
            let ratio = salva.filter(|_| s.kind != Kind::Salva).map(|w| wall / w);
            let steps = s.median_of(|x| x.steps as f64);
            let simulated = s.median_of(|x| x.simulated_s);
            let rate = s.median_of(|x| *particles as f64 * x.steps as f64 / x.wall_s);
            let rss = s.median_opt(|x| x.peak_rss_bytes.map(|b| b as f64 / (1u64 << 20) as f64));
            println!(
                "| {particles} | {} | {} | {steps:.0} | {:.2} | {wall:.1} | {rate:.0} | {} | {} | {:.3} | {} | {} | {} |",
                s.threads,
                s.kind.name(),
                1e3 * simulated / steps.max(1.0),
                fmt_opt(s.median_opt(|x| x.density_iterations), 1),
                fmt_opt(s.median_opt(|x| x.divergence_iterations), 1),
                100.0 * s.median_of(|x| x.density_error),
                fmt_opt(rss, 0),
                fmt_opt(ratio, 3),
                fmt_opt(ratio.map(|r| 1.0 / r), 2),
            );
            json.push(serde_json::json!({
                "bench": "dam-break",
                "contender": s.kind.name(),
                "particles": particles,
                "wall_particles": walls,
                "threads": s.threads,
                "steps_median": steps,
                "simulated_s_median": simulated,
                "wall_per_simulated_s_median": wall,
                "particle_steps_per_s_median": rate,
                "density_iterations_per_step_median": s.median_opt(|x| x.density_iterations),
                "divergence_iterations_per_step_median":
                    s.median_opt(|x| x.divergence_iterations),
                "density_error_at_end_median": s.median_of(|x| x.density_error),
                "peak_rss_bytes_median": s.median_opt(|x| x.peak_rss_bytes.map(|b| b as f64)),
                "time_ratio_pour_over_salva": ratio,
                "throughput_ratio_pour_over_salva": ratio.map(|r| 1.0 / r),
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
