//! # pour-py
//!
//! The Python module `pour`: scenes, simulations, particle arrays (numpy), frame files,
//! pictures and read-outs of the `pour` engine ([`pour_sph`], [`pour_render`]), built
//! with maturin (`pip install ./crates/pour-py`). The Python-facing documentation is in
//! the docstrings below and in the type stub `pour.pyi`; the README's "Python" section
//! has an example and the measured costs.
//!
//! Errors come back as Python exceptions carrying the engine's messages:
//! [`pour_sph::Error::InvalidInput`] and [`pour_sph::Error::Parse`] as `pour.SceneError`,
//! [`pour_sph::Error::Diverged`] as `pour.SimulationError` (both subclasses of
//! `pour.PourError`), [`pour_sph::Error::Io`] as `OSError` (with its errno, so a missing
//! file is a `FileNotFoundError`).
//!
//! The simulation steps with the GIL released, so other Python threads run meanwhile.

mod convert;

use convert::{
    engine_error, gather, in_python_words, liquid_look, os_error, parse_formats, render_error,
    vectors,
};
use numpy::{PyArray1, PyArray2};
use pour_sph::io::ParticleFrame;
use pour_sph::io::mesh_io::write_mesh_at;
use pour_sph::math::Vec3;
use pour_sph::neighbors::NeighborMethod;
use pour_sph::preset::Preset;
use pour_sph::scene::Overrides;
use pour_sph::surface::{SurfaceParams, TriangleMesh, reconstruct_surface};
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

create_exception!(
    pour,
    PourError,
    PyException,
    "Base class of the errors of `pour` (besides `OSError` for files and `ValueError` for bad arguments)."
);
create_exception!(
    pour,
    SceneError,
    PourError,
    "A scene is wrong: the message names the file (or `<built-in NAME>`, `<python>`), the field and what is expected."
);
create_exception!(
    pour,
    SimulationError,
    PourError,
    "The simulation became unstable (non-finite state, impossible speeds, liquid through the floor): the message says at which step and the likely cause."
);

/// The process that last used the engine (0: none yet).
static ENGINE_PROCESS: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);

/// Refuses to run in a process forked from one that used the engine's thread pool:
/// `fork` copies the pool but not its worker threads, so the first parallel loop would
/// wait for ever (found in review: `multiprocessing.Pool` with Linux's default `fork`
/// hung). A forked process whose parent never started the pool starts its own.
fn fork_guard() -> PyResult<()> {
    use std::sync::atomic::Ordering::Relaxed;
    let me = std::process::id();
    let last = ENGINE_PROCESS.load(Relaxed);
    if last != me {
        // The first use here; `build_global` fails only if the pool was started before,
        // which in a new process means in the parent it was forked from.
        if last != 0 && rayon::ThreadPoolBuilder::new().build_global().is_err() {
            return Err(PourError::new_err(
                "pour was used in the process this one was forked from, and its worker threads do not survive a fork: start worker processes with multiprocessing's `spawn` or `forkserver` method (`multiprocessing.get_context(\"spawn\")`, or `mp_context=` of `ProcessPoolExecutor`), or use pour only in the workers",
            ));
        }
        ENGINE_PROCESS.store(me, Relaxed);
    }
    Ok(())
}

/// Where a scene's TOML text comes from, kept so that edits re-resolve it.
#[derive(Clone, Debug)]
enum Origin {
    /// A built-in scene by name.
    BuiltIn(String),
    /// TOML text; `file` names it in error messages (a path or `<python>`), and its
    /// mesh files are found from `dir` (the scene file's folder, or the working folder
    /// when the text was given), fixed when the scene was made: an edit or a pickle
    /// read elsewhere finds the same meshes.
    Toml {
        text: String,
        file: String,
        dir: PathBuf,
    },
}

/// A checked scene: what to simulate, with every default filled in.
///
/// Load one with `Scene.built_in(name)`, `Scene.from_file(path)` or
/// `Scene.from_toml(text)`. `particles`, `preset`, `duration_s` and `fps` can be set:
/// each is the override of the same name of `pour run` (`--particles`, `--preset`,
/// `--duration`, `--fps`) and the scene is checked again at once, raising `SceneError`
/// (and keeping its earlier values) if the result is not a valid scene. A `Simulation`
/// takes a copy: editing a scene afterwards does not change a running simulation.
#[pyclass(module = "pour")]
#[derive(Clone, Debug)]
struct Scene {
    origin: Origin,
    overrides: Overrides,
    resolved: pour_sph::scene::Scene,
}

impl Scene {
    /// Resolves `origin` with `overrides`.
    fn resolve(origin: &Origin, overrides: &Overrides) -> pour_sph::Result<pour_sph::scene::Scene> {
        match origin {
            Origin::BuiltIn(name) => pour_sph::scene::Scene::built_in(name, overrides),
            Origin::Toml { text, file, dir } => {
                pour_sph::scene::Scene::from_toml_in(text, file, Some(dir), overrides)
            }
        }
        .map_err(in_python_words)
    }

    fn new(origin: Origin, overrides: Overrides) -> PyResult<Self> {
        fork_guard()?;
        let resolved = Self::resolve(&origin, &overrides).map_err(engine_error)?;
        Ok(Self {
            origin,
            overrides,
            resolved,
        })
    }

    /// Applies `change` to the overrides and re-resolves; unchanged on error.
    fn edit(&mut self, change: impl FnOnce(&mut Overrides)) -> PyResult<()> {
        fork_guard()?;
        let mut overrides = self.overrides;
        change(&mut overrides);
        self.resolved = Self::resolve(&self.origin, &overrides).map_err(engine_error)?;
        self.overrides = overrides;
        Ok(())
    }
}

/// The folder of the scene file at `path`, absolute (mesh paths are relative to it).
fn scene_folder(path: &Path) -> PathBuf {
    let folder = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    std::path::absolute(&folder).unwrap_or(folder)
}

/// The working folder now, absolute (for scenes given as text).
fn working_folder() -> PathBuf {
    std::env::current_dir().unwrap_or_else(|_| PathBuf::from("."))
}

#[pymethods]
impl Scene {
    /// The built-in scene `name` (`glass`, `bowl`, `cube`, `trapezoid`; see
    /// `Scene.built_in_names()`). Raises `SceneError` for an unknown name.
    #[staticmethod]
    fn built_in(name: &str) -> PyResult<Self> {
        Self::new(Origin::BuiltIn(name.to_string()), Overrides::default())
    }

    /// The names of the built-in scenes.
    #[staticmethod]
    fn built_in_names() -> Vec<&'static str> {
        pour_sph::scene::BUILT_IN.iter().map(|(n, _)| *n).collect()
    }

    /// Reads and checks the scene file at `path` (a `str` or `os.PathLike`). Raises
    /// `OSError` if it cannot be read and `SceneError` (with the file, the field and the
    /// line) if it is not a valid scene.
    #[staticmethod]
    fn from_file(path: PathBuf) -> PyResult<Self> {
        fork_guard()?;
        // The engine's reader first: its size limit, UTF-8 check and messages.
        let resolved = pour_sph::scene::Scene::from_file(&path, &Overrides::default())
            .map_err(engine_error)?;
        let text = std::fs::read_to_string(&path).map_err(|e| os_error(&path, &e))?;
        Ok(Self {
            origin: Origin::Toml {
                text,
                file: path.display().to_string(),
                dir: scene_folder(&path),
            },
            overrides: Overrides::default(),
            resolved,
        })
    }

    /// Parses and checks a scene from TOML text (the format of scene files, README
    /// "Scene files"). `file` names the text in error messages (default `<python>`).
    /// Raises `SceneError`, e.g. for `Scene.from_toml("duration_s = -1")`.
    #[staticmethod]
    #[pyo3(signature = (text, file = "<python>"))]
    fn from_toml(text: &str, file: &str) -> PyResult<Self> {
        Self::new(
            Origin::Toml {
                text: text.to_string(),
                file: file.to_string(),
                dir: working_folder(),
            },
            Overrides::default(),
        )
    }

    /// The scene's short name (the default output folder of `pour run`).
    #[getter]
    fn name(&self) -> &str {
        &self.resolved.name
    }

    /// One line on what the scene shows.
    #[getter]
    fn description(&self) -> &str {
        &self.resolved.description
    }

    /// Total particle count of all sources. Setting it shares the new total among the
    /// sources in proportion to their counts, as `pour run --particles`.
    #[getter]
    fn particles(&self) -> usize {
        self.resolved.particle_count()
    }

    #[setter]
    fn set_particles(&mut self, count: i64) -> PyResult<()> {
        // Taken as a signed number so that a negative one is named, not an OverflowError.
        let count = usize::try_from(count).map_err(|_| {
            PyValueError::new_err(format!(
                "particles = {count}: expected a count of at least 1"
            ))
        })?;
        self.edit(|o| o.particles = Some(count))
    }

    /// The liquid preset's name: `paper`, `water`, `wine` or `water-wcsph`. Setting it
    /// replaces the scene's preset (with its defaults), as `pour run --preset`.
    #[getter]
    fn preset(&self) -> &'static str {
        self.resolved.liquid.preset.name()
    }

    #[setter]
    fn set_preset(&mut self, name: &str) -> PyResult<()> {
        let preset = Preset::from_name(name).ok_or_else(|| {
            let names: Vec<&str> = Preset::ALL.iter().map(|p| p.name()).collect();
            SceneError::new_err(format!(
                "<python>: field `preset`: `{name}`: expected one of {}",
                names.join(", ")
            ))
        })?;
        self.edit(|o| o.preset = Some(preset))
    }

    /// Simulated time of a run (s), as `pour run --duration`.
    #[getter]
    fn duration_s(&self) -> f64 {
        self.resolved.duration_s
    }

    #[setter]
    fn set_duration_s(&mut self, seconds: f64) -> PyResult<()> {
        self.edit(|o| o.duration_s = Some(seconds))
    }

    /// Output frames per second of simulated time, as `pour run --fps`.
    #[getter]
    fn fps(&self) -> f64 {
        self.resolved.fps
    }

    #[setter]
    fn set_fps(&mut self, fps: f64) -> PyResult<()> {
        self.edit(|o| o.fps = Some(fps))
    }

    /// Number of frames after the initial one: frame k is at k / fps ≤ duration_s.
    #[getter]
    fn frame_count(&self) -> usize {
        self.resolved.frame_count()
    }

    /// Radius of a liquid particle (m): half the rest spacing.
    #[getter]
    fn particle_radius_m(&self) -> f32 {
        self.resolved.liquid.params.particle_radius_m()
    }

    /// The resolved scene (every default filled in, overrides applied) as JSON, as a
    /// run's `summary.json` records it. For reading: it is not a scene file.
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string_pretty(&self.resolved).map_err(|e| PourError::new_err(e.to_string()))
    }

    /// Pickling (`pickle`, `copy`, `multiprocessing`): the scene's source (a built-in
    /// name, or its TOML text and the name of its file) and its edits; unpickled, it is
    /// resolved again, so a scene file's meshes are read again from their paths.
    #[allow(clippy::type_complexity)]
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(
        Bound<'py, PyAny>,
        (bool, String, String, PickledOverrides, Option<PathBuf>),
    )> {
        let o = &self.overrides;
        let edits = (
            o.particles,
            o.duration_s,
            o.fps,
            o.neighbors.map(|n| n.name().to_string()),
            o.preset.map(|p| p.name().to_string()),
        );
        let (built_in, text, file, dir) = match &self.origin {
            Origin::BuiltIn(name) => (true, name.clone(), String::new(), None),
            Origin::Toml { text, file, dir } => {
                (false, text.clone(), file.clone(), Some(dir.clone()))
            }
        };
        let unpickle = py.get_type::<Scene>().getattr("_unpickle")?;
        Ok((unpickle, (built_in, text, file, edits, dir)))
    }

    /// The scene of [`Self::__reduce__`]'s state.
    #[staticmethod]
    #[pyo3(signature = (built_in, text, file, edits, dir = None))]
    fn _unpickle(
        built_in: bool,
        text: String,
        file: String,
        edits: PickledOverrides,
        dir: Option<PathBuf>,
    ) -> PyResult<Self> {
        let (particles, duration_s, fps, neighbors, preset) = edits;
        let bad = |what: &str, name: &str| {
            PyValueError::new_err(format!("pickled scene: unknown {what} `{name}`"))
        };
        let neighbors = match neighbors {
            Some(n) => {
                Some(NeighborMethod::from_name(&n).ok_or_else(|| bad("neighbour search", &n))?)
            }
            None => None,
        };
        let preset = match preset {
            Some(p) => Some(Preset::from_name(&p).ok_or_else(|| bad("preset", &p))?),
            None => None,
        };
        let origin = if built_in {
            Origin::BuiltIn(text)
        } else {
            Origin::Toml {
                text,
                file,
                dir: dir.unwrap_or_else(working_folder),
            }
        };
        let overrides = Overrides {
            particles,
            duration_s,
            fps,
            neighbors,
            preset,
        };
        Self::new(origin, overrides)
    }

    fn __repr__(&self) -> String {
        format!(
            "Scene(name={:?}, preset={:?}, particles={}, duration_s={}, fps={})",
            self.resolved.name,
            self.preset(),
            self.particles(),
            self.resolved.duration_s,
            self.resolved.fps
        )
    }
}

/// A scene's edits as pickled: particles, duration (s), fps, neighbour search and preset
/// names.
type PickledOverrides = (
    Option<usize>,
    Option<f64>,
    Option<f64>,
    Option<String>,
    Option<String>,
);

/// How long the simulation runs between two looks for Ctrl-C (the GIL is taken back
/// for each look).
const SIGNAL_CHECK_EVERY: Duration = Duration::from_millis(50);

/// A running simulation of one scene.
///
/// `Simulation(scene)` sets it up at time zero (blocks placed, densities computed, as
/// frame 0 of `pour run`). `advance_to(t)` and `step()` move it on with the GIL
/// released. The particle arrays (`positions`, `velocities`, `densities`,
/// `pressures`, `ids`) are new numpy arrays copied from the engine at each read, in
/// the engine's memory order (it reorders particles for speed every 16 steps); `ids`
/// gives each row's particle number in order of creation, and `positions_by_id()` /
/// `particles_by_id()` give rows in that order, as the frame files have them.
///
/// To reproduce `pour run` exactly, advance frame by frame, `for k in range(1,
/// scene.frame_count + 1): sim.advance_to(k / scene.fps)`: steps are shortened to land
/// on each target time, so `advance_to(2.0)` in one call takes other steps than
/// `pour run` takes with its frames in between.
///
/// While a call runs with the GIL released, another thread's call on the same
/// simulation raises `RuntimeError` (already borrowed) instead of waiting.
#[pyclass(module = "pour")]
struct Simulation {
    sim: pour_sph::simulation::Simulation,
    scene: Scene,
    /// The state it was made in, as checkpoint bytes, for `reset()` (shared by copies).
    start: Arc<[u8]>,
    /// Why a step failed, if one did: the state is then broken (not finite, or thrown),
    /// and reading it on would give wrong read-outs, so every call that steps, reads
    /// out, writes, pickles or moves a solid raises this again until `reset()` (found in
    /// review: the read-outs counted the broken liquid as spilled). The raw arrays, the
    /// time and the solids stay readable, for debugging.
    failed: Option<String>,
}

// The engine's simulation moves into the closure that runs with the GIL released (and
// PyO3 shares a `#[pyclass]` between threads): it must be `Send` and `Sync`. It is:
// plain vectors and boxed solvers, no `Rc` or `Cell`. Checked here, at compile time.
const _: () = {
    const fn send_and_sync<T: Send + Sync>() {}
    send_and_sync::<pour_sph::simulation::Simulation>();
};

impl Simulation {
    /// The liquid's surface now, kept off the vessel's wall and the floor (as `pour run`,
    /// from the particles in memory order).
    fn surface(&self) -> pour_sph::Result<TriangleMesh> {
        let scene = self.sim.scene();
        let params = SurfaceParams::new(scene.liquid.params.particle_radius_m());
        let solid = |p: Vec3| self.sim.solid_distance(p);
        reconstruct_surface(&self.sim.particles().position, &params, Some(&solid))
    }

    /// `SimulationError` if an earlier step failed ([`Self::failed`]).
    fn usable(&self) -> PyResult<()> {
        fork_guard()?;
        match &self.failed {
            None => Ok(()),
            Some(why) => Err(SimulationError::new_err(format!(
                "an earlier step failed, so the state is not usable; call reset() or make a new Simulation. It failed with: {why}"
            ))),
        }
    }

    /// Steps until `t_end` (or one step if `one`), with the GIL released, taking it back
    /// every [`SIGNAL_CHECK_EVERY`] to let Ctrl-C (KeyboardInterrupt) through.
    fn run(&mut self, py: Python<'_>, t_end: f64, one: bool) -> PyResult<()> {
        self.usable()?;
        loop {
            let sim = &mut self.sim;
            let done = py.detach(|| -> pour_sph::Result<bool> {
                if one {
                    sim.step(t_end)?;
                    return Ok(true);
                }
                let started = Instant::now();
                // The loop of `Simulation::advance_to` (and of `pour run`).
                while sim.time_s() < t_end - 1e-12 {
                    sim.step(t_end)?;
                    if started.elapsed() > SIGNAL_CHECK_EVERY {
                        return Ok(sim.time_s() >= t_end - 1e-12);
                    }
                }
                Ok(true)
            });
            let done = match done {
                Ok(done) => done,
                Err(e) => {
                    if matches!(e, pour_sph::Error::Diverged { .. }) {
                        self.failed = Some(e.to_string());
                    }
                    return Err(engine_error(e));
                }
            };
            if done {
                return Ok(());
            }
            py.check_signals()?;
        }
    }
}

/// `v` as the engine's f32 vector (a value beyond f32 becomes infinite, which the
/// engine refuses, naming the argument).
fn f32s(v: [f64; 3]) -> Vec3 {
    Vec3::new(v[0] as f32, v[1] as f32, v[2] as f32)
}

#[pymethods]
impl Simulation {
    /// Sets up `scene` at time zero: blocks placed, emitters ready, walls lined, and the
    /// densities and pressures computed (as frame 0 of `pour run`). Raises
    /// `SceneError` if the scene cannot run.
    #[new]
    fn py_new(py: Python<'_>, scene: &Bound<'_, Scene>) -> PyResult<Self> {
        fork_guard()?;
        // A copy, and the scene let go before the GIL is: another thread may edit it
        // meanwhile (found in review: a sweep's `scene.particles = n` raised "Already
        // borrowed" while a Simulation of it was being made).
        let scene: Scene = scene.borrow().clone();
        let resolved = scene.resolved.clone();
        let sim = py
            .detach(|| -> pour_sph::Result<_> {
                let mut sim = pour_sph::simulation::Simulation::new(resolved)?;
                sim.refresh_density()?;
                Ok(sim)
            })
            .map_err(engine_error)?;
        Ok(Self {
            start: sim.checkpoint().into(),
            sim,
            scene,
            failed: None,
        })
    }

    /// The whole state of the run as bytes (the format of `pour run`'s checkpoints):
    /// particles, time, figures, emitters, the solver's warm starts, and each solid's
    /// pose and motion (one set by `set_pose` or `set_tilt` too).
    /// `Simulation.from_checkpoint(scene, data)` goes on from it bit for bit.
    fn checkpoint<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        self.usable()?;
        Ok(PyBytes::new(py, &self.sim.checkpoint()))
    }

    /// The simulation of `scene` in the state `data` holds (from `checkpoint()` of a
    /// run of the same scene), without settling its fills again; its `reset()` goes
    /// back to that state. Raises `SceneError` for data that is damaged or of another
    /// scene.
    #[staticmethod]
    fn from_checkpoint(py: Python<'_>, scene: &Bound<'_, Scene>, data: &[u8]) -> PyResult<Self> {
        fork_guard()?;
        let scene: Scene = scene.borrow().clone();
        let resolved = scene.resolved.clone();
        let sim = py
            .detach(|| {
                pour_sph::simulation::Simulation::from_checkpoint(resolved, data, "<checkpoint>")
            })
            .map_err(engine_error)?;
        Ok(Self {
            sim,
            scene,
            start: data.into(),
            failed: None,
        })
    }

    /// Back to the state the simulation was made in (time zero with the fills settled,
    /// or the checkpoint it was made from), the solids' motions as they were then: from
    /// there on the same bytes as a new `Simulation(scene)`, without settling the fills
    /// or building the walls again (seconds for a filled cup). That state is kept as
    /// checkpoint bytes, about 80 bytes per particle.
    fn reset(&mut self, py: Python<'_>) -> PyResult<()> {
        fork_guard()?;
        let (sim, start) = (&mut self.sim, &self.start);
        // In place: the walls (density maps, fixed particles) are kept, not built again.
        py.detach(|| sim.restore_checkpoint(start, "<start>"))
            .map_err(engine_error)?;
        self.failed = None;
        Ok(())
    }

    /// An independent copy of the simulation in its state now (its walls' density maps,
    /// which never change, are shared): both go on bit for bit alike until one is
    /// changed, and `reset()` takes either back to the same start. `copy.copy` and
    /// `copy.deepcopy` make the same.
    fn copy(&self) -> Self {
        Self {
            sim: self.sim.clone(),
            scene: self.scene.clone(),
            start: self.start.clone(),
            failed: self.failed.clone(),
        }
    }

    fn __copy__(&self) -> Self {
        self.copy()
    }

    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> Self {
        self.copy()
    }

    /// Pickling (`pickle`, `multiprocessing`): the scene, the state now and the start
    /// (for `reset()`), as checkpoint bytes; unpickled, it goes on bit for bit.
    #[allow(clippy::type_complexity)]
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(
        Bound<'py, PyAny>,
        (Scene, Bound<'py, PyBytes>, Bound<'py, PyBytes>),
    )> {
        self.usable()?;
        let unpickle = py.get_type::<Simulation>().getattr("_unpickle")?;
        let state = PyBytes::new(py, &self.sim.checkpoint());
        Ok((
            unpickle,
            (self.scene.clone(), state, PyBytes::new(py, &self.start)),
        ))
    }

    /// The simulation of [`Self::__reduce__`]'s state.
    #[staticmethod]
    fn _unpickle(
        py: Python<'_>,
        scene: &Bound<'_, Scene>,
        state: &[u8],
        start: &[u8],
    ) -> PyResult<Self> {
        let mut made = Self::from_checkpoint(py, scene, state)?;
        made.start = start.into();
        Ok(made)
    }

    /// A copy of the scene this simulation runs.
    #[getter]
    fn scene(&self) -> Scene {
        self.scene.clone()
    }

    /// One adaptive step (the solver's stable time step), with the GIL released. With
    /// `t_end` (s) the step is shortened so as not to pass it, and so that the time up
    /// to it is met in whole equal steps, as `advance_to` and `pour run` step;
    /// without, it is a full step (`t_end` = infinity): stepping with `step()` alone
    /// lands on no frame time. A `t_end` nearer than the solver's shortest step (DFSPH:
    /// 0.01 s per metre of spacing, 40 µs at 4 mm) moves the clock alone: a step that
    /// short would throw the liquid (so repeated calls each closer than that do not
    /// move the liquid). Raises `ValueError` if `t_end` is before the current time by
    /// more than that step, `SimulationError` if the run became unstable (and then
    /// again from every call that steps, reads out, writes, copies out or moves a
    /// solid, until `reset()`; the particle arrays, time and solids stay readable).
    #[pyo3(signature = (t_end = None))]
    fn step(&mut self, py: Python<'_>, t_end: Option<f64>) -> PyResult<()> {
        let t_end = t_end.unwrap_or(f64::INFINITY);
        if t_end.is_nan() {
            return Err(PyValueError::new_err("t_end is NaN"));
        }
        self.usable()?;
        // The engine takes no step then; a step back is a mistake worth saying (found
        // in review: the `paper` step integrated backwards). Nearer than the shortest
        // step it is a rounding (a float32 time) either way, and nothing is done.
        if t_end < self.sim.time_s() - self.sim.min_step_s() {
            return Err(PyValueError::new_err(format!(
                "t_end = {t_end} s is before the simulation's time {} s: it does not go back (reset() goes back to the start)",
                self.sim.time_s()
            )));
        }
        self.run(py, t_end, true)
    }

    /// Advances to time `t` (s) exactly, in as many steps as stability needs, with the
    /// GIL released (other Python threads run meanwhile; Ctrl-C stops it between two
    /// steps). Nothing happens if `t` is not after the current time. Raises
    /// `SimulationError` if the run became unstable, `ValueError` if `t` is not finite.
    fn advance_to(&mut self, py: Python<'_>, t: f64) -> PyResult<()> {
        if !t.is_finite() {
            return Err(PyValueError::new_err(format!(
                "t = {t}: expected a finite time"
            )));
        }
        self.run(py, t, false)
    }

    /// Simulated time (s).
    #[getter]
    fn time(&self) -> f64 {
        self.sim.time_s()
    }

    /// Steps taken.
    #[getter]
    fn steps(&self) -> u64 {
        self.sim.stats().steps
    }

    /// Number of particles present (streams add theirs as they pour).
    #[getter]
    fn particle_count(&self) -> usize {
        self.sim.particles().len()
    }

    /// Whether every source has delivered all its particles.
    #[getter]
    fn sources_done(&self) -> bool {
        self.sim.sources_done()
    }

    /// Positions (m), shape (n, 3) float32, in memory order (see `ids`). A new array
    /// (a copy) at each read: about 0.1 ms for 100 000 particles (README "Python").
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f32>> {
        vectors(py, &self.sim.particles().position)
    }

    /// Velocities (m/s), shape (n, 3) float32, in memory order (see `ids`); a copy.
    #[getter]
    fn velocities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f32>> {
        vectors(py, &self.sim.particles().velocity)
    }

    /// Densities (kg/m³), shape (n,) float32, in memory order (see `ids`); a copy.
    #[getter]
    fn densities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        PyArray1::from_slice(py, &self.sim.particles().density)
    }

    /// Pressures (Pa), shape (n,) float32, in memory order (see `ids`); a copy.
    #[getter]
    fn pressures<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        PyArray1::from_slice(py, &self.sim.particles().pressure)
    }

    /// Each row's particle number in order of creation, shape (n,) uint32: row i of
    /// `positions` etc. is particle `ids[i]`. The order changes as the engine
    /// reorders particles in memory; the numbers stay with their particles.
    #[getter]
    fn ids<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u32>> {
        let p = self.sim.particles();
        if p.id.len() == p.len() {
            PyArray1::from_slice(py, &p.id)
        } else {
            PyArray1::from_vec(py, (0..p.len() as u32).collect())
        }
    }

    /// Positions (m), shape (n, 3) float32, row k being particle k in order of creation
    /// (the rows of the frame files); a copy.
    fn positions_by_id<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f32>> {
        let p = self.sim.particles();
        let slots = p.slots_by_id();
        let picked: Vec<Vec3> = slots.iter().map(|&s| p.position[s as usize]).collect();
        vectors(py, &picked)
    }

    /// Every column of the frame files, rows in order of creation: a dict of numpy
    /// arrays `position` (n, 3), `velocity` (n, 3), `density` (n,), `pressure` (n,),
    /// `id` (n,); copies.
    fn particles_by_id<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let p = self.sim.particles();
        let slots = p.slots_by_id();
        let pick = |v: &[Vec3]| -> Vec<Vec3> { slots.iter().map(|&s| v[s as usize]).collect() };
        let d = PyDict::new(py);
        d.set_item("position", vectors(py, &pick(&p.position)))?;
        d.set_item("velocity", vectors(py, &pick(&p.velocity)))?;
        d.set_item("density", gather(py, &p.density, &slots))?;
        d.set_item("pressure", gather(py, &p.pressure, &slots))?;
        let ids: Vec<u32> = if p.id.len() == p.len() {
            slots.iter().map(|&s| p.id[s as usize]).collect()
        } else {
            (0..p.len() as u32).collect()
        };
        d.set_item("id", PyArray1::from_vec(py, ids))?;
        Ok(d)
    }

    /// The read-outs now, as `pour run` writes them to `readouts.csv`: a dict with
    /// `time_s`, `containers` (a list of dicts: `name`, `held_m3`, `held_ml`,
    /// `fill_height_m`, `held_particles`), `airborne_m3`, `airborne_particles`,
    /// `spilled_m3`, `spilled_ml`, `spilled_particles`, `total_m3`, `total_particles`.
    /// Held + airborne + spilled = total, in particles and in m³. One entry per
    /// container of the scene (every solid that holds liquid), in the scene's order,
    /// each measured in its own frame at its pose now.
    fn readouts<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.usable()?;
        let r = self.sim.readout();
        let d = PyDict::new(py);
        d.set_item("time_s", r.time_s)?;
        let containers = PyList::empty(py);
        for c in &r.containers {
            let cd = PyDict::new(py);
            cd.set_item("name", &c.name)?;
            cd.set_item("held_m3", c.held_m3)?;
            cd.set_item("held_ml", c.held_ml)?;
            cd.set_item("fill_height_m", c.fill_height_m)?;
            cd.set_item("held_particles", c.held_particles)?;
            containers.append(cd)?;
        }
        d.set_item("containers", containers)?;
        d.set_item("airborne_m3", r.airborne_m3)?;
        d.set_item("airborne_particles", r.airborne_particles)?;
        d.set_item("spilled_m3", r.spilled_m3)?;
        d.set_item("spilled_ml", r.spilled_ml)?;
        d.set_item("spilled_particles", r.spilled_particles)?;
        d.set_item("total_m3", r.total_m3)?;
        d.set_item("total_particles", r.total_particles)?;
        Ok(d)
    }

    /// How the scene's fills settled before time zero (their lattice is not at rest by
    /// itself): a dict with `steps`, `duration_s` (s of settling steps), and
    /// `first_speed_m_s` / `last_speed_m_s` (the fastest particle after the first and
    /// the last of them). All zero without a fill source.
    #[getter]
    fn settling<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.sim.settling();
        let d = PyDict::new(py);
        d.set_item("steps", s.steps)?;
        d.set_item("duration_s", s.duration_s)?;
        d.set_item("first_speed_m_s", s.first_speed_m_s)?;
        d.set_item("last_speed_m_s", s.last_speed_m_s)?;
        Ok(d)
    }

    /// The solids: a list of dicts with `name`, `container` (whether read-outs count
    /// it), `moves` (whether its motion is not static), `position` (m, its frame's
    /// origin), `quaternion` (x, y, z, w), `velocity` (m/s) and `angular_velocity`
    /// (rad/s, world), now.
    fn solids<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let list = PyList::empty(py);
        for (solid, state) in self.sim.solids().iter().zip(self.sim.solid_states()) {
            let d = PyDict::new(py);
            d.set_item("name", &solid.name)?;
            d.set_item("container", solid.container)?;
            d.set_item("moves", !solid.motion.is_static())?;
            d.set_item("position", state.pose.position_m.to_array())?;
            d.set_item("quaternion", state.pose.orientation.to_array())?;
            d.set_item("velocity", state.velocity.linear_m_s.to_array())?;
            d.set_item("angular_velocity", state.velocity.angular_rad_s.to_array())?;
            list.append(d)?;
        }
        Ok(list)
    }

    /// Moves solid `solid` (its name) from now on: its frame's origin at `position` (m)
    /// turned by `quaternion` (x, y, z, w; normalised here), moving from there with
    /// `velocity` (m/s) and turning about its origin with `angular_velocity` (rad/s,
    /// world), constant until the next call. The next steps move its walls with those
    /// velocities exactly (the liquid feels the walls' speed). A pose far from the
    /// current one is a jump: move in small steps, or set velocities. Raises
    /// `SceneError` for an unknown solid or non-finite values.
    #[pyo3(signature = (solid, position, quaternion, velocity = None, angular_velocity = None))]
    fn set_pose(
        &mut self,
        solid: &str,
        position: [f64; 3],
        quaternion: [f64; 4],
        velocity: Option<[f64; 3]>,
        angular_velocity: Option<[f64; 3]>,
    ) -> PyResult<()> {
        self.usable()?;
        let q = quaternion.map(|c| c as f32);
        let pose = pour_sph::solid::Pose {
            position_m: f32s(position),
            orientation: glam::Quat::from_array(q),
        };
        let v = pour_sph::solid::RigidVelocity {
            linear_m_s: f32s(velocity.unwrap_or([0.0; 3])),
            angular_rad_s: f32s(angular_velocity.unwrap_or([0.0; 3])),
        };
        self.sim
            .set_solid_motion(solid, pose, v)
            .map_err(engine_error)
    }

    /// Tilts solid `solid` from now on to `angle_deg` (degrees from its base pose,
    /// about its tilt axis), changing at `rate_deg_s` (degrees per second) until the
    /// next call. The base pose, pivot and axis are those of the solid's tilt motion in
    /// the scene (the base is its placement) or of the last tilt set; with `pivot` (m)
    /// and `axis` given, a new tilt starts about them from the pose the solid has now
    /// (pass `angle_deg=0` to start without a jump). Raises `SceneError` if the solid is
    /// unknown or has no tilt axis and none is given.
    #[pyo3(signature = (solid, angle_deg, rate_deg_s = 0.0, pivot = None, axis = None))]
    fn set_tilt(
        &mut self,
        solid: &str,
        angle_deg: f64,
        rate_deg_s: f64,
        pivot: Option<[f64; 3]>,
        axis: Option<[f64; 3]>,
    ) -> PyResult<()> {
        self.usable()?;
        let given = match (pivot, axis) {
            (Some(p), Some(a)) => Some((f32s(p), f32s(a))),
            (None, None) => None,
            _ => {
                return Err(PyValueError::new_err(
                    "give both `pivot` and `axis`, or neither",
                ));
            }
        };
        self.sim
            .set_solid_tilt(solid, angle_deg, rate_deg_s, given)
            .map_err(engine_error)
    }

    /// The tilt angle (degrees) and its rate (degrees per second) of solid `solid` now,
    /// or `None` if it does not tilt.
    fn tilt(&self, solid: &str) -> PyResult<Option<(f64, f64)>> {
        let k = self.sim.solid_index(solid).map_err(engine_error)?;
        Ok(self.sim.solids()[k]
            .motion
            .tilt_at(self.sim.time_s())
            .map(|(a, r)| (a.to_degrees(), r.to_degrees())))
    }

    /// Writes the current frame into `folder` with the names `pour run` uses:
    /// `particles/frame_NNNNN.EXT` (rows in order of creation, columns position,
    /// velocity, density, pressure, id), and with `surface=True` the reconstructed
    /// surface `surface/frame_NNNNN.EXT`, plus the vessel `solids/vessel.EXT` if not
    /// there yet. `index` is the frame number NNNNN (default: `round(time * fps)`);
    /// `formats` are names of `pour run --formats` (`vtu`, `ply`, `obj`, `bgeo`, each
    /// where it applies; `None`: `vtu` and `ply`, as `pour run`). The files are those
    /// of `pour run` at the same state, byte for byte; the run's other files
    /// (collections, manifest, `readouts.csv`, pictures) are not written. Returns the
    /// paths written. Raises `OSError` if a file cannot be written.
    #[pyo3(signature = (folder, index = None, formats = None, surface = true))]
    fn write_frame(
        &self,
        py: Python<'_>,
        folder: PathBuf,
        index: Option<i64>,
        formats: Option<Vec<String>>,
        surface: bool,
    ) -> PyResult<Vec<PathBuf>> {
        self.usable()?;
        let formats = formats.unwrap_or_else(|| vec!["vtu".into(), "ply".into()]);
        let (particle_formats, mesh_formats) = parse_formats(&formats)?;
        let time_s = self.sim.time_s();
        let index = match index {
            Some(k) => usize::try_from(k).map_err(|_| {
                PyValueError::new_err(format!(
                    "index = {k}: expected a frame number of at least 0"
                ))
            })?,
            None => (time_s * self.sim.scene().fps).round() as usize,
        };
        let name = format!("frame_{index:05}");
        py.detach(|| -> pour_sph::Result<Vec<PathBuf>> {
            let mut written = Vec::new();
            let mkdir =
                |dir: &Path| std::fs::create_dir_all(dir).map_err(|e| pour_sph::Error::io(dir, e));
            if !particle_formats.is_empty() {
                let frame = ParticleFrame::of(self.sim.particles());
                mkdir(&folder.join("particles"))?;
                for f in &particle_formats {
                    let path = folder
                        .join("particles")
                        .join(format!("{name}.{}", f.extension()));
                    frame.write(&path, time_s)?;
                    written.push(path);
                }
            }
            if surface && !mesh_formats.is_empty() {
                let mesh = self.surface()?;
                mkdir(&folder.join("surface"))?;
                mkdir(&folder.join("solids"))?;
                for f in &mesh_formats {
                    let path = folder
                        .join("surface")
                        .join(format!("{name}.{}", f.extension()));
                    write_mesh_at(&path, &mesh, Some(time_s))?;
                    written.push(path);
                }
                // Every solid at its pose now: a solid that does not move once
                // (`solids/NAME.EXT`), one that moves per frame
                // (`solids/NAME/frame_NNNNN.EXT`), as `pour run` does for ParaView.
                let sim = &self.sim;
                for (solid, state) in sim.solids().iter().zip(sim.solid_states()) {
                    let Some(mut posed) = solid.shape.render_mesh() else {
                        continue;
                    };
                    state.pose.place_mesh(&mut posed);
                    for f in &mesh_formats {
                        let path = if solid.motion.is_static() {
                            folder
                                .join("solids")
                                .join(format!("{}.{}", solid.name, f.extension()))
                        } else {
                            let dir = folder.join("solids").join(&solid.name);
                            mkdir(&dir)?;
                            dir.join(format!("{name}.{}", f.extension()))
                        };
                        if solid.motion.is_static() && path.exists() {
                            continue;
                        }
                        write_mesh_at(&path, &posed, None)?;
                        written.push(path);
                    }
                }
            }
            Ok(written)
        })
        .map_err(engine_error)
    }

    /// Renders the current liquid surface in the scene's vessel to a PNG at `path`, as
    /// `pour run` renders its frames (the scene's camera, framing the vessel and the
    /// sources; adaptive anti-aliasing), `width` × `height` pixels (default the scene's
    /// camera size, else 960 × 720). Takes seconds at full size; the GIL is released.
    /// Raises `OSError` if the file cannot be written, `ValueError` for a size outside
    /// 16 to 8192 pixels (the scene's camera's range).
    #[pyo3(signature = (path, width = None, height = None))]
    fn render_png(
        &self,
        py: Python<'_>,
        path: PathBuf,
        width: Option<i64>,
        height: Option<i64>,
    ) -> PyResult<()> {
        self.usable()?;
        // Refused rather than clamped (found in review: 9000 became 8192 and 0 became 2).
        let side = |name: &str, v: Option<i64>| -> PyResult<Option<u32>> {
            match v {
                Some(px) if !(16..=8192).contains(&px) => Err(PyValueError::new_err(format!(
                    "{name} = {px}: expected 16 to 8192 pixels"
                ))),
                Some(px) => Ok(Some(px as u32)),
                None => Ok(None),
            }
        };
        let (width, height) = (side("width", width)?, side("height", height)?);
        let scene = self.sim.scene();
        let mut camera = scene.camera;
        camera.width_px = Some(width.or(camera.width_px).unwrap_or(960).max(2));
        camera.height_px = Some(height.or(camera.height_px).unwrap_or(720).max(2));
        let settings = pour_render::RenderSettings {
            camera,
            frame_box_m: Some(scene.subject_bounds()),
            antialiasing: pour_render::Antialiasing::default(),
        };
        py.detach(|| -> PyResult<()> {
            let mesh = self.surface().map_err(engine_error)?;
            // Every container at its pose now, as glass.
            let sim = &self.sim;
            let solids: Vec<pour_render::SolidSurface> = sim
                .solids()
                .iter()
                .zip(sim.solid_states())
                .filter(|(s, _)| s.container)
                .filter_map(|(s, state)| {
                    let m = pour_render::solids::crease_normals(&s.shape.render_mesh()?, 30.0);
                    Some(pour_render::SolidSurface::container(
                        &s.shape,
                        &m,
                        &state.pose,
                    ))
                })
                .collect();
            let image = pour_render::render_surface_solids(
                &solids,
                scene.domain.bounds.min.z,
                &liquid_look(scene),
                Some(&mesh),
                &settings,
            );
            image.write_png(&path).map_err(render_error)
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "Simulation(scene={:?}, time={} s, steps={}, particles={})",
            self.sim.scene().name,
            self.sim.time_s(),
            self.sim.stats().steps,
            self.sim.particles().len()
        )
    }
}

/// `pour`: SPH simulation of liquid poured into vessels, from Python.
///
/// `Scene` loads and edits scenes, `Simulation` runs one and reads its particles as
/// numpy arrays, writes frame files and pictures, and gives the read-outs (volume held,
/// spilled, in the air). Errors are `PourError` (`SceneError`, `SimulationError`),
/// `OSError` and `ValueError`.
#[pymodule]
fn pour(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("PourError", py.get_type::<PourError>())?;
    m.add("SceneError", py.get_type::<SceneError>())?;
    m.add("SimulationError", py.get_type::<SimulationError>())?;
    m.add_class::<Scene>()?;
    m.add_class::<Simulation>()?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
