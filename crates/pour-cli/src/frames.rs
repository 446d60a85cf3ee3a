//! What becomes of each frame: particle files, surface meshes, rendered pictures, and at
//! the end the animation and the contact sheet. Shared by `pour run` (frames from the
//! simulation) and `pour render` (frames read back from a run's folder).

use anyhow::{Context, Result, bail};
use pour_render::{
    ContactSheet, GifWriter, LiquidLook, Mp4Outcome, ParticleStyle, RenderSettings, View,
    contact_sheet_frames, encode_mp4, render_particles, render_surface,
};
use pour_sph::io::mesh_io::{MeshFormat, write_mesh_at};
use pour_sph::io::vtu::{TimeStep, write_pvd, write_series};
use pour_sph::io::{ParticleFormat, ParticleFrame};
use pour_sph::math::{Aabb, Vec3};
use pour_sph::particles::Particles;
use pour_sph::scene::{CameraConfig, Scene, Source};
use pour_sph::surface::{SurfaceParams, TriangleMesh, reconstruct_surface};
use std::path::{Path, PathBuf};

/// A file format of `pour run --formats`: each applies to the outputs that have it.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// VTK XML (`.vtu`, with `.pvd` time collections): particles, surfaces, solids.
    Vtu,
    /// Binary PLY: particles, surfaces, solids.
    Ply,
    /// Wavefront OBJ: surfaces, solids.
    Obj,
    /// Houdini classic BGEO: particles.
    Bgeo,
}

impl Format {
    /// The particle format this is, if particles can be written in it.
    pub fn particles(self) -> Option<ParticleFormat> {
        match self {
            Format::Vtu => Some(ParticleFormat::Vtu),
            Format::Ply => Some(ParticleFormat::Ply),
            Format::Bgeo => Some(ParticleFormat::Bgeo),
            Format::Obj => None,
        }
    }

    /// The mesh format this is, if meshes can be written in it.
    pub fn mesh(self) -> Option<MeshFormat> {
        match self {
            Format::Vtu => Some(MeshFormat::Vtu),
            Format::Ply => Some(MeshFormat::Ply),
            Format::Obj => Some(MeshFormat::Obj),
            Format::Bgeo => None,
        }
    }
}

/// The particle and mesh formats of a `--formats` list; an error if it names no
/// particle format (the particle frames are what `pour render` reads back).
pub fn split_formats(formats: &[Format]) -> Result<(Vec<ParticleFormat>, Vec<MeshFormat>)> {
    let mut particles: Vec<ParticleFormat> = formats.iter().filter_map(|f| f.particles()).collect();
    let mut meshes: Vec<MeshFormat> = formats.iter().filter_map(|f| f.mesh()).collect();
    particles.dedup();
    meshes.dedup();
    if particles.is_empty() {
        bail!("--formats: name at least one particle format (vtu, ply or bgeo)");
    }
    Ok((particles, meshes))
}

/// Which outputs to write.
#[derive(Clone, Debug)]
pub struct OutputChoice {
    /// `particles/frame_NNNNN.EXT` in these formats (none: no particle files).
    pub particles: Vec<ParticleFormat>,
    /// `surface/frame_NNNNN.EXT` and `solids/` in these formats (none: no meshes).
    pub meshes: Vec<MeshFormat>,
    /// Whether to reconstruct and write surfaces.
    pub surface: bool,
    /// `render/frame_NNNNN.png`, `pour.gif`, `contact_sheet.png`, `pour.mp4`.
    pub render: bool,
    /// What the pictures show.
    pub view: View,
}

/// One frame's particle data.
pub struct FrameData<'a> {
    /// Simulated time (s).
    pub time_s: f64,
    /// Positions (m).
    pub position: &'a [Vec3],
    /// Velocities (m/s).
    pub velocity: &'a [Vec3],
}

/// Writes the outputs of one run, frame by frame; memory does not grow with the frames.
pub struct FrameSink {
    out: PathBuf,
    choice: OutputChoice,
    scene: Scene,
    surface_params: SurfaceParams,
    look: LiquidLook,
    settings: RenderSettings,
    fps: f64,
    gif: Option<GifWriter>,
    sheet: ContactSheet,
    sheet_frames: Vec<usize>,
    /// The VTU frames written so far, for the `.pvd` collections.
    particle_steps: Vec<TimeStep>,
    surface_steps: Vec<TimeStep>,
    solid_steps: Vec<TimeStep>,
    /// The solids' poses per frame so far.
    poses: Vec<FramePose>,
}

/// A solid's pose at one frame: the rigid motion from its mesh file's coordinates.
#[derive(Clone, Copy, Debug)]
struct FramePose {
    frame: usize,
    time_s: f64,
    /// Translation (m).
    position_m: [f32; 3],
    /// Rotation as a unit quaternion, scalar last (x, y, z, w).
    quaternion_xyzw: [f32; 4],
}

/// Side of a contact-sheet panel and of a GIF frame, relative to the full picture.
const GIF_SCALE: u32 = 2;
const SHEET_PANEL_W: u32 = 320;

impl FrameSink {
    /// Prepares `out` for `frames + 1` frames of `scene`, removing frames of an earlier run.
    pub fn new(
        out: &Path,
        scene: &Scene,
        choice: OutputChoice,
        camera: CameraConfig,
    ) -> Result<Self> {
        let frames = scene.frame_count();
        // A new run (it writes particles) clears every output of an earlier run, so that
        // no picture or mesh is left that does not belong to it; a re-render clears what
        // it rewrites.
        let new_run = !choice.particles.is_empty();
        let meshes_on = choice.surface && !choice.meshes.is_empty();
        for (dir, on) in [
            ("particles", new_run),
            ("surface", meshes_on),
            ("solids", new_run && !choice.meshes.is_empty()),
            ("render", choice.render),
        ] {
            let dir = out.join(dir);
            if on {
                std::fs::create_dir_all(&dir).with_context(|| {
                    format!("cannot create the output folder {}", dir.display())
                })?;
            }
            if (on || new_run) && dir.is_dir() {
                remove_stale_frames(&dir)?;
            }
        }
        if new_run || choice.render {
            let collections = [
                "particles.pvd",
                "particles.vtu.series",
                "surface.pvd",
                "solids.pvd",
            ];
            let pictures = ["pour.gif", "contact_sheet.png", "pour.mp4"];
            let stale: Vec<&str> = match (new_run, meshes_on) {
                (true, _) => collections.iter().chain(&pictures).copied().collect(),
                (false, true) => ["surface.pvd"].iter().chain(&pictures).copied().collect(),
                (false, false) => pictures.to_vec(),
            };
            for file in stale {
                let path = out.join(file);
                if path.is_file() {
                    std::fs::remove_file(&path)
                        .with_context(|| format!("cannot remove {}", path.display()))?;
                }
            }
        }
        let settings = RenderSettings {
            camera,
            frame_box_m: Some(pour_box(scene)),
            ..Default::default()
        };
        let (w, h) = (
            camera.width_px.unwrap_or(960).max(2),
            camera.height_px.unwrap_or(720).max(2),
        );
        let gif = if choice.render {
            Some(GifWriter::create(
                out.join("pour.gif"),
                (w / GIF_SCALE).max(2),
                (h / GIF_SCALE).max(2),
                scene.fps as f32,
            )?)
        } else {
            None
        };
        let panel_h = (SHEET_PANEL_W as u64 * h as u64 / w as u64).max(2) as u32;
        if new_run {
            // The vessel's wall, once: it does not move (its pose per frame is identity).
            let wall = scene.vessel.wall_mesh(96);
            for format in &choice.meshes {
                let path = out
                    .join("solids")
                    .join(format!("vessel.{}", format.extension()));
                write_mesh_at(&path, &wall, None)?;
            }
        }
        Ok(Self {
            out: out.to_path_buf(),
            choice,
            surface_params: SurfaceParams::new(scene.liquid.params.particle_radius_m()),
            look: liquid_look(scene),
            settings,
            fps: scene.fps,
            gif,
            sheet: ContactSheet::new(SHEET_PANEL_W, panel_h),
            sheet_frames: contact_sheet_frames(frames + 1, 6),
            scene: scene.clone(),
            particle_steps: Vec::new(),
            surface_steps: Vec::new(),
            solid_steps: Vec::new(),
            poses: Vec::new(),
        })
    }

    /// Writes frame `index` (time `index / fps`).
    pub fn frame(
        &mut self,
        index: usize,
        data: &FrameData,
        particles: Option<&Particles>,
    ) -> Result<()> {
        let name = format!("frame_{index:05}");
        let t = data.time_s;
        if let (false, Some(p)) = (self.choice.particles.is_empty(), particles) {
            let frame = ParticleFrame::of(p);
            for format in &self.choice.particles {
                let file = format!("particles/{name}.{}", format.extension());
                frame.write(&self.out.join(&file), t)?;
                if *format == ParticleFormat::Vtu {
                    self.particle_steps.push(TimeStep { file, time_s: t });
                }
            }
            if self.choice.particles.contains(&ParticleFormat::Vtu) {
                write_pvd(&self.out.join("particles.pvd"), &self.particle_steps)?;
                write_series(&self.out.join("particles.vtu.series"), &self.particle_steps)?;
            }
            if !self.choice.meshes.is_empty() {
                self.record_solids(index, t)?;
            }
        }
        let write_surface = self.choice.surface && !self.choice.meshes.is_empty();
        let needs_mesh = write_surface || (self.choice.render && self.choice.view == View::Surface);
        let mesh = if needs_mesh {
            Some(self.mesh(data.position)?)
        } else {
            None
        };
        if let (true, Some(mesh)) = (write_surface, &mesh) {
            for format in &self.choice.meshes {
                let file = format!("surface/{name}.{}", format.extension());
                write_mesh_at(&self.out.join(&file), mesh, Some(t))?;
                if *format == MeshFormat::Vtu {
                    self.surface_steps.push(TimeStep { file, time_s: t });
                }
            }
            if self.choice.meshes.contains(&MeshFormat::Vtu) {
                write_pvd(&self.out.join("surface.pvd"), &self.surface_steps)?;
            }
        }
        if self.choice.render {
            let vessel = &self.scene.vessel;
            let image = match self.choice.view {
                View::Surface => render_surface(vessel, &self.look, mesh.as_ref(), &self.settings),
                View::Particles => {
                    let speed: Vec<f32> = data.velocity.iter().map(|v| v.length()).collect();
                    let style = ParticleStyle {
                        values: &speed,
                        label: "speed (m/s)",
                        range: Some((0.0, 3.0)),
                        radius_m: Some(self.scene.liquid.params.particle_radius_m()),
                    };
                    render_particles(vessel, data.position, &style, &self.settings)
                }
            };
            image.write_png(self.out.join("render").join(format!("{name}.png")))?;
            if let Some(gif) = &mut self.gif {
                gif.add(&image)?;
            }
            if self.sheet_frames.contains(&index) {
                let t = index as f64 / self.fps;
                self.sheet.add(&image, &format!("t = {t:.2} s"))?;
            }
        }
        Ok(())
    }

    /// Adds frame `index` to the solids' poses (`solids/poses.json`) and, with VTU, to
    /// `solids.pvd`.
    fn record_solids(&mut self, index: usize, time_s: f64) -> Result<()> {
        self.poses.push(FramePose {
            frame: index,
            time_s,
            position_m: [0.0; 3],
            quaternion_xyzw: [0.0, 0.0, 0.0, 1.0],
        });
        let files: Vec<String> = self
            .choice
            .meshes
            .iter()
            .map(|f| format!("solids/vessel.{}", f.extension()))
            .collect();
        let doc = serde_json::json!({
            "about": "each solid's mesh file (metres, z up, at the pose of frame 0) and, per frame, the rigid motion from the file's coordinates: x' = R x + position_m",
            "solids": [{
                "name": "vessel",
                "shape": self.scene.vessel.shape.name(),
                "role": "container",
                "meshes": files,
                "frames": self.poses.iter().map(|p| serde_json::json!({
                    "frame": p.frame,
                    "time_s": p.time_s,
                    "position_m": p.position_m,
                    "quaternion_xyzw": p.quaternion_xyzw,
                })).collect::<Vec<_>>(),
            }],
        });
        let text = serde_json::to_string_pretty(&doc)?;
        pour_sph::io::write_atomic(&self.out.join("solids").join("poses.json"), |w| {
            use std::io::Write;
            writeln!(w, "{text}")
        })?;
        if self.choice.meshes.contains(&MeshFormat::Vtu) {
            self.solid_steps.push(TimeStep {
                file: "solids/vessel.vtu".into(),
                time_s,
            });
            write_pvd(&self.out.join("solids.pvd"), &self.solid_steps)?;
        }
        Ok(())
    }

    /// The camera of the pictures: the scene's, with what it leaves out chosen to frame
    /// the vessel and the pour.
    pub fn camera(&self) -> pour_render::Camera {
        self.settings.camera_for(&self.scene.vessel)
    }

    /// The liquid's surface for `positions`, kept off the vessel's wall and the floor.
    pub fn mesh(&self, positions: &[Vec3]) -> Result<TriangleMesh> {
        let scene = &self.scene;
        let solid = |p: Vec3| scene.solid_distance(p);
        Ok(reconstruct_surface(
            positions,
            &self.surface_params,
            Some(&solid),
        )?)
    }

    /// Closes the animation and writes the contact sheet and, with ffmpeg, `pour.mp4`.
    /// Returns lines to tell the user.
    pub fn finish(self) -> Result<Vec<String>> {
        let mut notes = Vec::new();
        if let Some(gif) = self.gif {
            let path = gif.finish()?;
            notes.push(format!("animation: {}", path.display()));
            let sheet = self.out.join("contact_sheet.png");
            self.sheet.write(&sheet)?;
            notes.push(format!("contact sheet: {}", sheet.display()));
            let pattern = self.out.join("render").join("frame_%05d.png");
            // The frames and the GIF are written; a failing ffmpeg is reported, not fatal.
            match encode_mp4(&pattern, self.fps as f32, &self.out.join("pour.mp4")) {
                Ok(Mp4Outcome::Written(p)) => notes.push(format!("video: {}", p.display())),
                Ok(Mp4Outcome::FfmpegNotFound) => notes.push(
                    "video: ffmpeg is not on PATH, so pour.mp4 was not written (pour.gif was)"
                        .into(),
                ),
                Err(e) => notes.push(format!(
                    "video: ffmpeg failed, so pour.mp4 was not written: {e}"
                )),
            }
        }
        Ok(notes)
    }
}

/// The look of the scene's liquid.
pub fn liquid_look(scene: &Scene) -> LiquidLook {
    match scene.liquid.colour_name.as_str() {
        "red-wine" => LiquidLook::red_wine(),
        "water" => LiquidLook::water(),
        _ => {
            let c = scene.liquid.colour_rgb;
            let srgb = pour_render::shading::linear_to_srgb;
            LiquidLook::from_rgb([srgb(c[0]), srgb(c[1]), srgb(c[2])])
        }
    }
}

/// Where the liquid comes from, for the camera to keep in view.
fn pour_box(scene: &Scene) -> Aabb {
    let mut b = scene.vessel.bounds();
    for s in &scene.sources {
        let p = match *s {
            Source::Block { center_m, .. } => center_m,
            Source::Stream(spec) => spec.position_m,
        };
        b = b.grow(p);
    }
    b
}

/// What summary.json records of the pictures' camera.
pub fn camera_record(c: &pour_render::Camera) -> pour_sph::summary::CameraRecord {
    pour_sph::summary::CameraRecord {
        position_m: c.eye_m.to_array(),
        target_m: (c.eye_m + c.forward).to_array(),
        up: c.up.to_array(),
        fov_deg: 2.0 * c.tan_half_fov.atan().to_degrees(),
        width_px: c.width_px,
        height_px: c.height_px,
    }
}

/// Removes `frame_NNNNN.*` files of an earlier run, so a shorter run leaves no old frames.
pub fn remove_stale_frames(dir: &Path) -> Result<()> {
    for entry in std::fs::read_dir(dir).with_context(|| format!("cannot read {}", dir.display()))? {
        let path = entry?.path();
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        let stem = name.split('.').next().unwrap_or("");
        let digits = stem.strip_prefix("frame_").unwrap_or("");
        if digits.len() >= 5 && digits.bytes().all(|b| b.is_ascii_digit()) {
            std::fs::remove_file(&path)
                .with_context(|| format!("cannot remove {}", path.display()))?;
        }
    }
    Ok(())
}
