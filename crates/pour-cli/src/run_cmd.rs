//! `pour run`: simulate a scene and write its frames and summary.

use crate::frames::{Format, FrameData, FrameSink, OutputChoice, camera_record, split_formats};
use crate::run_folder::{CHECKPOINT, MANIFEST, Outputs, RunFolder, RunState};
use anyhow::Result;
use anyhow::bail;
use clap::Args;
use clap::ValueEnum;
use indicatif::{ProgressBar, ProgressStyle};
use pour_render::View;
use pour_sph::io::ParticleFrame;
use pour_sph::math::Vec3;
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
    /// Quick-look quality: pictures at half size without anti-aliasing and surfaces on a
    /// grid twice as coarse; the simulation and the particle files are the same.
    #[arg(long)]
    pub preview: bool,
    /// Write a checkpoint every N frames (0: never), from which `--resume` continues.
    #[arg(long, value_name = "N", default_value_t = 10)]
    pub checkpoint_every: usize,
    /// Continue the interrupted or killed run in DIR from its last checkpoint (the scene,
    /// formats and folder are the run's own); the frames it writes are byte for byte
    /// those of a run that never stopped.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["out", "particles", "duration", "fps", "neighbors", "preset", "formats", "no_surface", "no_render", "view"])]
    pub resume: Option<PathBuf>,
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
    // All pairs is for tests, not offered on the command line.
    match NeighborMethod::from_name(s) {
        Some(m) if m != NeighborMethod::BruteForce => Ok(m),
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

/// Runs `pour run` (or, with `--resume`, continues an interrupted one).
pub fn run(args: &RunArgs) -> Result<()> {
    crate::interrupt::install();
    let mut log = Log::new(args.quiet);
    let (folder, scene, formats, resume_after) = match &args.resume {
        Some(dir) => {
            let folder = RunFolder::open_existing(dir)?;
            let m = &folder.manifest;
            if m.state == RunState::Complete {
                bail!("{}: the run is complete: nothing to resume", dir.display());
            }
            let formats = m
                .formats
                .iter()
                .map(|f| {
                    Format::from_str(f, true).map_err(|_| {
                        anyhow::anyhow!("{}: unknown format `{f}` in {MANIFEST}", dir.display())
                    })
                })
                .collect::<Result<Vec<Format>>>()?;
            let (scene, resume) = (m.scene.clone(), m.checkpoint_frame);
            match resume {
                Some(k) => log.line(&format!(
                    "pour: resuming {} after frame {k} (its last checkpoint; {} of {} frames were written)",
                    dir.display(),
                    m.frames_written,
                    m.frames_planned
                )),
                None => log.line(&format!(
                    "pour: {} has no checkpoint yet: running it again from the start",
                    dir.display()
                )),
            }
            (folder, scene, formats, resume)
        }
        None => {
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
            split_formats(&args.formats)?;
            let outputs = Outputs {
                surface: !args.no_surface,
                render: !args.no_render,
                view: match args.view {
                    View::Surface => "surface".into(),
                    View::Particles => "particles".into(),
                },
            };
            let (folder, note) =
                RunFolder::start_run(&out, &scene, format_names(&args.formats), outputs)?;
            if let Some(note) = note {
                log.line(&format!("pour: {note}"));
            }
            (folder, scene, args.formats.clone(), None)
        }
    };
    let dir = folder.dir().to_path_buf();
    let (particle_formats, mesh_formats) = split_formats(&formats)?;
    // A resumed run writes what the run wrote.
    let m = &folder.manifest;
    let choice = OutputChoice {
        particles: particle_formats,
        meshes: mesh_formats,
        surface: m.surface,
        render: m.render,
        view: m.view.parse::<View>().unwrap_or(args.view),
        preview: args.preview,
    };
    let frames = scene.frame_count();
    let mut sink = FrameSink::new(
        folder,
        &scene,
        choice,
        scene.camera,
        frames + 1,
        resume_after,
    )?;
    log.start(frames as u64 + 1);
    log.line(&format!(
        "pour: scene `{}` ({}), {} particles, {:.2} s at {} fps, neighbours {}, into {}",
        scene.name,
        scene
            .solids
            .iter()
            .filter(|s| s.container)
            .map(|s| s.name.as_str())
            .collect::<Vec<_>>()
            .join(", "),
        scene.particle_count(),
        scene.duration_s,
        scene.fps,
        scene.neighbors.name(),
        dir.display()
    ));
    let started = Instant::now();
    let mut sim_wall = 0.0;
    let mut sim = match resume_after {
        Some(_) => {
            let path = dir.join(CHECKPOINT);
            let bytes = pour_sph::io::read_limited(&path)?;
            Simulation::from_checkpoint(scene.clone(), &bytes, &path.display().to_string())?
        }
        None => Simulation::new(scene.clone())?,
    };
    let settling = sim.settling();
    if settling.steps > 0 && resume_after.is_none() {
        use pour_sph::simulation::{SETTLE_MAX_S, SETTLED_SPEED_M_S};
        let outcome = if settling.last_speed_m_s < SETTLED_SPEED_M_S {
            "settled".to_string()
        } else {
            format!("did not settle below {SETTLED_SPEED_M_S} m/s in the {SETTLE_MAX_S} s allowed")
        };
        log.line(&format!(
            "pour: the fills {outcome} before time zero: {} steps ({:.2} s), the fastest particle {:.3} m/s after the first, {:.3} m/s after the last",
            settling.steps,
            settling.duration_s,
            settling.first_speed_m_s,
            settling.last_speed_m_s
        ));
    }
    let first = resume_after.map_or(0, |k| k + 1);
    let outcome = simulate(
        &mut sim,
        &mut sink,
        first,
        frames,
        args.checkpoint_every,
        &log,
        &mut sim_wall,
    );
    let stopped = match outcome {
        Ok(None) => None,
        Ok(Some(frame)) => Some(frame),
        Err(e) => {
            log.finish();
            // The last frame's pictures finish (or fail) first; the first error is
            // the one reported.
            let _ = sink.settle();
            let folder = sink.folder_mut();
            folder.finish(RunState::Failed, Some(format!("{e:#}")))?;
            return Err(e);
        }
    };
    if let Some(frame) = stopped {
        log.finish();
        // The frames whose pictures are written are the complete ones.
        if let Err(e) = sink.settle() {
            sink.folder_mut()
                .finish(RunState::Failed, Some(format!("{e:#}")))?;
            return Err(e);
        }
        let folder = sink.folder_mut();
        let written = folder.manifest.frames_written;
        let resume = match folder.manifest.checkpoint_frame {
            Some(k) => format!(
                "`pour run --resume {}` continues after frame {k}",
                dir.display()
            ),
            None => format!(
                "no checkpoint yet; `pour run --resume {}` runs it again",
                dir.display()
            ),
        };
        let message = format!(
            "interrupted at t = {:.3} s (frame {frame}): frames 0 to {} of {} are complete in {}; {resume}",
            sim.time_s(),
            written.saturating_sub(1),
            frames + 1,
            dir.display()
        );
        folder.finish(RunState::Interrupted, Some(message.clone()))?;
        return Err(crate::Interrupted(message).into());
    }
    log.finish();
    let mut summary = RunSummary::of(&mut sim, frames + 1, sim_wall);
    summary.camera = Some(camera_record(&sink.camera()));
    summary.formats = format_names(&formats);
    summary.readouts = sink.last_readout().cloned();
    let summary_path = dir.join("summary.json");
    sink.folder_mut().add("summary.json");
    let (notes, mut folder, times) = sink.finish()?;
    for note in notes {
        log.line(&format!("pour: {note}"));
    }
    let wall = started.elapsed().as_secs_f64();
    let stages = [
        ("simulate", sim_wall),
        ("surface", times.surface_s),
        ("render", times.render_s),
        ("encode", times.encode_s),
        ("files", times.files_s),
    ];
    summary.stage_times_s = stages.iter().map(|(k, v)| (k.to_string(), *v)).collect();
    summary.stage_times_s.insert("total".into(), wall);
    let json = serde_json::to_string_pretty(&summary)?;
    pour_sph::io::write_atomic(&summary_path, |w| {
        use std::io::Write;
        w.write_all(json.as_bytes())?;
        w.write_all(b"\n")
    })?;
    // A complete run needs no checkpoint.
    if folder.manifest.checkpoint_frame.take().is_some() {
        let _ = std::fs::remove_file(dir.join(CHECKPOINT));
        folder.forget(CHECKPOINT);
    }
    folder.finish(RunState::Complete, None)?;
    let per_stage: Vec<String> = stages
        .iter()
        .map(|(k, v)| format!("{k} {v:.1} s"))
        .collect();
    log.line(&format!("pour: time per stage: {}", per_stage.join(", ")));
    log.line(&format!(
        "pour: done in {wall:.1} s ({} steps); {} of {} particles in the vessel; densest particle {:+.2} % over the rest density; summary in {}",
        summary.run.steps,
        summary.particle_count - summary.particles_outside_vessel,
        summary.particle_count,
        100.0 * summary.max_compression,
        summary_path.display()
    ));
    Ok(())
}

/// What the simulation hands the writer for one frame.
enum Job {
    /// Frame `index` at `time_s`: the particles in memory order (as the surface and the
    /// pictures take them) and in id order (for the files).
    Frame {
        index: usize,
        time_s: f64,
        position: Vec<Vec3>,
        velocity: Vec<Vec3>,
        solids: Vec<pour_sph::solid::SolidState>,
        particles: ParticleFrame,
    },
    /// A checkpoint taken after frame `frame`.
    Checkpoint { frame: usize, bytes: Vec<u8> },
}

/// Simulates frames `first..=last` into `sink`, with a checkpoint every `every` frames.
/// Frames are a pipeline: while frame k is meshed, rendered and written on a second
/// thread, the simulation goes on to frame k + 1 (the work is the same, so are the
/// files). Returns the frame at which Ctrl-C stopped it, if it did.
fn simulate(
    sim: &mut Simulation,
    sink: &mut FrameSink,
    first: usize,
    last: usize,
    every: usize,
    log: &Log,
    sim_wall: &mut f64,
) -> Result<Option<usize>> {
    let fps = sim.scene().fps;
    let (jobs, queue) = std::sync::mpsc::sync_channel::<Job>(1);
    std::thread::scope(|scope| {
        let writer = scope.spawn(move || -> Result<()> {
            for job in queue {
                match job {
                    Job::Frame {
                        index,
                        time_s,
                        position,
                        velocity,
                        solids,
                        particles,
                    } => {
                        let data = FrameData {
                            time_s,
                            position: &position,
                            velocity: &velocity,
                            solids: Some(&solids),
                        };
                        sink.frame(index, &data, Some(&particles))?;
                    }
                    Job::Checkpoint { frame, bytes } => sink.checkpoint(frame, &bytes)?,
                }
            }
            Ok(())
        });
        let simulated = (|| -> Result<Option<usize>> {
            for frame in first..=last {
                let t = frame as f64 / fps;
                let sim_started = Instant::now();
                // As `advance_to`, step by step, so that Ctrl-C stops between two steps.
                while sim.time_s() < t - 1e-12 {
                    if crate::interrupt::requested() {
                        return Ok(Some(frame));
                    }
                    sim.step(t)?;
                }
                if frame == 0 {
                    sim.refresh_density()?;
                }
                let p = sim.particles();
                let job = Job::Frame {
                    index: frame,
                    time_s: t,
                    position: p.position.clone(),
                    velocity: p.velocity.clone(),
                    solids: sim.solid_states().to_vec(),
                    particles: ParticleFrame::of(p),
                };
                *sim_wall += sim_started.elapsed().as_secs_f64();
                // A closed queue means the writer failed: its error is returned below.
                if jobs.send(job).is_err() {
                    return Ok(None);
                }
                if every > 0 && frame > 0 && frame % every == 0 && frame < last {
                    let job = Job::Checkpoint {
                        frame,
                        bytes: sim.checkpoint(),
                    };
                    if jobs.send(job).is_err() {
                        return Ok(None);
                    }
                }
                log.frame(frame, last, sim.time_s(), sim.particles().len());
            }
            Ok(None)
        })();
        drop(jobs);
        let written = writer
            .join()
            .map_err(|_| anyhow::anyhow!("the frame writer stopped unexpectedly"))?;
        // A writer's error comes first: it is why the simulation stopped sending.
        written?;
        simulated
    })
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
    fn new(quiet: bool) -> Self {
        Self { bar: None, quiet }
    }

    /// Shows a progress bar of `len` frames on a terminal.
    fn start(&mut self, len: u64) {
        self.bar = (!self.quiet && std::io::stderr().is_terminal()).then(|| {
            let bar = ProgressBar::new(len);
            bar.set_style(
                ProgressStyle::with_template(
                    "{bar:40} {pos}/{len} frames {msg} [{elapsed} < {eta}]",
                )
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            bar
        });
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
