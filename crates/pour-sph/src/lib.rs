//! # pour
//!
//! Smoothed Particle Hydrodynamics (SPH) of liquid poured into vessels, after
//! Song et al. 2012 ("Research on dynamics particles modeling of water into vessel") and
//! Müller, Charypar & Gross 2003, with surface reconstruction by marching cubes.
//!
//! The pipeline, one module each, every module using only those before it:
//! [`math`] → [`kernel`] → [`neighbors`] → [`particles`], [`vessel`] and [`boundary`] →
//! [`solver`] → [`emitter`] → [`simulation`], driven by a [`scene`]. [`surface`] takes
//! plain positions and gives meshes; [`io`] reads and writes particle and mesh files.
//! [`validation`] runs the validation cases (dam break, hydrostatic tank, fill) and
//! returns their figures.

pub mod boundary;
pub mod emitter;
pub mod error;
pub mod io;
pub mod kernel;
pub mod math;
pub mod neighbors;
pub mod particles;
pub mod preset;
pub mod scene;
pub mod simulation;
pub mod solver;
pub mod summary;
pub mod surface;
pub mod validation;
pub mod vessel;

pub use error::{Error, Result};
