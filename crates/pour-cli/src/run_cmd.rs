//! `pour run`: simulate a scene and write its frames and summary.

use anyhow::{Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use pour::io::ply::write_particle_frame;
use pour::neighbors::NeighborMethod;
use pour::preset::Preset;
use pour::scene::{Overrides, Scene};
use pour::simulation::Simulation;
use pour::summary::RunSummary;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Options of `pour run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// A built-in scene name (see `pour scenes`) or a path to a scene file.
    #[arg(default_value = "glass")]
    pub scene: String,
    /// Output folder (default: `out/<scene name>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Total particle count, shared among the scene's sources.
    #[arg(long)]
    pub particles: Option<usize>,
    /// Simulated time (s).
    #[arg(long)]
    pub duration: Option<f64>,
    /// Output frames per second.
    #[arg(long)]
    pub fps: Option<f64>,
    /// Neighbour search: `exact` or the paper's `paper-block`.
    #[arg(long, value_parser = parse_neighbors)]
    pub neighbors: Option<NeighborMethod>,
    /// Liquid preset, replacing the scene's: `paper`, `water` or `wine`.
    #[arg(long, value_parser = parse_preset)]
    pub preset: Option<Preset>,
    /// Print nothing but errors.
    #[arg(long)]
    pub quiet: bool,
}

fn parse_preset(s: &str) -> Result<Preset, String> {
    Preset::from_name(s).ok_or_else(|| format!("`{s}`: expected `paper`, `water` or `wine`"))
}

fn parse_neighbors(s: &str) -> Result<NeighborMethod, String> {
    match s {
        "exact" => Ok(NeighborMethod::Exact),
        "paper-block" => Ok(NeighborMethod::PaperBlock),
        _ => Err(format!("`{s}`: expected `exact` or `paper-block`")),
    }
}

/// Loads the scene named or pointed to by `arg`.
pub fn load_scene(arg: &str, overrides: &Overrides) -> Result<Scene> {
    let is_built_in = pour::scene::BUILT_IN.iter().any(|(n, _)| *n == arg);
    let path = Path::new(arg);
    if is_built_in && !path.exists() {
        return Ok(Scene::built_in(arg, overrides)?);
    }
    if !path.exists() {
        anyhow::bail!(
            "scene `{arg}`: no such file, and not a built-in scene ({})",
            pour::scene::BUILT_IN.map(|(n, _)| n).join(", ")
        );
    }
    Ok(Scene::from_file(path, overrides)?)
}

/// Runs `pour run`.
pub fn run(args: &RunArgs) -> Result<()> {
    let overrides = Overrides {
        particles: args.particles,
        duration_s: args.duration,
        fps: args.fps,
        neighbors: args.neighbors,
        preset: args.preset,
    };
    let scene = load_scene(&args.scene, &overrides)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| Path::new("out").join(&scene.name));
    let particles_dir = out.join("particles");
    std::fs::create_dir_all(&particles_dir).with_context(|| {
        format!(
            "cannot create the output folder {}",
            particles_dir.display()
        )
    })?;
    remove_stale_frames(&particles_dir)?;

    let frames = scene.frame_count();
    let log = Log::new(frames as u64 + 1, args.quiet);
    log.line(&format!(
        "pour: scene `{}` ({}), {} particles, {:.2} s at {} fps, neighbours {}, into {}",
        scene.name,
        scene.vessel.shape.name(),
        scene.particle_count(),
        scene.duration_s,
        scene.fps,
        scene.neighbors.name(),
        out.display()
    ));
    let fps = scene.fps;
    let mut sim = Simulation::new(scene);
    let started = Instant::now();
    for frame in 0..=frames {
        let t = frame as f64 / fps;
        sim.advance_to(t)?;
        if frame == 0 {
            sim.refresh_density()?;
        }
        let path = particles_dir.join(format!("frame_{frame:05}.ply"));
        write_particle_frame(&path, sim.particles())?;
        log.frame(frame, frames, sim.time_s(), sim.particles().len());
    }
    let wall = started.elapsed().as_secs_f64();
    log.finish();
    let summary = RunSummary::of(&mut sim, frames + 1, wall);
    let json = serde_json::to_string_pretty(&summary)?;
    let summary_path = out.join("summary.json");
    pour::io::write_atomic(&summary_path, |w| {
        use std::io::Write;
        w.write_all(json.as_bytes())?;
        w.write_all(b"\n")
    })?;
    log.line(&format!(
        "pour: done: {} steps in {:.1} s; {} of {} particles in the vessel; max density error {:.1} %; summary in {}",
        summary.run.steps,
        wall,
        summary.particle_count - summary.particles_outside_vessel,
        summary.particle_count,
        100.0 * summary.max_density_error,
        summary_path.display()
    ));
    Ok(())
}

/// Removes `frame_NNNNN.*` files of an earlier run, so a shorter run leaves no old frames.
pub fn remove_stale_frames(dir: &Path) -> Result<()> {
    for entry in std::fs::read_dir(dir).with_context(|| format!("cannot read {}", dir.display()))? {
        let path = entry?.path();
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        let stem = name.split('.').next().unwrap_or("");
        if stem.len() == 11
            && stem.starts_with("frame_")
            && stem[6..].bytes().all(|b| b.is_ascii_digit())
        {
            std::fs::remove_file(&path)
                .with_context(|| format!("cannot remove {}", path.display()))?;
        }
    }
    Ok(())
}

/// A progress bar on a terminal, plain log lines otherwise.
struct Log {
    bar: Option<ProgressBar>,
    quiet: bool,
}

impl Log {
    fn new(len: u64, quiet: bool) -> Self {
        let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
            let bar = ProgressBar::new(len);
            bar.set_style(
                ProgressStyle::with_template(
                    "{bar:40} {pos}/{len} frames {msg} [{elapsed} < {eta}]",
                )
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            bar
        });
        Self { bar, quiet }
    }

    fn line(&self, s: &str) {
        if self.quiet {
            return;
        }
        match &self.bar {
            Some(bar) => bar.println(s),
            None => eprintln!("{s}"),
        }
    }

    fn frame(&self, frame: usize, frames: usize, t: f64, n: usize) {
        match &self.bar {
            Some(bar) => {
                bar.set_position(frame as u64 + 1);
                bar.set_message(format!("t = {t:.2} s, {n} particles"));
            }
            None if !self.quiet && (frame.is_multiple_of(25) || frame == frames) => {
                eprintln!("pour: frame {frame}/{frames}, t = {t:.2} s, {n} particles");
            }
            None => {}
        }
    }

    fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}
