//! # pour-sph
//!
//! The engine of the `pour` program (the crate is `pour-sph` on crates.io, as `pour` was
//! taken; the command stays `pour`).
//!
//! Smoothed Particle Hydrodynamics (SPH) of liquid poured into vessels, after
//! Song et al. 2012 ("Research on dynamics particles modeling of water into vessel") and
//! Müller, Charypar & Gross 2003, with surface reconstruction by marching cubes.
//!
//! The pipeline, one module each, every module using only those before it:
//! [`math`] → [`kernel`] → [`neighbors`] → [`particles`], [`vessel`] and [`solid`]
//! (shapes in their own frames, posed by motions) and [`boundary`] (walls of moving
//! solids: density maps, fixed particles, the guard) → [`solver`] → [`emitter`] →
//! [`simulation`], driven by a [`scene`]; [`readout`] measures what each container
//! holds. [`surface`] takes
//! plain positions and gives meshes; [`io`] reads and writes particle and mesh files.
//! [`validation`] runs the validation cases (dam break, hydrostatic tank, fill) and
//! returns their figures.
//!
//! ## A scene built in code, run, read and meshed
//!
//! ```
//! use pour_sph::io::{ParticleFrame, mesh_io::write_mesh};
//! use pour_sph::math::Vec3;
//! use pour_sph::scene::{Overrides, Scene, Source};
//! use pour_sph::simulation::Simulation;
//! use pour_sph::surface::{SurfaceParams, reconstruct_surface};
//!
//! // Start from a built-in scene and change it in code: 400 particles of water in a
//! // block above the cube vessel, 0.1 s.
//! let mut scene = Scene::built_in("cube", &Overrides {
//!     preset: Some(pour_sph::preset::Preset::Water),
//!     particles: Some(400),
//!     ..Default::default()
//! })?;
//! scene.duration_s = 0.1;
//! if let Source::Block { center_m, .. } = &mut scene.sources[0] {
//!     *center_m = Vec3::new(0.0, 0.0, 0.25);
//! }
//! // `Simulation::new` checks the scene as a scene file is checked.
//! let mut sim = Simulation::new(scene)?;
//! sim.advance_to(0.1)?;
//!
//! // The particles, in memory order (reordered for speed) or in creation order.
//! let p = sim.particles();
//! assert_eq!(p.len(), 400);
//! let frame = ParticleFrame::of(p);
//! assert_eq!(frame.id, (0..400).collect::<Vec<u32>>());
//!
//! // Their surface: a closed mesh around the liquid.
//! let radius = sim.scene().liquid.params.particle_radius_m();
//! let mesh = reconstruct_surface(&frame.position, &SurfaceParams::new(radius), None)?;
//! assert!(mesh.volume() > 0.0);
//!
//! // Files: the frame and the mesh in any format by extension (VTU, PLY, OBJ, BGEO).
//! let dir = std::env::temp_dir().join(format!("pour-doc-{}", std::process::id()));
//! std::fs::create_dir_all(&dir).map_err(|e| pour_sph::Error::io(&dir, e))?;
//! frame.write(&dir.join("frame.vtu"), sim.time_s())?;
//! write_mesh(&dir.join("surface.ply"), &mesh)?;
//! # std::fs::remove_dir_all(&dir).ok();
//! # Ok::<(), pour_sph::Error>(())
//! ```

pub mod boundary;
pub mod emitter;
pub mod error;
pub mod io;
pub mod kernel;
pub mod math;
pub mod neighbors;
pub mod particles;
pub mod preset;
pub mod readout;
pub mod scene;
pub mod simulation;
pub mod solid;
pub mod solver;
pub mod summary;
pub mod surface;
pub mod validation;
pub mod vessel;

pub use error::{Error, Result};
