//! The `pour` command.

mod mesh_cmd;

use clap::Parser;

/// Simulate, mesh and render liquid poured into vessels.
#[derive(Parser)]
#[command(version, about)]
enum Command {
    /// Reconstruct surface meshes from particle files.
    Mesh(mesh_cmd::MeshArgs),
}

fn main() -> anyhow::Result<()> {
    match Command::parse() {
        Command::Mesh(args) => mesh_cmd::run(&args),
    }
}
