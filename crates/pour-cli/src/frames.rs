//! What becomes of each frame: particle files, surface meshes, rendered pictures, and at
//! the end the animation and the contact sheet. Shared by `pour run` (frames from the
//! simulation) and `pour render` (frames read back from a run's folder).

use crate::run_folder::RunFolder;
use anyhow::{Context, Result, bail};
use pour_render::{
    ContactSheet, GifWriter, LiquidLook, Mp4Outcome, ParticleStyle, RenderSettings, View,
    contact_sheet_frames, encode_mp4, render_particles, render_surface,
};
use pour_sph::io::mesh_io::{MeshFormat, write_mesh_at};
use pour_sph::io::vtu::{TimeStep, write_pvd, write_series};
use pour_sph::io::{ParticleFormat, ParticleFrame};
use pour_sph::math::{Aabb, Vec3};
use pour_sph::scene::{CameraConfig, Scene, Source};
use pour_sph::surface::{SurfaceParams, TriangleMesh, reconstruct_surface};
use std::path::PathBuf;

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
    /// Quick-look quality: pictures at half size without anti-aliasing, surfaces on a
    /// grid twice as coarse (the particle files are the same).
    pub preview: bool,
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
    /// The run's folder (locked) and its manifest.
    folder: RunFolder,
    /// Where files are written: the folder, or (re-renders) a staging folder in it whose
    /// files replace the old ones only when all are written.
    root: PathBuf,
    /// Files written under `root` (relative), in staging mode.
    staged: Vec<String>,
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
    /// Time spent per stage.
    times: StageTimes,
    /// The read-outs of every frame so far (`readouts.csv`).
    readouts: Vec<pour_sph::readout::Readout>,
    /// The CSV rows of frames replayed from an earlier run (resume).
    replayed_rows: Vec<String>,
}

/// Where a run's wall time goes, per stage (s).
#[derive(Clone, Copy, Debug, Default)]
pub struct StageTimes {
    /// Particle, surface and solid files, collections and manifest.
    pub files_s: f64,
    /// Surface reconstruction.
    pub surface_s: f64,
    /// Ray tracing the pictures.
    pub render_s: f64,
    /// PNG files, the GIF and the contact sheet, and the video.
    pub encode_s: f64,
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
    /// Prepares to write `frames` frames (0..frames) of `scene` into `folder`: a new
    /// run (the choice has particle formats) writes into the folder itself, a re-render
    /// into a staging folder that replaces the old files at [`Self::finish`]. With
    /// `resume_after`, frames up to that one are already written (a resumed run): the
    /// collections, poses, animation and contact sheet are rebuilt from them.
    pub fn new(
        folder: RunFolder,
        scene: &Scene,
        choice: OutputChoice,
        camera: CameraConfig,
        frames: usize,
        resume_after: Option<usize>,
    ) -> Result<Self> {
        let new_run = !choice.particles.is_empty();
        let root = if new_run {
            folder.dir().to_path_buf()
        } else {
            folder
                .dir()
                .join(format!(".pour-render-{}", std::process::id()))
        };
        std::fs::create_dir_all(&root)
            .with_context(|| format!("cannot create {}", root.display()))?;
        let mut surface_params = SurfaceParams::new(scene.liquid.params.particle_radius_m());
        if choice.preview {
            surface_params.cell_size_m *= 2.0;
        }
        let mut camera = camera;
        if choice.preview {
            camera.width_px = Some(camera.width_px.unwrap_or(960) / 2);
            camera.height_px = Some(camera.height_px.unwrap_or(720) / 2);
        }
        let settings = RenderSettings {
            camera,
            frame_box_m: Some(pour_box(scene)),
            antialiasing: if choice.preview {
                pour_render::Antialiasing::Off
            } else {
                pour_render::Antialiasing::default()
            },
        };
        let (w, h) = (
            camera.width_px.unwrap_or(960).max(2),
            camera.height_px.unwrap_or(720).max(2),
        );
        let gif = if choice.render {
            std::fs::create_dir_all(root.join("render"))
                .with_context(|| format!("cannot create {}", root.join("render").display()))?;
            Some(GifWriter::create(
                root.join("pour.gif"),
                (w / GIF_SCALE).max(2),
                (h / GIF_SCALE).max(2),
                scene.fps as f32,
            )?)
        } else {
            None
        };
        let panel_h = (SHEET_PANEL_W as u64 * h as u64 / w as u64).max(2) as u32;
        let mut sink = Self {
            folder,
            root,
            staged: Vec::new(),
            choice,
            surface_params,
            look: liquid_look(scene),
            settings,
            fps: scene.fps,
            gif,
            sheet: ContactSheet::new(SHEET_PANEL_W, panel_h),
            sheet_frames: contact_sheet_frames(frames, 6),
            scene: scene.clone(),
            particle_steps: Vec::new(),
            surface_steps: Vec::new(),
            solid_steps: Vec::new(),
            poses: Vec::new(),
            times: StageTimes::default(),
            readouts: Vec::new(),
            replayed_rows: Vec::new(),
        };
        if new_run && resume_after.is_none() {
            // The vessel's wall, once: it does not move (its pose per frame is identity).
            let wall = scene.vessel.wall_mesh(96);
            for format in sink.choice.meshes.clone() {
                let path = sink.target(&format!("solids/vessel.{}", format.extension()))?;
                write_mesh_at(&path, &wall, None)?;
            }
        }
        if let Some(last) = resume_after {
            sink.replay(last)?;
        }
        Ok(sink)
    }

    /// The path to write `rel` (relative to the run folder) at, its folder made; the
    /// file is recorded in the manifest (or staged).
    fn target(&mut self, rel: &str) -> Result<PathBuf> {
        let path = self.root.join(rel);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent)
                .with_context(|| format!("cannot create {}", parent.display()))?;
        }
        if self.choice.particles.is_empty() {
            self.staged.push(rel.to_string());
        } else {
            self.folder.add(rel);
        }
        Ok(path)
    }

    /// For a resumed run: what frames `0..=last` contributed to the collections, the
    /// poses, the animation and the contact sheet, rebuilt from the files on disk.
    fn replay(&mut self, last: usize) -> Result<()> {
        let csv = self.root.join("readouts.csv");
        let text = std::fs::read_to_string(&csv)
            .with_context(|| format!("{}: cannot read the read-outs to resume", csv.display()))?;
        self.replayed_rows = text
            .lines()
            .skip(1)
            .take(last + 1)
            .map(String::from)
            .collect();
        if self.replayed_rows.len() != last + 1 {
            bail!(
                "{}: fewer rows than the {} frames to resume after",
                csv.display(),
                last + 1
            );
        }
        for index in 0..=last {
            let name = format!("frame_{index:05}");
            let t = index as f64 / self.fps;
            if self.choice.particles.contains(&ParticleFormat::Vtu) {
                self.particle_steps.push(TimeStep {
                    file: format!("particles/{name}.vtu"),
                    time_s: t,
                });
            }
            if self.choice.surface && self.choice.meshes.contains(&MeshFormat::Vtu) {
                self.surface_steps.push(TimeStep {
                    file: format!("surface/{name}.vtu"),
                    time_s: t,
                });
            }
            if !self.choice.meshes.is_empty() {
                self.push_pose(index, t);
            }
            if self.choice.render {
                let png = self.root.join("render").join(format!("{name}.png"));
                if !png.is_file() {
                    bail!(
                        "{}: missing, so the animation cannot be rebuilt; resume with the pictures of the earlier frames in place (or run `pour render` afterwards)",
                        png.display()
                    );
                }
                let image = pour_render::Image::read_png(&png)?;
                if let Some(gif) = &mut self.gif {
                    gif.add(&image)?;
                }
                if self.sheet_frames.contains(&index) {
                    self.sheet.add(&image, &format!("t = {t:.2} s"))?;
                }
            }
        }
        Ok(())
    }

    /// Writes `bytes` as the run's checkpoint after frame `frame`, atomically, and
    /// records it in the manifest.
    pub fn checkpoint(&mut self, frame: usize, bytes: &[u8]) -> Result<()> {
        let path = self.target(crate::run_folder::CHECKPOINT)?;
        pour_sph::io::write_atomic(&path, |w| {
            use std::io::Write;
            w.write_all(bytes)
        })?;
        self.folder.manifest.checkpoint_frame = Some(frame);
        self.folder.save()
    }

    /// The folder's manifest, to record in.
    pub fn folder_mut(&mut self) -> &mut RunFolder {
        &mut self.folder
    }

    /// Writes frame `index` (time `index / fps`).
    pub fn frame(
        &mut self,
        index: usize,
        data: &FrameData,
        particles: Option<&ParticleFrame>,
    ) -> Result<()> {
        let name = format!("frame_{index:05}");
        let t = data.time_s;
        let clock = std::time::Instant::now();
        if let (false, Some(frame)) = (self.choice.particles.is_empty(), particles) {
            for format in self.choice.particles.clone() {
                let file = format!("particles/{name}.{}", format.extension());
                frame.write(&self.target(&file)?, t)?;
                if format == ParticleFormat::Vtu {
                    self.particle_steps.push(TimeStep { file, time_s: t });
                }
            }
            if self.choice.particles.contains(&ParticleFormat::Vtu) {
                write_pvd(&self.target("particles.pvd")?, &self.particle_steps)?;
                write_series(&self.target("particles.vtu.series")?, &self.particle_steps)?;
            }
            if !self.choice.meshes.is_empty() {
                self.record_solids(index, t)?;
            }
            self.record_readout(data.position, t)?;
        }
        self.times.files_s += clock.elapsed().as_secs_f64();
        let write_surface = self.choice.surface && !self.choice.meshes.is_empty();
        let needs_mesh = write_surface || (self.choice.render && self.choice.view == View::Surface);
        let clock = std::time::Instant::now();
        let mesh = if needs_mesh {
            Some(self.mesh(data.position)?)
        } else {
            None
        };
        self.times.surface_s += clock.elapsed().as_secs_f64();
        let clock = std::time::Instant::now();
        if let (true, Some(mesh)) = (write_surface, &mesh) {
            for format in self.choice.meshes.clone() {
                let file = format!("surface/{name}.{}", format.extension());
                write_mesh_at(&self.target(&file)?, mesh, Some(t))?;
                if format == MeshFormat::Vtu {
                    self.surface_steps.push(TimeStep { file, time_s: t });
                }
            }
            if self.choice.meshes.contains(&MeshFormat::Vtu) {
                write_pvd(&self.target("surface.pvd")?, &self.surface_steps)?;
            }
        }
        self.times.files_s += clock.elapsed().as_secs_f64();
        if self.choice.render {
            let clock = std::time::Instant::now();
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
            self.times.render_s += clock.elapsed().as_secs_f64();
            let clock = std::time::Instant::now();
            let png_path = self.target(&format!("render/{name}.png"))?;
            // The PNG's compression and the GIF frame's quantisation are both serial:
            // side by side they take the time of the longer.
            let gif = self.gif.as_ref();
            let (png, gif_frame) = rayon::join(
                || image.write_png(&png_path),
                || gif.map(|g| g.prepare(&image)),
            );
            png?;
            if let (Some(gif), Some(frame)) = (&mut self.gif, gif_frame) {
                gif.add_prepared(frame)?;
            }
            if self.sheet_frames.contains(&index) {
                let t = index as f64 / self.fps;
                self.sheet.add(&image, &format!("t = {t:.2} s"))?;
            }
            self.times.encode_s += clock.elapsed().as_secs_f64();
        }
        if !self.choice.particles.is_empty() {
            // The frame is whole: say so, so that an interrupted run keeps it.
            self.folder.manifest.frames_written = index + 1;
            self.folder.save()?;
        }
        Ok(())
    }

    /// Adds frame `index` to the solids' poses (`solids/poses.json`) and, with VTU, to
    /// `solids.pvd`.
    fn record_solids(&mut self, index: usize, time_s: f64) -> Result<()> {
        self.push_pose(index, time_s);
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
        pour_sph::io::write_atomic(&self.target("solids/poses.json")?, |w| {
            use std::io::Write;
            writeln!(w, "{text}")
        })?;
        if self.choice.meshes.contains(&MeshFormat::Vtu) {
            write_pvd(&self.target("solids.pvd")?, &self.solid_steps)?;
        }
        Ok(())
    }

    /// Adds the read-outs at `time_s` to `readouts.csv` (rewritten whole, atomically).
    fn record_readout(&mut self, positions: &[Vec3], time_s: f64) -> Result<()> {
        let r = pour_sph::readout::readout(&self.scene, positions, time_s);
        let mut text = pour_sph::readout::Readout::csv_header(&r.containers);
        text.push('\n');
        for row in &self.replayed_rows {
            text += row;
            text.push('\n');
        }
        self.readouts.push(r);
        for r in &self.readouts {
            text += &r.csv_row();
            text.push('\n');
        }
        pour_sph::io::write_atomic(&self.target("readouts.csv")?, |w| {
            use std::io::Write;
            w.write_all(text.as_bytes())
        })?;
        Ok(())
    }

    /// The last frame's read-outs, if any frame was written by this run.
    pub fn last_readout(&self) -> Option<&pour_sph::readout::Readout> {
        self.readouts.last()
    }

    /// `readouts.png`: the volume held and spilled, and the fill height, against time.
    fn plot_readouts(&mut self) -> Result<()> {
        use crate::plot::{PALETTE, Panel, Series, Style};
        // The rows of a resumed run's earlier frames, from the CSV: time, held mL, height,
        // spilled mL, in the air mL (the columns of `Readout::csv_row`, one container).
        let mut rows: Vec<[f64; 5]> = Vec::new();
        for row in &self.replayed_rows {
            let v: Vec<f64> = row.split(',').filter_map(|x| x.parse().ok()).collect();
            if v.len() >= 12 {
                rows.push([v[0], v[3], v[4], v[9], v[6] * 1e6]);
            }
        }
        for r in &self.readouts {
            let c = &r.containers[0];
            rows.push([
                r.time_s,
                c.held_ml,
                c.fill_height_m,
                r.spilled_ml,
                r.airborne_m3 * 1e6,
            ]);
        }
        if rows.is_empty() {
            return Ok(());
        }
        let t_end = rows.last().map_or(1.0, |r| r[0]).max(1e-3);
        let max_ml = rows
            .iter()
            .map(|r| r[1].max(r[3]).max(r[4]))
            .fold(1e-3, f64::max)
            * 1.1;
        let max_h = rows.iter().map(|r| r[2]).fold(1e-4, f64::max) * 1.1;
        let line = |label: &str, k: usize, colour: usize| Series {
            label: label.into(),
            points: rows.iter().map(|r| (r[0], r[k])).collect(),
            colour: PALETTE[colour],
            style: Style::Line,
        };
        let panels = [
            Panel {
                title: "volume (mL)".into(),
                x_label: "t (s)".into(),
                y_label: "mL".into(),
                x_range: (0.0, t_end),
                y_range: (0.0, max_ml),
                series: vec![
                    line("held by the vessel", 1, 1),
                    line("in the air", 4, 3),
                    line("spilled", 3, 2),
                ],
                legend_left: true,
            },
            Panel {
                title: "fill height (m)".into(),
                x_label: "t (s)".into(),
                y_label: "m".into(),
                x_range: (0.0, t_end),
                y_range: (0.0, max_h),
                series: vec![line("vessel", 2, 1)],
                legend_left: true,
            },
        ];
        let path = self.target("readouts.png")?;
        crate::plot::write_png(&panels, &path)
    }

    /// Frame `index`'s pose of the solids (identity: the vessel does not move).
    fn push_pose(&mut self, index: usize, time_s: f64) {
        self.poses.push(FramePose {
            frame: index,
            time_s,
            position_m: [0.0; 3],
            quaternion_xyzw: [0.0, 0.0, 0.0, 1.0],
        });
        if self.choice.meshes.contains(&MeshFormat::Vtu) {
            self.solid_steps.push(TimeStep {
                file: "solids/vessel.vtu".into(),
                time_s,
            });
        }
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

    /// Closes the animation and writes the contact sheet and, with ffmpeg, `pour.mp4`;
    /// a re-render's staged files then replace the old ones. Returns lines to tell the
    /// user, and the folder.
    pub fn finish(mut self) -> Result<(Vec<String>, RunFolder, StageTimes)> {
        let mut notes = Vec::new();
        let clock = std::time::Instant::now();
        if let Some(gif) = self.gif.take() {
            self.target("pour.gif")?;
            gif.finish()?;
            notes.push(format!(
                "animation: {}",
                self.folder.dir().join("pour.gif").display()
            ));
            let sheet = self.target("contact_sheet.png")?;
            self.sheet.write(&sheet)?;
            notes.push(format!(
                "contact sheet: {}",
                self.folder.dir().join("contact_sheet.png").display()
            ));
            let pattern = self.root.join("render").join("frame_%05d.png");
            // The frames and the GIF are written; a failing ffmpeg is reported, not fatal.
            let mp4 = self.root.join("pour.mp4");
            match encode_mp4(&pattern, self.fps as f32, &mp4) {
                Ok(Mp4Outcome::Written(_)) => {
                    self.target("pour.mp4")?;
                    notes.push(format!(
                        "video: {}",
                        self.folder.dir().join("pour.mp4").display()
                    ))
                }
                Ok(Mp4Outcome::FfmpegNotFound) => notes.push(
                    "video: ffmpeg is not on PATH, so pour.mp4 was not written (pour.gif was)"
                        .into(),
                ),
                Err(e) => notes.push(format!(
                    "video: ffmpeg failed, so pour.mp4 was not written: {e}"
                )),
            }
        }
        if !self.choice.particles.is_empty() {
            self.plot_readouts()?;
        }
        self.times.encode_s += clock.elapsed().as_secs_f64();
        if self.choice.particles.is_empty() {
            self.commit_staged()?;
        }
        Ok((notes, self.folder, self.times))
    }

    /// Moves a re-render's staged files into the folder, after removing the earlier
    /// files of the same outputs (pictures, and surfaces if they were redone).
    fn commit_staged(&mut self) -> Result<()> {
        let dir = self.folder.dir().to_path_buf();
        let redone_surface = self.staged.iter().any(|r| r.starts_with("surface/"));
        let replaced = |rel: &str| {
            rel.starts_with("render/")
                || ["pour.gif", "contact_sheet.png", "pour.mp4"].contains(&rel)
                || (redone_surface && (rel.starts_with("surface/") || rel == "surface.pvd"))
        };
        let old: Vec<String> = self
            .folder
            .manifest
            .files
            .iter()
            .filter(|r| replaced(r))
            .cloned()
            .collect();
        for rel in old {
            let path = dir.join(&rel);
            if path.is_file() {
                std::fs::remove_file(&path)
                    .with_context(|| format!("cannot remove {}", path.display()))?;
            }
            self.folder.forget(&rel);
        }
        for rel in std::mem::take(&mut self.staged) {
            let (from, to) = (self.root.join(&rel), dir.join(&rel));
            if let Some(parent) = to.parent() {
                std::fs::create_dir_all(parent)
                    .with_context(|| format!("cannot create {}", parent.display()))?;
            }
            if from.is_file() {
                std::fs::rename(&from, &to)
                    .with_context(|| format!("cannot move {} into place", to.display()))?;
                self.folder.add(&rel);
            }
        }
        let _ = std::fs::remove_dir_all(&self.root);
        self.folder.save()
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
