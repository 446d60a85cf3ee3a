//! Benchmarks of the pour engine against peer libraries.
//!
//! One subcommand per benchmarked stage, each in its own module; `cases` holds the
//! particle sets they share and `stats` the timing and reporting helpers.
//!
//! ```text
//! cargo run --release -p pour-bench -- surface
//! cargo run --release -p pour-bench -- neighbors
//! cargo run --release -p pour-bench -- paper-step
//! cargo run --release -p pour-bench -- order
//! cargo run --release -p pour-bench -- dam-break
//! cargo run --release -p pour-bench -- moving-pour
//! ```

mod cases;
mod dam_break;
mod moving_pour;
mod neighbors;
mod order;
mod paper_step;
mod salva_dam;
mod stats;
mod surface;
mod variants;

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
    /// Neighbour search: pour's exact grid against splashsurf_lib on the same positions.
    Neighbors(neighbors::NeighborArgs),
    /// One step of pour's `paper` preset, as particle-steps per second, and its memory.
    PaperStep(paper_step::PaperStepArgs),
    /// The particles' memory order: creation, grid cells, or Z-order, from a shuffle.
    Order(order::OrderArgs),
    /// A dam break: pour's `paper` and DFSPH steps against salva3d's DFSPH, per
    /// simulated second.
    DamBreak(dam_break::DamBreakArgs),
    /// A cup of water moving against the same cup at rest: cost per particle-step and
    /// the DFSPH iterations of each, side by side.
    MovingPour(moving_pour::MovingPourArgs),
    /// Prototypes of the exact neighbour query, timed against each other.
    Variants(variants::VariantArgs),
}

fn main() -> anyhow::Result<()> {
    match Cli::parse().bench {
        Bench::Surface(args) => surface::run(&args),
        Bench::Neighbors(args) => neighbors::run(&args),
        Bench::PaperStep(args) => paper_step::run(&args),
        Bench::Order(args) => order::run(&args),
        Bench::Variants(args) => variants::run(&args),
        Bench::DamBreak(args) => dam_break::run(&args),
        Bench::MovingPour(args) => moving_pour::run(&args),
    }
}
