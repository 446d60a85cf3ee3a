//! The `pour` command line: argument parsing, progress and files around the `pour`
//! library. [`run`] is what the binary calls, so tests call the same code users run.

/// `println!` that does not panic when standard output is closed (`pour scenes | head
/// -1`): a line nobody reads is dropped.
#[macro_export]
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout().lock(), $($arg)*);
    }};
}

mod bench_cmd;
mod frames;
mod interrupt;
mod mesh_cmd;
mod plot;
mod render_cmd;
mod run_cmd;
mod run_folder;
mod validate_cmd;

use anyhow::Result;
use clap::{Parser, Subcommand};
use std::ffi::OsString;
use std::process::ExitCode;

pub use bench_cmd::BenchArgs;
pub use mesh_cmd::MeshArgs;
pub use render_cmd::RenderArgs;
pub use run_cmd::RunArgs;
pub use validate_cmd::ValidateArgs;

/// Simulate liquid poured into vessels (SPH), reconstruct its surface, render it.
#[derive(Debug, Parser)]
#[command(name = "pour", version, about, long_about = None)]
pub struct Cli {
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, global = true)]
    pub threads: Option<usize>,
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run a scene: a built-in name or a scene file (default: the built-in `glass`).
    Run(RunArgs),
    /// List the built-in scenes.
    Scenes,
    /// Reconstruct surface meshes from a particle file or a folder of frames.
    Mesh(MeshArgs),
    /// Re-render the frames of a run's output folder.
    Render(RenderArgs),
    /// Measure the speed of one SPH step and of the neighbour search.
    Bench(BenchArgs),
    /// Run a validation case (dam-break, hydrostatic, fill) and write its figures and plot.
    Validate(ValidateArgs),
}

/// The upper limit of `--threads` is four per core, and never below this.
const MAX_THREADS_AT_LEAST: usize = 64;

/// Runs the command line `args` (program name first).
pub fn run(args: impl IntoIterator<Item = OsString>) -> Result<()> {
    let cli = Cli::try_parse_from(args)?;
    if let Some(n) = cli.threads {
        // More threads than a few per core only add start-up and scheduling: 10⁵ of
        // them took minutes to start before any work.
        let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
        let most = (4 * cores).max(MAX_THREADS_AT_LEAST);
        if n == 0 || n > most {
            anyhow::bail!("--threads {n}: expected 1 to {most} (this machine has {cores} cores)");
        }
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .map_err(|e| anyhow::anyhow!("--threads: {e}"))?;
    }
    match cli.command {
        Command::Run(args) => run_cmd::run(&args),
        Command::Scenes => {
            for (name, _) in pour_sph::scene::BUILT_IN {
                let scene = pour_sph::scene::Scene::built_in(name, &Default::default())?;
                crate::outln!("{name:<10} {}", scene.description);
            }
            Ok(())
        }
        Command::Bench(args) => bench_cmd::run(&args),
        Command::Mesh(args) => mesh_cmd::run(&args),
        Command::Render(args) => render_cmd::run(&args),
        Command::Validate(args) => validate_cmd::run(&args),
    }
}

/// A command stopped by Ctrl-C: what was kept, and how to go on. Exit code 130.
#[derive(Debug)]
pub struct Interrupted(pub String);

impl std::fmt::Display for Interrupted {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Interrupted {}

/// [`run`], with errors printed as `pour: error: ...` and a non-zero exit code.
pub fn main_with_args(args: impl IntoIterator<Item = OsString>) -> ExitCode {
    match run(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            if let Some(clap_err) = e.downcast_ref::<clap::Error>() {
                let _ = clap_err.print();
                return if clap_err.use_stderr() {
                    ExitCode::from(2)
                } else {
                    ExitCode::SUCCESS
                };
            }
            if let Some(stop) = e.downcast_ref::<Interrupted>() {
                eprintln!("pour: {stop}");
                return ExitCode::from(130);
            }
            eprintln!("pour: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
