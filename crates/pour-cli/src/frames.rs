//! What becomes of each frame: particle files, surface meshes, rendered pictures, and at
//! the end the animation and the contact sheet. Shared by `pour run` (frames from the
//! simulation) and `pour render` (frames read back from a run's folder).

use anyhow::{Context, Result};
use pour_render::{
    ContactSheet, GifWriter, LiquidLook, Mp4Outcome, ParticleStyle, RenderSettings, View,
    contact_sheet_frames, encode_mp4, render_particles, render_surface,
};
use pour_sph::io::mesh_io::write_mesh;
use pour_sph::io::ply::write_particle_frame;
use pour_sph::math::{Aabb, Vec3};
use pour_sph::particles::Particles;
use pour_sph::scene::{CameraConfig, Scene, Source};
use pour_sph::surface::{SurfaceParams, TriangleMesh, reconstruct_surface};
use std::path::{Path, PathBuf};

/// Which outputs to write.
#[derive(Clone, Copy, Debug)]
pub struct OutputChoice {
    /// `particles/frame_NNNNN.ply`.
    pub particles: bool,
    /// `surface/frame_NNNNN.obj` and `.ply`.
    pub surface: bool,
    /// `render/frame_NNNNN.png`, `pour.gif`, `contact_sheet.png`, `pour.mp4`.
    pub render: bool,
    /// What the pictures show.
    pub view: View,
}

/// One frame's particle data.
pub struct FrameData<'a> {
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
        let new_run = choice.particles;
        for (dir, on) in [
            ("particles", choice.particles),
            ("surface", choice.surface),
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
            for file in ["pour.gif", "contact_sheet.png", "pour.mp4"] {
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
        if let (true, Some(p)) = (self.choice.particles, particles) {
            write_particle_frame(&self.out.join("particles").join(format!("{name}.ply")), p)?;
        }
        let needs_mesh =
            self.choice.surface || (self.choice.render && self.choice.view == View::Surface);
        let mesh = if needs_mesh {
            Some(self.mesh(data.position)?)
        } else {
            None
        };
        if let (true, Some(mesh)) = (self.choice.surface, &mesh) {
            let dir = self.out.join("surface");
            write_mesh(&dir.join(format!("{name}.obj")), mesh)?;
            write_mesh(&dir.join(format!("{name}.ply")), mesh)?;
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
