//! Conversions between the engine and Python: errors into Python exceptions, particle
//! arrays into numpy arrays, and the renderer's and writers' choices from Python's
//! arguments.

use crate::{PourError, SceneError, SimulationError};
use numpy::ndarray::Array2;
use numpy::{PyArray1, PyArray2};
use pour_sph::io::mesh_io::MeshFormat;
use pour_sph::math::Vec3;
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use std::path::Path;

/// The Python exception for an engine error.
pub(crate) fn engine_error(e: pour_sph::Error) -> PyErr {
    match e {
        pour_sph::Error::InvalidInput { .. } | pour_sph::Error::Parse { .. } => {
            SceneError::new_err(e.to_string())
        }
        pour_sph::Error::Diverged { .. } => SimulationError::new_err(e.to_string()),
        pour_sph::Error::Io { path, error } => os_error(&path, &error),
    }
}

/// The Python exception for a renderer error.
pub(crate) fn render_error(e: pour_render::Error) -> PyErr {
    match e {
        pour_render::Error::Io { path, error } => os_error(&path, &error),
        other => PourError::new_err(other.to_string()),
    }
}

/// `OSError(errno, message, path)`: Python picks the subclass from the errno
/// (`FileNotFoundError`, `PermissionError`, ...).
pub(crate) fn os_error(path: &Path, error: &std::io::Error) -> PyErr {
    match error.raw_os_error() {
        Some(errno) => {
            // Python prints `[Errno N] MESSAGE: 'PATH'`: the message without Rust's
            // ` (os error N)`.
            let text = error.to_string();
            let suffix = format!(" (os error {errno})");
            let message = text.strip_suffix(&suffix).unwrap_or(&text).to_string();
            PyOSError::new_err((errno, message, path.display().to_string()))
        }
        None => PyOSError::new_err(format!("{}: {error}", path.display())),
    }
}

/// An error about an override or a scene name in Python's words: the engine names them
/// as `pour run` takes them (`<command line>: field `--duration``), Python code sets
/// `Scene.duration_s`.
pub(crate) fn in_python_words(e: pour_sph::Error) -> pour_sph::Error {
    match e {
        pour_sph::Error::InvalidInput {
            file,
            field,
            message,
        } => {
            let field = match field.as_str() {
                "--particles" => "particles".to_string(),
                "--duration" => "duration_s".to_string(),
                "--fps" => "fps".to_string(),
                "--preset" => "preset".to_string(),
                "--neighbors" => "neighbors".to_string(),
                _ => field,
            };
            let file = if file == "<command line>" {
                "<python>".to_string()
            } else {
                file
            };
            pour_sph::Error::InvalidInput {
                file,
                field,
                message,
            }
        }
        other => other,
    }
}

/// The particles' vectors as an (n, 3) float32 array (copied).
pub(crate) fn vectors<'py>(py: Python<'py>, v: &[Vec3]) -> Bound<'py, PyArray2<f32>> {
    let flat: Vec<f32> = v.iter().flat_map(|x| x.to_array()).collect();
    let array = Array2::from_shape_vec((v.len(), 3), flat).expect("n × 3 values");
    PyArray2::from_owned_array(py, array)
}

/// `values[slots[k]]` for every k, as a numpy array.
pub(crate) fn gather<'py, T: numpy::Element + Copy>(
    py: Python<'py>,
    values: &[T],
    slots: &[u32],
) -> Bound<'py, PyArray1<T>> {
    PyArray1::from_vec(py, slots.iter().map(|&s| values[s as usize]).collect())
}

/// The look of the scene's liquid (as `pour run` chooses it).
pub(crate) fn liquid_look(scene: &pour_sph::scene::Scene) -> pour_render::LiquidLook {
    match scene.liquid.colour_name.as_str() {
        "red-wine" => pour_render::LiquidLook::red_wine(),
        "water" => pour_render::LiquidLook::water(),
        _ => {
            let c = scene.liquid.colour_rgb;
            let srgb = pour_render::shading::linear_to_srgb;
            pour_render::LiquidLook::from_rgb([srgb(c[0]), srgb(c[1]), srgb(c[2])])
        }
    }
}

/// The formats of a `formats` argument (the names of `pour run --formats`).
pub(crate) fn parse_formats(
    formats: &[String],
) -> PyResult<(Vec<pour_sph::io::ParticleFormat>, Vec<MeshFormat>)> {
    let mut particles = Vec::new();
    let mut meshes = Vec::new();
    for f in formats {
        let (p, m) = match f.as_str() {
            "vtu" => (
                Some(pour_sph::io::ParticleFormat::Vtu),
                Some(MeshFormat::Vtu),
            ),
            "ply" => (
                Some(pour_sph::io::ParticleFormat::Ply),
                Some(MeshFormat::Ply),
            ),
            "obj" => (None, Some(MeshFormat::Obj)),
            "bgeo" => (Some(pour_sph::io::ParticleFormat::Bgeo), None),
            other => {
                return Err(PyValueError::new_err(format!(
                    "format `{other}`: expected `vtu`, `ply`, `obj` or `bgeo`"
                )));
            }
        };
        if let Some(p) = p.filter(|p| !particles.contains(p)) {
            particles.push(p);
        }
        if let Some(m) = m.filter(|m| !meshes.contains(m)) {
            meshes.push(m);
        }
    }
    Ok((particles, meshes))
}
