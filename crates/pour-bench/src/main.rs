//! Benchmarks of the pour engine against peer libraries.
//!
//! One subcommand per benchmarked stage, each in its own module; `cases` holds the
//! particle sets they share and `stats` the timing and reporting helpers.
//!
//! ```text
//! cargo run --release -p pour-bench -- surface
//! ```

mod cases;
mod stats;
mod surface;

use clap::{Parser, Subcommand};

/// Benchmarks of pour against peer libraries.
#[derive(Parser)]
#[command(version, about)]
struct Cli {
    #[command(subcommand)]
    bench: Bench,
}

#[derive(Subcommand)]
enum Bench {
    /// Surface reconstruction: pour against splashsurf_lib on the same particles.
    Surface(surface::SurfaceArgs),
}

fn main() -> anyhow::Result<()> {
    match Cli::parse().bench {
        Bench::Surface(args) => surface::run(&args),
    }
}
