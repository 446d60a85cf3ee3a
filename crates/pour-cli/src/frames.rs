//! What becomes of each frame: particle files, surface meshes, rendered pictures, and at
//! the end the animation and the contact sheet. Shared by `pour run` (frames from the
//! simulation) and `pour render` (frames read back from a run's folder).

use crate::run_folder::RunFolder;
use anyhow::{Context, Result, bail};
use pour_render::{
    ContactSheet, GifWriter, LiquidLook, Mp4Outcome, ParticleStyle, RenderSettings, SolidSurface,
    View, contact_sheet_frames, encode_mp4, render_particles_solids, render_surface_solids,
};
use pour_sph::io::GrowingFile;
use pour_sph::io::mesh_io::{MeshFormat, write_mesh_at};
use pour_sph::io::vtu::{TimeStep, create_pvd, create_series, pvd_entry, series_entry};
use pour_sph::io::{ParticleFormat, ParticleFrame};
use pour_sph::math::Vec3;
use pour_sph::scene::{CameraConfig, Scene};
use pour_sph::solid::{Pose, Solid, SolidState};
use pour_sph::surface::{SurfaceParams, TriangleMesh, reconstruct_surface};
use std::path::PathBuf;

mod encoding;
use encoding::{Animation, Encoding};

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
    /// The solids' states then, in the scene's order; `None`: from the scene's motions.
    pub solids: Option<&'a [SolidState]>,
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
    /// The animation and the contact sheet; `None` while a frame's pictures are being
    /// written (`encoding` has them).
    animation: Option<Animation>,
    /// The last rendered frame's pictures, written on their own thread while the next
    /// frame is meshed and rendered.
    encoding: Option<Encoding>,
    sheet_frames: Vec<usize>,
    /// The `.pvd` collections and the `.series` of the VTU frames, growing frame by frame.
    particle_pvd: Index<TimeStep>,
    particle_series: Index<TimeStep>,
    surface_pvd: Index<TimeStep>,
    solid_pvd: Index<TimeStep>,
    /// `readouts.csv`, row by row.
    readout_csv: Index<String>,
    /// The scene's solids, and the meshes of those that have one (own frame).
    solids: Vec<Solid>,
    solid_meshes: Vec<Option<TriangleMesh>>,
    /// The containers' meshes for the pictures (own frame, normals split at edges).
    picture_meshes: Vec<Option<TriangleMesh>>,
    /// Each solid's pose at frame 0: its mesh files are written there.
    first_poses: Vec<Pose>,
    /// `solids/poses.json`, a frame's poses of every solid per entry.
    poses: Index<String>,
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

/// What `solids/poses.json` holds, said in the file.
const POSES_ABOUT: &str = "each solid's mesh file (metres, z up, at the pose of frame 0) and, per frame, the rigid motion of each solid from its file's coordinates: x' = R x + position_m, R the unit quaternion (x, y, z, w)";
/// The end of `solids/poses.json`, after its last frame.
const POSES_TAIL: &str = "\n  ]\n}\n";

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
            frame_box_m: Some(scene.subject_bounds()),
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
        let solids = scene.build_solids()?;
        let solid_meshes: Vec<Option<TriangleMesh>> =
            solids.iter().map(|s| s.shape.render_mesh()).collect();
        let first_poses: Vec<Pose> = solids.iter().map(|s| s.state_at(0.0).pose).collect();
        let picture_meshes = solids
            .iter()
            .zip(&solid_meshes)
            .map(|(s, m)| {
                m.as_ref()
                    .filter(|_| s.container)
                    .map(|m| pour_render::solids::crease_normals(m, 30.0))
            })
            .collect();
        let mut sink = Self {
            folder,
            root,
            staged: Vec::new(),
            choice,
            surface_params,
            look: liquid_look(scene),
            settings,
            fps: scene.fps,
            animation: Some(Animation {
                gif,
                sheet: ContactSheet::new(SHEET_PANEL_W, panel_h),
            }),
            encoding: None,
            sheet_frames: contact_sheet_frames(frames, 6),
            scene: scene.clone(),
            particle_pvd: Index::default(),
            particle_series: Index::default(),
            surface_pvd: Index::default(),
            solid_pvd: Index::default(),
            readout_csv: Index::default(),
            poses: Index::default(),
            solids,
            solid_meshes,
            picture_meshes,
            first_poses,
            times: StageTimes::default(),
            readouts: Vec::new(),
            replayed_rows: Vec::new(),
        };
        if new_run && resume_after.is_none() {
            // Each solid's mesh once, where it is at frame 0; poses.json says how it moves
            // from there.
            for k in 0..sink.solids.len() {
                let Some(posed) = sink.posed_mesh(k, &sink.first_poses[k].clone()) else {
                    continue;
                };
                for format in sink.choice.meshes.clone() {
                    let name = &sink.solids[k].name;
                    let path = sink.target(&format!("solids/{name}.{}", format.extension()))?;
                    write_mesh_at(&path, &posed, None)?;
                }
            }
            // Listed at once: a run that fails before its first frame (a fill that does
            // not settle) leaves them as its own, for the next run to remove.
            sink.folder.save()?;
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
                let step = TimeStep {
                    file: format!("particles/{name}.vtu"),
                    time_s: t,
                    part: 0,
                };
                self.particle_series.pending.push(step.clone());
                self.particle_pvd.pending.push(step);
            }
            if self.choice.surface && self.choice.meshes.contains(&MeshFormat::Vtu) {
                self.surface_pvd.pending.push(TimeStep {
                    file: format!("surface/{name}.vtu"),
                    time_s: t,
                    part: 0,
                });
            }
            if !self.choice.meshes.is_empty() {
                let states: Vec<SolidState> = self.solids.iter().map(|s| s.state_at(t)).collect();
                self.push_pose(index, t, &states)?;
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
                let label = self.sheet_label(index);
                self.animation()?.add(&image, label.as_deref())?;
            }
        }
        Ok(())
    }

    /// Writes `bytes` as the run's checkpoint after frame `frame`, atomically, and
    /// records it in the manifest.
    pub fn checkpoint(&mut self, frame: usize, bytes: &[u8]) -> Result<()> {
        // The frames before it are whole first.
        self.settle_encoding()?;
        let path = self.target(crate::run_folder::CHECKPOINT)?;
        pour_sph::io::write_atomic(&path, |w| {
            use std::io::Write;
            w.write_all(bytes)
        })?;
        self.folder.manifest.checkpoint_frame = Some(frame);
        self.folder.save()
    }

    /// Waits for the pictures of the last frame written to be written too, and records
    /// that frame as whole.
    pub fn settle(&mut self) -> Result<()> {
        self.settle_encoding()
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
        let from_scene: Vec<SolidState>;
        let states = match data.solids {
            Some(s) if s.len() == self.solids.len() => s,
            _ => {
                from_scene = self.solids.iter().map(|s| s.state_at(t)).collect();
                &from_scene
            }
        };
        let clock = std::time::Instant::now();
        if let (false, Some(frame)) = (self.choice.particles.is_empty(), particles) {
            for format in self.choice.particles.clone() {
                let file = format!("particles/{name}.{}", format.extension());
                frame.write(&self.target(&file)?, t)?;
                if format == ParticleFormat::Vtu {
                    let step = TimeStep {
                        file,
                        time_s: t,
                        part: 0,
                    };
                    let path = self.target("particles.pvd")?;
                    self.particle_pvd
                        .push(vec![step.clone()], &path, create_pvd, pvd_entry)?;
                    let path = self.target("particles.vtu.series")?;
                    self.particle_series
                        .push(vec![step], &path, create_series, series_entry)?;
                }
            }
            if !self.choice.meshes.is_empty() {
                self.record_solids(index, t, states)?;
            }
            self.record_readout(data.position, states, t)?;
        }
        self.times.files_s += clock.elapsed().as_secs_f64();
        let write_surface = self.choice.surface && !self.choice.meshes.is_empty();
        let needs_mesh = write_surface || (self.choice.render && self.choice.view == View::Surface);
        let clock = std::time::Instant::now();
        let mesh = if needs_mesh {
            Some(self.mesh(data.position, states)?)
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
                    let step = TimeStep {
                        file,
                        time_s: t,
                        part: 0,
                    };
                    let path = self.target("surface.pvd")?;
                    self.surface_pvd
                        .push(vec![step], &path, create_pvd, pvd_entry)?;
                }
            }
        }
        self.times.files_s += clock.elapsed().as_secs_f64();
        if self.choice.render {
            let clock = std::time::Instant::now();
            let solids = self.posed_pictures(states);
            let floor = self.scene.domain.bounds.min.z;
            let image = match self.choice.view {
                View::Surface => {
                    render_surface_solids(&solids, floor, &self.look, mesh.as_ref(), &self.settings)
                }
                View::Particles => {
                    let speed: Vec<f32> = data.velocity.iter().map(|v| v.length()).collect();
                    let style = ParticleStyle {
                        values: &speed,
                        label: "speed (m/s)",
                        range: Some((0.0, 3.0)),
                        radius_m: Some(self.scene.liquid.params.particle_radius_m()),
                    };
                    render_particles_solids(&solids, floor, data.position, &style, &self.settings)
                }
            };
            self.times.render_s += clock.elapsed().as_secs_f64();
            let png_path = self.target(&format!("render/{name}.png"))?;
            let label = self.sheet_label(index);
            // The previous frame's pictures are written; this frame's are written on
            // their own thread while the next frame is meshed and rendered (the PNG's
            // compression and the GIF frame's quantisation are serial, and took a
            // tenth of the run on its critical path). Their time is the thread's.
            let mut animation = self.take_animation()?;
            let handle = std::thread::Builder::new()
                .name(format!("pour-encode-{index}"))
                .spawn(move || {
                    let clock = std::time::Instant::now();
                    let written = image
                        .write_png_fast(&png_path)
                        .and_then(|()| animation.add(&image, label.as_deref()));
                    (animation, written, clock.elapsed().as_secs_f64())
                })
                .context("cannot start the thread that writes a frame's pictures")?;
            self.encoding = Some(Encoding {
                index,
                handle: Some(handle),
            });
            return Ok(());
        }
        if !self.choice.particles.is_empty() {
            // The frame is whole: say so, so that an interrupted run keeps it.
            self.folder.manifest.frames_written = index + 1;
            self.folder.save()?;
        }
        Ok(())
    }

    /// The contact sheet's label of frame `index`, if the sheet shows it.
    fn sheet_label(&self, index: usize) -> Option<String> {
        self.sheet_frames
            .contains(&index)
            .then(|| format!("t = {:.2} s", index as f64 / self.fps))
    }

    /// The animation, once the last frame's pictures are written.
    fn animation(&mut self) -> Result<&mut Animation> {
        self.settle_encoding()?;
        self.animation
            .as_mut()
            .context("the animation was lost with a failed frame")
    }

    /// [`Self::animation`], moved out (for the thread that writes a frame's pictures,
    /// or to finish it).
    fn take_animation(&mut self) -> Result<Animation> {
        self.settle_encoding()?;
        self.animation
            .take()
            .context("the animation was lost with a failed frame")
    }

    /// Waits for the last frame's pictures to be written, takes the animation back and
    /// records the frame as whole.
    fn settle_encoding(&mut self) -> Result<()> {
        let Some(mut encoding) = self.encoding.take() else {
            return Ok(());
        };
        let index = encoding.index;
        let (animation, written, seconds) = encoding.wait().with_context(|| {
            format!("the writer of frame {index}'s pictures stopped unexpectedly")
        })?;
        self.animation = Some(animation);
        self.times.encode_s += seconds;
        written?;
        if !self.choice.particles.is_empty() {
            self.folder.manifest.frames_written = index + 1;
            self.folder.save()?;
        }
        Ok(())
    }

    /// Adds frame `index` to the solids' poses (`solids/poses.json`) and, with VTU, to
    /// `solids.pvd`.
    fn record_solids(&mut self, index: usize, time_s: f64, states: &[SolidState]) -> Result<()> {
        self.push_pose(index, time_s, states)?;
        let path = self.target("solids/poses.json")?;
        let frame = std::mem::take(&mut self.poses.pending);
        // The head only for the file's creation, at the first frame written.
        let head = match self.poses.file {
            None => self.poses_head()?,
            Some(_) => String::new(),
        };
        self.poses.push(
            frame,
            &path,
            |path, entries| GrowingFile::create(path, &head, entries, ",\n", POSES_TAIL),
            String::clone,
        )?;
        if self.choice.meshes.contains(&MeshFormat::Vtu) {
            let path = self.target("solids.pvd")?;
            let frame = std::mem::take(&mut self.solid_pvd.pending);
            self.solid_pvd.push(frame, &path, create_pvd, pvd_entry)?;
        }
        Ok(())
    }

    /// The solids that have a mesh file, in the order of `poses.json`.
    fn meshed_solids(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.solids.len()).filter(|&k| self.solid_meshes[k].is_some())
    }

    /// `poses.json` up to its first frame: what the file holds and the solids with
    /// their mesh files. The frames follow, one line each, as they are written, so a
    /// run of n frames writes O(n) bytes ([`GrowingFile`]).
    fn poses_head(&self) -> Result<String> {
        let solids: Vec<serde_json::Value> = self
            .meshed_solids()
            .map(|k| {
                let s = &self.solids[k];
                let files: Vec<String> = self
                    .choice
                    .meshes
                    .iter()
                    .map(|f| format!("solids/{}.{}", s.name, f.extension()))
                    .collect();
                serde_json::json!({
                    "name": s.name,
                    "shape": s.shape.kind(),
                    "role": if s.container { "container" } else { "solid" },
                    "moves": !s.motion.is_static(),
                    "meshes": files,
                })
            })
            .collect();
        let about = serde_json::to_string(POSES_ABOUT)?;
        let solids = serde_json::to_string_pretty(&solids)?.replace('\n', "\n  ");
        Ok(format!(
            "{{\n  \"about\": {about},\n  \"solids\": {solids},\n  \"frames\": [\n"
        ))
    }

    /// Solid `k`'s mesh at `pose` (world), if it has one.
    fn posed_mesh(&self, k: usize, pose: &Pose) -> Option<TriangleMesh> {
        let mut mesh = self.solid_meshes[k].clone()?;
        pose.place_mesh(&mut mesh);
        Some(mesh)
    }

    /// The containers as the pictures draw them at `states`: vessels from their exact
    /// shape, meshes with their normals split at sharp edges.
    fn posed_pictures(&self, states: &[SolidState]) -> Vec<SolidSurface<'static>> {
        self.picture_meshes
            .iter()
            .zip(states)
            .zip(&self.solids)
            .filter_map(|((m, state), solid)| {
                Some(SolidSurface::container(
                    &solid.shape,
                    m.as_ref()?,
                    &state.pose,
                ))
            })
            .collect()
    }

    /// Adds the read-outs at `time_s` to `readouts.csv` (rewritten whole, atomically).
    fn record_readout(
        &mut self,
        positions: &[Vec3],
        states: &[SolidState],
        time_s: f64,
    ) -> Result<()> {
        let model = &self.scene.liquid.params;
        let volume_each = model.particle_mass_kg() as f64 / model.rest_density_kg_m3() as f64;
        let r = pour_sph::readout::readout(&self.solids, states, volume_each, positions, time_s);
        let header = pour_sph::readout::Readout::csv_header(&r.containers) + "\n";
        if self.readout_csv.file.is_none() {
            self.readout_csv.pending = self.replayed_rows.clone();
        }
        let row = r.csv_row();
        self.readouts.push(r);
        let path = self.target("readouts.csv")?;
        self.readout_csv.push(
            vec![row],
            &path,
            |path: &std::path::Path, rows: &[String]| {
                let rows: Vec<String> = rows.iter().map(|r| format!("{r}\n")).collect();
                GrowingFile::create(path, &header, &rows, "", "")
            },
            |row: &String| format!("{row}\n"),
        )?;
        Ok(())
    }

    /// The last frame's read-outs, if any frame was written by this run.
    pub fn last_readout(&self) -> Option<&pour_sph::readout::Readout> {
        self.readouts.last()
    }

    /// `readouts.png`: the volume each container holds, in the air and spilled, and
    /// each container's fill height, against time.
    fn plot_readouts(&mut self) -> Result<()> {
        use crate::plot::{PALETTE, Panel, Series, Style};
        let names: Vec<String> = self
            .solids
            .iter()
            .filter(|s| s.container)
            .map(|s| s.name.clone())
            .collect();
        // Per row: time, then per container (held mL, height m), then in the air and
        // spilled (mL). A resumed run's earlier rows come from the CSV, whose columns
        // are those of `Readout::csv_row`.
        let mut rows: Vec<Vec<f64>> = Vec::new();
        let c = names.len();
        for row in &self.replayed_rows {
            let v: Vec<f64> = row.split(',').filter_map(|x| x.parse().ok()).collect();
            if v.len() == 1 + 4 * c + 7 {
                let mut r = vec![v[0]];
                for k in 0..c {
                    r.push(v[1 + 4 * k + 2]);
                    r.push(v[1 + 4 * k + 3]);
                }
                let tail = 1 + 4 * c;
                r.push(v[tail + 1] * 1e6);
                r.push(v[tail + 4]);
                rows.push(r);
            }
        }
        for r in &self.readouts {
            let mut row = vec![r.time_s];
            for k in 0..c {
                let h = r.containers.get(k);
                row.push(h.map_or(0.0, |h| h.held_ml));
                row.push(h.map_or(0.0, |h| h.fill_height_m));
            }
            row.push(r.airborne_m3 * 1e6);
            row.push(r.spilled_ml);
            rows.push(row);
        }
        if rows.is_empty() {
            return Ok(());
        }
        let t_end = rows.last().map_or(1.0, |r| r[0]).max(1e-3);
        let col = |k: usize| rows.iter().map(move |r| r[k]);
        let (air, spilled) = (1 + 2 * c, 2 + 2 * c);
        let mut max_ml: f64 = 1e-3;
        let mut max_h: f64 = 1e-4;
        for k in 0..c {
            max_ml = col(1 + 2 * k).fold(max_ml, f64::max);
            max_h = col(2 + 2 * k).fold(max_h, f64::max);
        }
        max_ml = col(air).chain(col(spilled)).fold(max_ml, f64::max) * 1.1;
        max_h *= 1.1;
        let line = |label: String, k: usize, colour: usize| Series {
            label,
            points: rows.iter().map(|r| (r[0], r[k])).collect(),
            colour: PALETTE[colour % PALETTE.len()],
            style: Style::Line,
        };
        let mut volume = Vec::new();
        let mut height = Vec::new();
        for (k, name) in names.iter().enumerate() {
            volume.push(line(format!("held by {name}"), 1 + 2 * k, 1 + k));
            height.push(line(name.clone(), 2 + 2 * k, 1 + k));
        }
        volume.push(line("in the air".into(), air, 1 + c));
        volume.push(line("spilled".into(), spilled, 2 + c));
        let panels = [
            Panel {
                title: "volume (mL)".into(),
                x_label: "t (s)".into(),
                y_label: "mL".into(),
                x_range: (0.0, t_end),
                y_range: (0.0, max_ml),
                series: volume,
                legend_left: true,
            },
            Panel {
                title: "fill height (m)".into(),
                x_label: "t (s)".into(),
                y_label: "m".into(),
                x_range: (0.0, t_end),
                y_range: (0.0, max_h),
                series: height,
                legend_left: true,
            },
        ];
        let path = self.target("readouts.png")?;
        crate::plot::write_png(&panels, &path)
    }

    /// Frame `index`'s poses of the solids, relative to frame 0 (the mesh files' pose),
    /// as a line of `poses.json`: for a moving solid with VTU, its mesh posed at this
    /// frame for ParaView too.
    fn push_pose(&mut self, index: usize, time_s: f64, states: &[SolidState]) -> Result<()> {
        let mut poses = Vec::new();
        for (k, state) in states.iter().enumerate().take(self.solids.len()) {
            if self.solid_meshes[k].is_none() {
                continue;
            }
            let (first, now) = (self.first_poses[k], state.pose);
            // x' = R x + p from the pose at frame 0 to now.
            let r = now.orientation * first.orientation.conjugate();
            let p = now.position_m - r * first.position_m;
            poses.push(serde_json::json!({
                "solid": self.solids[k].name,
                "position_m": p.to_array(),
                "quaternion_xyzw": r.to_array(),
            }));
            if self.choice.meshes.contains(&MeshFormat::Vtu) {
                let name = self.solids[k].name.clone();
                let file = if self.solids[k].motion.is_static() {
                    format!("solids/{name}.vtu")
                } else {
                    let file = format!("solids/{name}/frame_{index:05}.vtu");
                    if let Some(posed) = self.posed_mesh(k, &now) {
                        write_mesh_at(&self.target(&file)?, &posed, Some(time_s))?;
                    }
                    file
                };
                self.solid_pvd.pending.push(TimeStep {
                    file,
                    time_s,
                    part: k as u32,
                });
            }
        }
        let line = serde_json::json!({ "frame": index, "time_s": time_s, "poses": poses });
        self.poses
            .pending
            .push(format!("    {}", serde_json::to_string(&line)?));
        Ok(())
    }

    /// The camera of the pictures: the scene's, with what it leaves out chosen to frame
    /// the containers over the whole run and the pour.
    pub fn camera(&self) -> pour_render::Camera {
        self.settings.camera_for_bounds(self.scene.subject_bounds())
    }

    /// The liquid's surface for `positions`, kept off the solids at `states`.
    pub fn mesh(&self, positions: &[Vec3], states: &[SolidState]) -> Result<TriangleMesh> {
        let solid = |p: Vec3| pour_sph::simulation::solid_distance(&self.solids, states, p);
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
        self.settle_encoding()?;
        let clock = std::time::Instant::now();
        let Animation { gif, sheet } = self.take_animation()?;
        if let Some(gif) = gif {
            self.target("pour.gif")?;
            gif.finish()?;
            notes.push(format!(
                "animation: {}",
                self.folder.dir().join("pour.gif").display()
            ));
            let path = self.target("contact_sheet.png")?;
            sheet.write(&path)?;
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

/// An index file of a run (`.pvd`, `.series`, `readouts.csv`) that grows by one frame's
/// entries at a time ([`GrowingFile`]): created at the first frame this run writes,
/// with the entries of the frames replayed from an earlier run (`pending`) before it.
#[derive(Debug)]
struct Index<T> {
    pending: Vec<T>,
    file: Option<GrowingFile>,
}

impl<T> Default for Index<T> {
    fn default() -> Self {
        Self {
            pending: Vec::new(),
            file: None,
        }
    }
}

impl<T> Index<T> {
    /// Adds one frame's `entries`: creates the file at `path` by `create` with every
    /// entry so far, or appends them as `entry` writes each.
    fn push(
        &mut self,
        entries: Vec<T>,
        path: &std::path::Path,
        create: impl FnOnce(&std::path::Path, &[T]) -> pour_sph::Result<GrowingFile>,
        entry: impl Fn(&T) -> String,
    ) -> Result<()> {
        match &mut self.file {
            Some(file) => {
                let lines: Vec<String> = entries.iter().map(entry).collect();
                file.append(&lines)?;
            }
            None => {
                self.pending.extend(entries);
                self.file = Some(create(path, &self.pending)?);
                self.pending.clear();
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests;
