//! `pour render DIR`: re-render the frames of an earlier `pour run` from its particle
//! files, with another camera, resolution or view.

use crate::frames::{FrameData, FrameSink, OutputChoice};
use anyhow::{Context, Result, bail};
use clap::Args;
use pour_render::View;
use pour_sph::io::{ParticleFormat, read_particle_frame};
use pour_sph::math::Vec3;
use pour_sph::summary::RunSummary;
use std::path::PathBuf;

/// Options of `pour render`.
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// The output folder of a `pour run` (it holds summary.json and particles/).
    pub dir: PathBuf,
    /// What the pictures show: `surface` or `particles`.
    #[arg(long, default_value = "surface")]
    pub view: View,
    /// Image width (pixels).
    #[arg(long)]
    pub width: Option<u32>,
    /// Image height (pixels).
    #[arg(long)]
    pub height: Option<u32>,
    /// Camera position `x,y,z` (m).
    #[arg(long, value_parser = parse_vec3)]
    pub camera: Option<Vec3>,
    /// Point the camera looks at, `x,y,z` (m).
    #[arg(long, value_parser = parse_vec3)]
    pub target: Option<Vec3>,
    /// Vertical field of view (degrees).
    #[arg(long)]
    pub fov: Option<f32>,
    /// Also rewrite the surface meshes (`surface/`).
    #[arg(long)]
    pub surface: bool,
}

fn parse_vec3(s: &str) -> Result<Vec3, String> {
    let v: Vec<f32> = s
        .split(',')
        .map(|c| c.trim().parse::<f32>().map_err(|e| format!("`{c}`: {e}")))
        .collect::<Result<_, _>>()?;
    match v[..] {
        [x, y, z] if v.iter().all(|c| c.is_finite()) => Ok(Vec3::new(x, y, z)),
        _ => Err(format!("`{s}`: expected three finite numbers x,y,z")),
    }
}

/// Runs `pour render`.
pub fn run(args: &RenderArgs) -> Result<()> {
    let summary_path = args.dir.join("summary.json");
    let text = std::fs::read_to_string(&summary_path)
        .with_context(|| format!("{}: cannot read the run's summary", summary_path.display()))?;
    let summary: RunSummary = serde_json::from_str(&text)
        .with_context(|| format!("{}: not a pour summary", summary_path.display()))?;
    let scene = summary.scene;
    let mut camera = scene.camera;
    camera.width_px = args.width.or(camera.width_px);
    camera.height_px = args.height.or(camera.height_px);
    camera.position_m = args.camera.or(camera.position_m);
    camera.target_m = args.target.or(camera.target_m);
    camera.fov_deg = args.fov.or(camera.fov_deg);
    for (name, v) in [("--width", camera.width_px), ("--height", camera.height_px)] {
        if matches!(v, Some(px) if !(16..=8192).contains(&px)) {
            bail!("{name}: expected 16 to 8192 pixels");
        }
    }
    if matches!(camera.fov_deg, Some(f) if !(f.is_finite() && f > 1.0 && f < 170.0)) {
        bail!("--fov: expected 1 to 170 degrees");
    }
    let frames = scene.frame_count();
    // The particle files of frame `i`, in whichever format the run wrote.
    let frame_path = |i: usize| {
        let dir = args.dir.join("particles");
        [
            ParticleFormat::Ply,
            ParticleFormat::Vtu,
            ParticleFormat::Bgeo,
        ]
        .iter()
        .map(|f| dir.join(format!("frame_{i:05}.{}", f.extension())))
        .find(|p| p.is_file())
    };
    for i in 0..=frames {
        let Some(path) = frame_path(i) else {
            bail!(
                "{}: frame {i} is missing (no .ply, .vtu or .bgeo); the scene has {} frames",
                args.dir.join("particles").display(),
                frames + 1
            );
        };
        // Every frame is read before anything is replaced, so a damaged run folder
        // keeps its old pictures.
        read_particle_frame(&path)?;
    }
    let mesh_formats: Vec<pour_sph::io::mesh_io::MeshFormat> =
        pour_sph::io::mesh_io::MeshFormat::ALL
            .into_iter()
            .filter(|f| {
                summary.formats.is_empty() || summary.formats.iter().any(|n| n == f.extension())
            })
            .collect();
    let choice = OutputChoice {
        particles: Vec::new(),
        meshes: mesh_formats,
        surface: args.surface,
        render: true,
        view: args.view,
    };
    let mut sink = FrameSink::new(&args.dir, &scene, choice, camera)?;
    for i in 0..=frames {
        let path = frame_path(i).with_context(|| format!("frame {i} disappeared"))?;
        let frame = read_particle_frame(&path)?;
        let data = FrameData {
            time_s: i as f64 / scene.fps,
            position: &frame.position,
            velocity: &frame.velocity,
        };
        sink.frame(i, &data, None)?;
    }
    for note in sink.finish()? {
        eprintln!("pour: {note}");
    }
    Ok(())
}
