//! `pour render DIR`: re-render the frames of an earlier `pour run` from its particle
//! files, with another camera, resolution or view.

use crate::frames::{FrameData, FrameSink, OutputChoice};
use crate::run_folder::{RunFolder, RunState};
use anyhow::{Context, Result, bail};
use clap::Args;
use pour_render::View;
use pour_sph::io::mesh_io::MeshFormat;
use pour_sph::io::{ParticleFormat, read_particle_frame};
use pour_sph::math::Vec3;
use std::path::PathBuf;

/// Options of `pour render`.
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// The output folder of a `pour run` (it holds pour-run.json and particles/).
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
    crate::interrupt::install();
    let folder = RunFolder::open_existing(&args.dir)?;
    let m = &folder.manifest;
    let scene = m.scene.clone();
    // A run that did not complete is rendered as far as its frames are whole.
    let frames = match m.state {
        RunState::Complete => m.frames_planned,
        _ => m.frames_written,
    };
    if frames == 0 {
        bail!(
            "{}: the run wrote no complete frame ({:?}: {})",
            args.dir.display(),
            m.state,
            m.message.as_deref().unwrap_or("no message")
        );
    }
    if m.state != RunState::Complete {
        eprintln!(
            "pour: the run in {} is {} ({}): rendering its {frames} complete frames of {}",
            args.dir.display(),
            match m.state {
                RunState::Failed => "failed",
                _ => "interrupted",
            },
            m.message.as_deref().unwrap_or("no message"),
            m.frames_planned
        );
    }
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
    // As a scene file's camera is checked (its field of view 1° to 170° inclusive, its
    // points within 10 km, apart from each other).
    if matches!(camera.fov_deg, Some(f) if !(f.is_finite() && (1.0..=170.0).contains(&f))) {
        bail!("--fov: expected 1 to 170 degrees");
    }
    for (name, v) in [
        ("--camera", camera.position_m),
        ("--target", camera.target_m),
    ] {
        if let Some(v) = v
            && !(v.is_finite() && v.abs().max_element() <= 1.0e4)
        {
            bail!(
                "--{}: expected a point within 10000 m of the origin, got {v}",
                &name[2..]
            );
        }
    }
    if let (Some(a), Some(b)) = (camera.position_m, camera.target_m)
        && a.distance(b) < 1e-3
    {
        bail!(
            "--target: the camera looks at its own position: expected a target apart from the camera's"
        );
    }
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
    for i in 0..frames {
        let Some(path) = frame_path(i) else {
            bail!(
                "{}: frame {i} is missing (no .ply, .vtu or .bgeo), though the run's manifest lists {frames} frames",
                args.dir.join("particles").display(),
            );
        };
        // Every frame is read before anything is written, so a damaged run folder
        // keeps its old pictures.
        read_particle_frame(&path)?;
    }
    let mesh_formats: Vec<MeshFormat> = MeshFormat::ALL
        .into_iter()
        .filter(|f| m.formats.iter().any(|n| n == f.extension()))
        .collect();
    let choice = OutputChoice {
        particles: Vec::new(),
        meshes: mesh_formats,
        surface: args.surface,
        render: true,
        view: args.view,
        preview: false,
    };
    let mut sink = FrameSink::new(folder, &scene, choice, camera, frames, None)?;
    for i in 0..frames {
        // Stopped here, the old pictures stay: the new ones are still staged.
        if crate::interrupt::requested() {
            return Err(crate::Interrupted(format!(
                "interrupted at frame {i}: the pictures in {} are those of before",
                args.dir.display()
            ))
            .into());
        }
        let path = frame_path(i).with_context(|| format!("frame {i} disappeared"))?;
        let frame = read_particle_frame(&path)?;
        let data = FrameData {
            time_s: i as f64 / scene.fps,
            position: &frame.position,
            velocity: &frame.velocity,
            solids: None,
        };
        sink.frame(i, &data, None)?;
    }
    let (notes, _folder, _times) = sink.finish()?;
    for note in notes {
        eprintln!("pour: {note}");
    }
    Ok(())
}
