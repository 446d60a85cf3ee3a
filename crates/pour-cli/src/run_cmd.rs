//! `pour run`: simulate a scene and write its frames and summary.

use crate::frames::{Format, FrameData, FrameSink, OutputChoice, camera_record, split_formats};
use anyhow::Result;
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use pour_render::View;
use pour_sph::neighbors::NeighborMethod;
use pour_sph::preset::Preset;
use pour_sph::scene::{Overrides, Scene};
use pour_sph::simulation::Simulation;
use pour_sph::summary::RunSummary;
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
    /// Liquid preset, replacing the scene's: `paper`, `water`, `wine` or `water-wcsph`.
    #[arg(long, value_parser = parse_preset)]
    pub preset: Option<Preset>,
    /// File formats of the frames, comma-separated; each applies where it can:
    /// particles in `vtu`, `ply`, `bgeo`; surfaces and solids in `vtu`, `ply`, `obj`.
    /// `vtu` also writes `.pvd` collections whose times are the simulated seconds.
    #[arg(long, value_delimiter = ',', default_value = "vtu,ply")]
    pub formats: Vec<Format>,
    /// Do not reconstruct surfaces (`surface/`).
    #[arg(long)]
    pub no_surface: bool,
    /// Do not render pictures (`render/`, `pour.gif`, `contact_sheet.png`, `pour.mp4`).
    #[arg(long)]
    pub no_render: bool,
    /// What the pictures show: `surface` or `particles`.
    #[arg(long, default_value = "surface")]
    pub view: View,
    /// Print nothing but errors.
    #[arg(long)]
    pub quiet: bool,
}

fn parse_preset(s: &str) -> Result<Preset, String> {
    Preset::from_name(s).ok_or_else(|| {
        let names: Vec<String> = Preset::ALL
            .iter()
            .map(|p| format!("`{}`", p.name()))
            .collect();
        format!("`{s}`: expected one of {}", names.join(", "))
    })
}

fn parse_neighbors(s: &str) -> Result<NeighborMethod, String> {
    match s {
        "exact" => Ok(NeighborMethod::Exact),
        "paper-block" => Ok(NeighborMethod::PaperBlock),
        _ => Err(format!("`{s}`: expected `exact` or `paper-block`")),
    }
}

/// Loads the scene named or pointed to by `arg`. A built-in name wins over a file or
/// folder of that name in the working directory, unless `arg` looks like a path (has a
/// `/`, or ends in `.toml`): `pour run cube` is the built-in, `pour run ./cube` the file.
pub fn load_scene(arg: &str, overrides: &Overrides) -> Result<Scene> {
    let is_built_in = pour_sph::scene::BUILT_IN.iter().any(|(n, _)| *n == arg);
    let looks_like_path = arg.contains('/')
        || arg.contains(std::path::MAIN_SEPARATOR)
        || arg.to_ascii_lowercase().ends_with(".toml");
    if is_built_in && !looks_like_path {
        return Ok(Scene::built_in(arg, overrides)?);
    }
    let path = Path::new(arg);
    if !path.exists() {
        anyhow::bail!(
            "scene `{arg}`: no such file, and not a built-in scene ({})",
            pour_sph::scene::BUILT_IN.map(|(n, _)| n).join(", ")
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
    let (particle_formats, mesh_formats) = split_formats(&args.formats)?;
    let choice = OutputChoice {
        particles: particle_formats,
        meshes: mesh_formats,
        surface: !args.no_surface,
        render: !args.no_render,
        view: args.view,
    };
    let mut sink = FrameSink::new(&out, &scene, choice, scene.camera)?;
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
    let mut sim = Simulation::new(scene)?;
    let started = Instant::now();
    let mut sim_wall = 0.0;
    for frame in 0..=frames {
        let t = frame as f64 / fps;
        let sim_started = Instant::now();
        sim.advance_to(t)?;
        sim_wall += sim_started.elapsed().as_secs_f64();
        if frame == 0 {
            sim.refresh_density()?;
        }
        let p = sim.particles();
        let data = FrameData {
            time_s: t,
            position: &p.position,
            velocity: &p.velocity,
        };
        sink.frame(frame, &data, Some(p))?;
        log.frame(frame, frames, sim.time_s(), sim.particles().len());
    }
    let wall = started.elapsed().as_secs_f64();
    log.finish();
    let mut summary = RunSummary::of(&mut sim, frames + 1, sim_wall);
    summary.camera = Some(camera_record(&sink.camera()));
    summary.formats = format_names(&args.formats);
    let json = serde_json::to_string_pretty(&summary)?;
    let summary_path = out.join("summary.json");
    pour_sph::io::write_atomic(&summary_path, |w| {
        use std::io::Write;
        w.write_all(json.as_bytes())?;
        w.write_all(b"\n")
    })?;
    for note in sink.finish()? {
        log.line(&format!("pour: {note}"));
    }
    log.line(&format!(
        "pour: done in {wall:.1} s ({:.1} s simulating, {} steps); {} of {} particles in the vessel; max density error {:.1} %; summary in {}",
        sim_wall,
        summary.run.steps,
        summary.particle_count - summary.particles_outside_vessel,
        summary.particle_count,
        100.0 * summary.max_density_error,
        summary_path.display()
    ));
    Ok(())
}

/// The names of `formats`, as `--formats` takes them.
fn format_names(formats: &[Format]) -> Vec<String> {
    use clap::ValueEnum;
    formats
        .iter()
        .filter_map(|f| f.to_possible_value().map(|v| v.get_name().to_owned()))
        .collect()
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
