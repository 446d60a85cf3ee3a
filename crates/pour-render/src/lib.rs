//! # pour-render
//!
//! A headless software renderer for `pour`: it draws one frame of a simulation — the
//! solids at their poses (containers as clear glass, others opaque), the liquid's
//! surface mesh, the floor and a studio sky — into an 8-bit RGB [`Image`], and turns
//! frames into animations and figures.
//!
//! The pipeline, one module each:
//! [`camera`] (framing and rays) → [`solids`] (what the frame shows: triangle meshes
//! posed in the world) and bounding volume hierarchies over the solids, the liquid's
//! mesh or the particles → [`shading`] (the light transport of one ray) → this module
//! (anti-aliased frames, in parallel over rows) → [`image`] (PNG) and [`animation`]
//! (GIF, contact sheet, MP4). [`particles`] colours the particle view, [`font`] writes
//! its numbers, and [`rest`] builds liquid at rest for tests and sample pictures.
//!
//! Frames are deterministic: every pixel is computed on its own from fixed sample
//! positions, so the bytes do not depend on the number of threads.
//!
//! Several solids, one of them tilted, are drawn with [`render_surface_solids`]:
//!
//! ```no_run
//! use glam::{Quat, Vec3};
//! use pour_sph::solid::Pose;
//! use pour_sph::vessel::{Vessel, VesselShape};
//! use pour_render::{LiquidLook, RenderSettings, SolidSurface, Stage, render_surface_solids};
//! let glass = Vessel {
//!     shape: VesselShape::Glass { radius_m: 0.1, height_m: 0.25 },
//!     position_m: Vec3::ZERO,
//!     wall_thickness_m: 0.01,
//! };
//! // A second glass held above the first, turned 60° about its middle.
//! let (turn, middle) = (Quat::from_rotation_y(60f32.to_radians()), Vec3::new(0.0, 0.0, 0.13));
//! let to = Vec3::new(0.15, 0.0, 0.4);
//! let tilted = SolidSurface::from_vessel(&glass).posed(Pose {
//!     position_m: to - turn * middle,
//!     orientation: turn,
//! });
//! let stage = Stage::new(vec![SolidSurface::from_vessel(&glass), tilted]);
//! let settings = RenderSettings::default();
//! let water = LiquidLook::water();
//! let image = render_surface_solids(&stage.solids, stage.floor_z_m, &water, None, &settings);
//! image.write_png("two.png")?;
//! # Ok::<(), pour_render::Error>(())
//! ```
//!
//! One vessel is drawn with [`render_surface`]:
//!
//! ```no_run
//! use pour_sph::vessel::{Vessel, VesselShape};
//! use pour_render::{LiquidLook, RenderSettings, render_surface, rest::liquid_at_rest};
//! let vessel = Vessel {
//!     shape: VesselShape::Glass { radius_m: 0.25, height_m: 0.6 },
//!     position_m: glam::Vec3::ZERO,
//!     wall_thickness_m: 0.03,
//! };
//! let mesh = liquid_at_rest(&vessel, 0.4 * vessel.capacity());
//! let image = render_surface(&vessel, &LiquidLook::red_wine(), Some(&mesh), &RenderSettings::default());
//! image.write_png("glass.png")?;
//! # Ok::<(), pour_render::Error>(())
//! ```

mod accel;
pub mod animation;
mod bvh;
pub mod camera;
mod contact;
pub mod error;
mod exact_wall;
pub mod font;
pub mod image;
pub mod particles;
pub mod rest;
mod reuse;
pub mod shading;
mod solid_accel;
pub mod solids;

pub use animation::{
    ContactSheet, GifWriter, Mp4Outcome, contact_sheet_frames, encode_mp4, ffmpeg_available,
};
pub use camera::Camera;
pub use error::{Error, Result};
pub use image::Image;
pub use shading::LiquidLook;
pub use solids::{SolidMaterial, SolidSurface, Stage};

use accel::{MeshAccel, SphereAccel};
use glam::Vec3;
use pour_sph::math::Aabb;
use pour_sph::scene::CameraConfig;
use pour_sph::surface::TriangleMesh;
use pour_sph::vessel::Vessel;
use rayon::prelude::*;
use reuse::{Fresh, Kept, Still};
use shading::{Environment, Event, Liquid, Scene, linear_to_srgb, tonemap};

/// What a frame shows.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum View {
    /// The liquid's surface mesh among the solids ([`render_surface`]).
    #[default]
    Surface,
    /// The particles as spheres coloured by a value, with a legend ([`render_particles`]).
    Particles,
}

impl std::str::FromStr for View {
    type Err = Error;
    fn from_str(s: &str) -> Result<View> {
        match s {
            "surface" => Ok(View::Surface),
            "particles" => Ok(View::Particles),
            other => Err(Error::InvalidArgument {
                what: format!("view `{other}`"),
                message: "expected `surface` or `particles`".into(),
            }),
        }
    }
}

/// How many samples each pixel gets.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Antialiasing {
    /// One sample at each pixel's centre.
    Off,
    /// One sample at each centre, then four more on a rotated grid where a pixel
    /// differs from a neighbour or sees a different surface: edges get 5 samples,
    /// flat areas 1. An edge seen through the liquid first gets the two of the four
    /// opposite about its centre, and stops at 3 samples where they agree with it. Open
    /// floor and sky away from the liquid are first sampled at every other pixel of
    /// every other row, and where a 2×2 block's four corners agree closely its other
    /// pixels are interpolated instead of traced.
    #[default]
    Adaptive,
    /// Four rotated-grid samples in every pixel.
    Full,
}

/// Everything about a picture except what is in it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RenderSettings {
    /// The camera; fields left out are chosen to frame the solids (or the vessel) and
    /// `frame_box_m`.
    pub camera: CameraConfig,
    /// Samples per pixel.
    pub antialiasing: Antialiasing,
    /// A box the default camera keeps in the picture besides the solids (m), e.g.
    /// where the liquid is poured from, or everywhere moving solids go. Keep it the same
    /// for all frames of a run so that the camera does not move.
    pub frame_box_m: Option<Aabb>,
}

impl RenderSettings {
    /// The camera these settings give for `vessel`.
    pub fn camera_for(&self, vessel: &Vessel) -> Camera {
        self.camera_for_bounds(vessel.bounds())
    }

    /// The camera these settings give for `solids` (as [`render_surface_solids`] and
    /// [`render_particles_solids`] choose it).
    pub fn camera_for_solids(&self, solids: &[SolidSurface<'_>]) -> Camera {
        self.camera_for_bounds(solids::bounds_of(solids))
    }

    /// The camera these settings give for a subject in the box `subject` (m): the
    /// default one frames it and `frame_box_m`.
    pub fn camera_for_bounds(&self, subject: Aabb) -> Camera {
        let mut subject = subject;
        if let Some(b) = self
            .frame_box_m
            .filter(|b| !b.is_empty() && b.min.is_finite() && b.max.is_finite())
        {
            subject = if subject.is_empty() {
                b
            } else {
                subject.union(b)
            };
        }
        Camera::from_config(&self.camera, subject)
    }
}

/// Rotated-grid supersampling offsets within a pixel (from its top-left corner).
const RGSS: [(f32, f32); 4] = [
    (0.625, 0.125),
    (0.125, 0.375),
    (0.375, 0.875),
    (0.875, 0.625),
];
/// Largest difference (display units, 0–1) between neighbours that needs no more samples.
const EDGE_THRESHOLD: f32 = 0.035;

/// Renders the surface view: `vessel` as clear glass on a floor, with the liquid
/// surface `mesh` (if any, and not empty) shaded as `look`. The same as
/// [`render_surface_solids`] with [`Stage::from_vessel`], framed by
/// [`RenderSettings::camera_for`].
pub fn render_surface(
    vessel: &Vessel,
    look: &LiquidLook,
    mesh: Option<&TriangleMesh>,
    settings: &RenderSettings,
) -> Image {
    let stage = Stage::from_vessel(vessel);
    let camera = settings.camera_for(vessel);
    surface_frame(
        &camera,
        &stage.solids,
        stage.floor_z_m,
        look,
        mesh,
        settings,
    )
}

/// Renders the surface view: every solid of `solids` as its material, above a floor
/// at height `floor_z` (m; none if not finite), with the liquid surface `mesh` (if
/// any, and not empty) shaded as `look`. The default camera frames the solids and
/// [`RenderSettings::frame_box_m`] ([`RenderSettings::camera_for_solids`]).
pub fn render_surface_solids(
    solids: &[SolidSurface<'_>],
    floor_z: f32,
    look: &LiquidLook,
    mesh: Option<&TriangleMesh>,
    settings: &RenderSettings,
) -> Image {
    let camera = settings.camera_for_solids(solids);
    surface_frame(&camera, solids, floor_z, look, mesh, settings)
}

fn surface_frame(
    camera: &Camera,
    solids: &[SolidSurface<'_>],
    floor_z: f32,
    look: &LiquidLook,
    mesh: Option<&TriangleMesh>,
    settings: &RenderSettings,
) -> Image {
    let mesh = mesh.filter(|m| !m.is_empty());
    let liquid = || mesh.map(|m| Liquid::new(MeshAccel::new(m), look));
    let frame = (floor_height(floor_z), settings.antialiasing, true);
    frame_among_solids(camera, solids, frame, || (liquid(), None))
}

/// Renders the solids above a floor at `floor_z` (m) with what `moving` builds (the
/// liquid, the particles), side by side with the solids' hierarchy; `frame` is the
/// floor's height, the anti-aliasing and whether to reuse the last frame's samples
/// (see [`reuse`]).
fn frame_among_solids<'m>(
    camera: &Camera,
    solids: &[SolidSurface<'_>],
    (floor_z, aa, reuse): (f32, Antialiasing, bool),
    moving: impl FnOnce() -> (Option<Liquid<'m>>, Option<SphereAccel>) + Send,
) -> Image {
    let (mut still, (mut liquid, spheres)) = rayon::join(
        || {
            if reuse {
                Still::take(camera, solids, floor_z)
            } else {
                Still::new(camera, solids, floor_z)
            }
        },
        moving,
    );
    // Which of the liquid's facets lie on a wall, for the tracer to cross them with
    // the glass (see `Scene::radiance`).
    if let (Some(liquid), Some(walls)) = (liquid.as_mut(), still.accel.as_ref()) {
        liquid
            .mesh
            .mark_walls(|p, limit| walls.distance(p, limit, 0.0));
    }
    let (image, fresh) = {
        let scene = Scene {
            solids: still.accel.as_ref(),
            contact: still.contact.as_ref(),
            liquid,
            spheres,
            env: Environment::new(camera.forward, floor_z),
        };
        render_scene(&scene, camera, aa, reuse.then_some(&still))
    };
    if reuse {
        still.keep(fresh);
        still.put_back();
    }
    image
}

/// The floor's height for the tracer: no floor (infinitely far down) if not finite.
fn floor_height(z: f32) -> f32 {
    if z.is_finite() { z } else { f32::NEG_INFINITY }
}

/// How the particle view colours and sizes particles.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParticleStyle<'a> {
    /// The value of each particle (e.g. speed in m/s or density in kg/m³), same
    /// length as the positions; missing or non-finite values are drawn grey.
    pub values: &'a [f32],
    /// The legend's title, e.g. `speed (m/s)`.
    pub label: &'a str,
    /// The values at the two ends of the colour map; the values' range if `None`.
    pub range: Option<(f32, f32)>,
    /// Sphere radius (m); about half the particle spacing if `None`.
    pub radius_m: Option<f32>,
}

/// Renders the particle view: the particles at `positions` as shaded spheres coloured
/// by `style.values`, inside the glass vessel, with a colour bar. The same as
/// [`render_particles_solids`] with [`Stage::from_vessel`], framed by
/// [`RenderSettings::camera_for`].
pub fn render_particles(
    vessel: &Vessel,
    positions: &[Vec3],
    style: &ParticleStyle<'_>,
    settings: &RenderSettings,
) -> Image {
    let stage = Stage::from_vessel(vessel);
    let camera = settings.camera_for(vessel);
    let size = vessel.shape.inner_half_extent();
    let frame = (stage.floor_z_m, size, settings.antialiasing);
    particles_frame(&camera, &stage.solids, frame, positions, style)
}

/// Renders the particle view: the particles at `positions` as shaded spheres coloured
/// by `style.values`, among `solids` above a floor at height `floor_z` (m; none if not
/// finite), with a colour bar. The default camera frames the solids and
/// [`RenderSettings::frame_box_m`].
pub fn render_particles_solids(
    solids: &[SolidSurface<'_>],
    floor_z: f32,
    positions: &[Vec3],
    style: &ParticleStyle<'_>,
    settings: &RenderSettings,
) -> Image {
    let camera = settings.camera_for_solids(solids);
    // The default radius is bounded by the solids' size, or the particles' without any.
    let b = solids::bounds_of(solids);
    let b = if b.is_empty() {
        let finite: Vec<Vec3> = positions
            .iter()
            .copied()
            .filter(|p| p.is_finite())
            .collect();
        Aabb::from_points(&finite)
    } else {
        b
    };
    let size = if b.is_empty() {
        0.0
    } else {
        0.5 * b.size().x.max(b.size().y)
    };
    let frame = (floor_z, size, settings.antialiasing);
    particles_frame(&camera, solids, frame, positions, style)
}

/// The particle view seen by `camera`; `frame` is the floor's height, the size that
/// bounds the default radius and the anti-aliasing.
fn particles_frame(
    camera: &Camera,
    solids: &[SolidSurface<'_>],
    (floor_z, size, antialiasing): (f32, f32, Antialiasing),
    positions: &[Vec3],
    style: &ParticleStyle<'_>,
) -> Image {
    let range = style
        .range
        .filter(|(a, b)| a.is_finite() && b.is_finite() && b > a)
        .unwrap_or_else(|| particles::value_range(style.values));
    let colours: Vec<Vec3> = (0..positions.len())
        .map(|i| {
            let v = style.values.get(i).copied().unwrap_or(f32::NAN);
            let s = (v - range.0) / (range.1 - range.0);
            Vec3::from(particles::colour_map(s).map(shading::srgb_to_linear))
        })
        .collect();
    let radius = style
        .radius_m
        .filter(|r| r.is_finite() && *r > 0.0)
        .unwrap_or_else(|| default_particle_radius(positions, size));
    let frame = (floor_height(floor_z), antialiasing, true);
    let spheres = || (None, Some(SphereAccel::new(positions, &colours, radius)));
    let mut image = frame_among_solids(camera, solids, frame, spheres);
    particles::draw_legend(&mut image, style.label, range);
    image
}

/// Half the spacing particles would have if they filled their bounding box, bounded
/// to a sensible fraction of `size` (about the vessel's inner half width).
fn default_particle_radius(positions: &[Vec3], size: f32) -> f32 {
    let finite: Vec<Vec3> = positions
        .iter()
        .copied()
        .filter(|p| p.is_finite())
        .collect();
    let size = if size.is_finite() {
        size.max(1e-3)
    } else {
        1e-3
    };
    if finite.is_empty() {
        return 0.02 * size;
    }
    let b = Aabb::from_points(&finite)
        .size()
        .max(Vec3::splat(0.01 * size));
    let spacing = (b.x * b.y * b.z / finite.len() as f32).cbrt();
    (0.5 * spacing).clamp(0.004 * size, 0.1 * size)
}

/// A sample's display colour (tonemapped, linear) and the code of surfaces met.
type Traced = (Vec3, u32);

/// Where sample `k` of pixel `(x, y)` lies in the picture (pixels from the top-left
/// corner): the pixel's centre for 0, the rotated grid's point `k − 1` for 1–4.
fn sample_point(x: usize, y: usize, k: usize) -> (f32, f32) {
    let (dx, dy) = if k == 0 { (0.5, 0.5) } else { RGSS[k - 1] };
    (x as f32 + dx, y as f32 + dy)
}

/// Traces the samples of one frame, taking those that cannot meet the liquid or the
/// particles from `still` where an earlier frame traced them.
struct Tracer<'a> {
    scene: &'a Scene<'a>,
    camera: &'a Camera,
    still: Option<&'a Still>,
}

impl Tracer<'_> {
    /// Sample `k` of pixel `(x, y)`: display colour (tonemapped, linear) and the code
    /// of surfaces met. A sample traced here that a later frame may reuse is added to
    /// `fresh`.
    fn sample(&self, x: usize, y: usize, k: usize, fresh: &mut Vec<Fresh>) -> (Vec3, u32) {
        let (px, py) = sample_point(x, y, k);
        let d = self.camera.ray_direction(px, py);
        let trace = || {
            let (c, code, opaque) = self.scene.radiance(self.camera.eye_m, d, k);
            (tonemap(c), code, opaque)
        };
        let Some(still) = self.still else {
            let (c, code, _) = trace();
            return (c, code);
        };
        if self.may_meet_moving(d, k) {
            let (c, code, _) = trace();
            return (c, code);
        }
        if let Some(kept) = still.get(x, y, k) {
            return (kept.colour, kept.code);
        }
        let (colour, code, opaque) = trace();
        if !opaque {
            let p = y * self.camera.width_px as usize + x;
            fresh.push((p as u32, k as u8, Kept { colour, code }));
        }
        (colour, code)
    }

    /// Whether the camera ray along `d`, or the shadow ray of sample `k` from where it
    /// meets the floor, may meet the liquid or a particle (see [`reuse`]).
    fn may_meet_moving(&self, d: Vec3, k: usize) -> bool {
        let scene = self.scene;
        let meets = |o: Vec3, dir: Vec3| {
            scene
                .liquid
                .as_ref()
                .is_some_and(|l| l.mesh.may_meet(o, dir))
                || scene.spheres.as_ref().is_some_and(|s| s.may_meet(o, dir))
        };
        let eye = self.camera.eye_m;
        if meets(eye, d) {
            return true;
        }
        let floor_t = (scene.env.floor_z() - eye.z) / d.z;
        if d.z < -1e-6 && floor_t.is_finite() && floor_t > 0.0 {
            let dirs = scene.env.shadow_dirs();
            return meets(eye + d * floor_t, dirs[k % dirs.len()]);
        }
        false
    }
}

/// Largest difference (display units) between an edge pixel's centre sample through
/// the liquid and each of its first two rotated-grid samples for which the other two
/// are not traced: the liquid's rippled surface makes most of its pixels edges, and
/// their samples were three quarters of a frame's work once the rest was reused.
const STOP_THRESHOLD: f32 = 0.0175;

/// Whether a sample's code (its first three surfaces, three bits each) has the liquid.
fn through_liquid(code: u32) -> bool {
    (0..3).any(|i| (code >> (3 * i)) & 7 == Event::Liquid as u32)
}

/// Largest difference (display units) between the four corners of a 2×2 block of open
/// floor or sky whose other pixels are interpolated instead of traced.
const FLAT_THRESHOLD: f32 = 0.01;

/// Screen rectangles `(x0, y0, x1, y1)` (pixels) where every pixel is traced: around
/// the liquid, the particles and opaque solids, and around their shadows on the
/// floor, where a drop or its shadow could fall between the coarse samples. (Glass is
/// never open floor, and its shadow has no detail finer than its walls.) The whole
/// picture if any of them is behind the camera.
fn detail_rects(scene: &Scene<'_>, camera: &Camera) -> Vec<[f32; 4]> {
    let whole = vec![[
        f32::NEG_INFINITY,
        f32::NEG_INFINITY,
        f32::INFINITY,
        f32::INFINITY,
    ]];
    let boxes = [
        scene.liquid.as_ref().and_then(|l| l.mesh.bounds()),
        scene.spheres.as_ref().and_then(|s| s.bounds()),
        scene.solids.as_ref().and_then(|s| s.opaque_bounds()),
    ];
    let mut rects = Vec::new();
    for (min, max) in boxes.into_iter().flatten() {
        let (mut x0, mut y0, mut x1, mut y1) =
            (f32::INFINITY, f32::INFINITY, -f32::INFINITY, -f32::INFINITY);
        for i in 0..8 {
            let c = Vec3::new(
                if i & 1 == 0 { min.x } else { max.x },
                if i & 2 == 0 { min.y } else { max.y },
                if i & 4 == 0 { min.z } else { max.z },
            );
            let mut points = vec![c];
            for l in scene.env.shadow_dirs() {
                if l.z > 1e-3 && scene.env.floor_z().is_finite() {
                    let drop = (c.z - scene.env.floor_z()).max(0.0) / l.z;
                    points.push(c - l * drop);
                }
            }
            for p in points {
                let Some((x, y, _)) = camera
                    .project(p)
                    .filter(|(x, y, _)| x.is_finite() && y.is_finite())
                else {
                    return whole;
                };
                (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
            }
        }
        rects.push([x0 - 2.0, y0 - 2.0, x1 + 2.0, y1 + 2.0]);
    }
    rects
}

/// Renders `scene` seen by `camera`; with `still`, samples an earlier frame traced are
/// reused where they cannot have changed. Returns the picture and the samples traced
/// here that a later frame may reuse.
fn render_scene(
    scene: &Scene<'_>,
    camera: &Camera,
    aa: Antialiasing,
    still: Option<&Still>,
) -> (Image, Vec<Fresh>) {
    let (w, h) = (camera.width_px as usize, camera.height_px as usize);
    let tracer = Tracer {
        scene,
        camera,
        still,
    };
    let mut fresh = Vec::new();
    // Adaptive: first every other pixel of every other row; a 2×2 block of open floor
    // or sky whose four corners agree gets its other pixels interpolated.
    let coarse = aa == Antialiasing::Adaptive;
    let grid: Vec<Vec<Traced>> = if coarse {
        let (grid, kept): (Vec<Vec<Traced>>, Vec<Vec<Fresh>>) = (0..h.div_ceil(2))
            .into_par_iter()
            .map(|gy| {
                let mut fresh = Vec::new();
                let row = (0..w.div_ceil(2))
                    .map(|gx| tracer.sample(2 * gx, 2 * gy, 0, &mut fresh))
                    .collect();
                (row, fresh)
            })
            .unzip();
        fresh.extend(kept.into_iter().flatten());
        grid
    } else {
        Vec::new()
    };
    let detail = if coarse {
        detail_rects(scene, camera)
    } else {
        Vec::new()
    };
    let flat_block = |bx: usize, by: usize| -> Option<[(Vec3, u32); 4]> {
        let (x0, y0) = (2 * bx, 2 * by);
        if x0 + 2 >= w || y0 + 2 >= h {
            return None;
        }
        let (fx0, fy0, fx1, fy1) = (x0 as f32, y0 as f32, x0 as f32 + 3.0, y0 as f32 + 3.0);
        if detail
            .iter()
            .any(|r| fx1 >= r[0] && fx0 <= r[2] && fy1 >= r[1] && fy0 <= r[3])
        {
            return None;
        }
        let c = [
            grid[by][bx],
            grid[by][bx + 1],
            grid[by + 1][bx],
            grid[by + 1][bx + 1],
        ];
        let code = c[0].1;
        if !(code == Event::Sky as u32 || code == Event::Floor as u32)
            || c.iter().any(|s| s.1 != code)
        {
            return None;
        }
        let lo = c.iter().fold(Vec3::INFINITY, |m, s| m.min(s.0));
        let hi = c.iter().fold(Vec3::NEG_INFINITY, |m, s| m.max(s.0));
        ((hi - lo).max_element() <= FLAT_THRESHOLD).then_some(c)
    };
    // The rotated-grid samples added to `acc` one by one (the order of the sums fixes
    // the bytes).
    let rgss = |x: usize, y: usize, mut acc: Vec3, fresh: &mut Vec<Fresh>| {
        for k in 1..=RGSS.len() {
            acc += tracer.sample(x, y, k, fresh).0;
        }
        acc
    };
    let (rows, kept): (Vec<Vec<Traced>>, Vec<Vec<Fresh>>) = (0..h)
        .into_par_iter()
        .map(|y| {
            let mut fresh = Vec::new();
            let row = (0..w)
                .map(|x| match aa {
                    Antialiasing::Full => (rgss(x, y, Vec3::ZERO, &mut fresh) * 0.25, 0),
                    Antialiasing::Adaptive if coarse => {
                        let (bx, by) = (x / 2, y / 2);
                        if x % 2 == 0 && y % 2 == 0 {
                            return grid[by][bx];
                        }
                        let Some(c) = flat_block(bx, by) else {
                            return tracer.sample(x, y, 0, &mut fresh);
                        };
                        let v = match (x % 2, y % 2) {
                            (1, 0) => 0.5 * (c[0].0 + c[1].0),
                            (0, 1) => 0.5 * (c[0].0 + c[2].0),
                            _ => 0.25 * (c[0].0 + c[1].0 + c[2].0 + c[3].0),
                        };
                        (v, c[0].1)
                    }
                    _ => tracer.sample(x, y, 0, &mut fresh),
                })
                .collect();
            (row, fresh)
        })
        .unzip();
    fresh.extend(kept.into_iter().flatten());
    let differs = |a: &(Vec3, u32), b: &(Vec3, u32)| {
        a.1 != b.1 || (a.0 - b.0).abs().max_element() > EDGE_THRESHOLD
    };
    let (refined, kept): (Vec<Vec<Vec3>>, Vec<Vec<Fresh>>) = (0..h)
        .into_par_iter()
        .map(|y| {
            let mut fresh = Vec::new();
            let row = (0..w)
                .map(|x| {
                    let here = &rows[y][x];
                    if aa != Antialiasing::Adaptive {
                        return here.0;
                    }
                    let edge = (x > 0 && differs(here, &rows[y][x - 1]))
                        || (x + 1 < w && differs(here, &rows[y][x + 1]))
                        || (y > 0 && differs(here, &rows[y - 1][x]))
                        || (y + 1 < h && differs(here, &rows[y + 1][x]));
                    if !edge {
                        return here.0;
                    }
                    if !through_liquid(here.1) {
                        return rgss(x, y, here.0, &mut fresh) / 5.0;
                    }
                    // Through the liquid, first the two samples opposite about the
                    // centre: where they agree with it, the other two are not traced.
                    let s1 = tracer.sample(x, y, 1, &mut fresh);
                    let s3 = tracer.sample(x, y, 3, &mut fresh);
                    let agrees = |s: &Traced| {
                        s.1 == here.1 && (s.0 - here.0).abs().max_element() <= STOP_THRESHOLD
                    };
                    if agrees(&s1) && agrees(&s3) {
                        return (here.0 + s1.0 + s3.0) / 3.0;
                    }
                    let s2 = tracer.sample(x, y, 2, &mut fresh);
                    let s4 = tracer.sample(x, y, 4, &mut fresh);
                    (here.0 + s1.0 + s2.0 + s3.0 + s4.0) / 5.0
                })
                .collect();
            (row, fresh)
        })
        .unzip();
    fresh.extend(kept.into_iter().flatten());
    let mut rgb = Vec::with_capacity(w * h * 3);
    for row in refined {
        for c in row {
            rgb.extend_from_slice(&[
                linear_to_srgb(c.x),
                linear_to_srgb(c.y),
                linear_to_srgb(c.z),
            ]);
        }
    }
    let image = Image {
        width: w as u32,
        height: h as u32,
        rgb,
    };
    (image, fresh)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A code holds the first three surfaces a sample met, three bits each.
    #[test]
    fn through_liquid_reads_the_codes_three_surfaces() {
        let code = |events: &[Event]| events.iter().fold(0, |c, &e| c * 8 + e as u32);
        assert!(through_liquid(code(&[Event::Liquid])));
        assert!(through_liquid(code(&[Event::Glass, Event::Liquid])));
        assert!(through_liquid(code(&[
            Event::Glass,
            Event::Glass,
            Event::Liquid
        ])));
        assert!(!through_liquid(code(&[
            Event::Glass,
            Event::Glass,
            Event::Floor
        ])));
        assert!(!through_liquid(code(&[Event::Sky])));
        assert!(!through_liquid(0));
    }
}
