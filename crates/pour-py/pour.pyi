"""pour: SPH simulation of liquid poured into vessels, from Python.

`Scene` loads and edits scenes, `Simulation` runs one and reads its particles as numpy
arrays, writes frame files and pictures, and gives the read-outs (volume held, spilled,
in the air). Errors are `PourError` (`SceneError`, `SimulationError`), `OSError` and
`ValueError`.
"""

import os
import pathlib
from typing import Any, Dict, List, Optional, Sequence, Tuple, TypedDict, Union

import numpy as np
import numpy.typing as npt

__version__: str

_Path = Union[str, "os.PathLike[str]"]

class PourError(Exception):
    """Base class of the errors of `pour` (besides `OSError` for files and `ValueError`
    for bad arguments)."""

class SceneError(PourError):
    """A scene is wrong: the message names the file (or `<built-in NAME>`, `<python>`),
    the field and what is expected."""

class SimulationError(PourError):
    """The simulation became unstable (non-finite state, impossible speeds, liquid
    through the floor): the message says at which step and the likely cause."""

class ContainerReadout(TypedDict):
    """One container's read-out."""

    name: str
    held_m3: float
    held_ml: float
    fill_height_m: float
    held_particles: int

class Readout(TypedDict):
    """The read-outs of one moment; held + airborne + spilled = total."""

    time_s: float
    containers: List[ContainerReadout]
    airborne_m3: float
    airborne_particles: int
    spilled_m3: float
    spilled_ml: float
    spilled_particles: int
    total_m3: float
    total_particles: int

class Settling(TypedDict):
    """How the fills settled before time zero."""

    steps: int
    duration_s: float
    first_speed_m_s: float
    last_speed_m_s: float

class ParticleColumns(TypedDict):
    """The columns of the frame files, rows in order of creation."""

    position: npt.NDArray[np.float32]
    velocity: npt.NDArray[np.float32]
    density: npt.NDArray[np.float32]
    pressure: npt.NDArray[np.float32]
    id: npt.NDArray[np.uint32]

class Scene:
    """A checked scene: what to simulate, with every default filled in.

    Setting `particles`, `preset`, `duration_s` or `fps` applies the override of the
    same name of `pour run` and checks the scene again at once, raising `SceneError`
    (and keeping the earlier values) if the result is not valid. A `Simulation` takes a
    copy: editing a scene afterwards does not change a running simulation. A scene
    pickles as its source and edits, and is resolved again when unpickled.
    """

    @staticmethod
    def built_in(name: str) -> "Scene":
        """The built-in scene `name`; `SceneError` for an unknown name."""
    @staticmethod
    def built_in_names() -> List[str]:
        """The names of the built-in scenes."""
    @staticmethod
    def from_file(path: _Path) -> "Scene":
        """Reads and checks a scene file; `OSError` if unreadable, `SceneError` if invalid."""
    @staticmethod
    def from_toml(text: str, file: str = "<python>") -> "Scene":
        """Parses and checks scene TOML text; `file` names it in error messages."""
    @property
    def name(self) -> str:
        """The scene's short name."""
    @property
    def description(self) -> str:
        """One line on what the scene shows."""
    @property
    def particles(self) -> int:
        """Total particle count of all sources (settable, as `pour run --particles`)."""
    @particles.setter
    def particles(self, count: int) -> None: ...
    @property
    def preset(self) -> str:
        """The liquid preset: `paper`, `water`, `wine` or `water-wcsph` (settable)."""
    @preset.setter
    def preset(self, name: str) -> None: ...
    @property
    def duration_s(self) -> float:
        """Simulated time of a run (s) (settable, as `pour run --duration`)."""
    @duration_s.setter
    def duration_s(self, seconds: float) -> None: ...
    @property
    def fps(self) -> float:
        """Output frames per second of simulated time (settable, as `pour run --fps`)."""
    @fps.setter
    def fps(self, fps: float) -> None: ...
    @property
    def frame_count(self) -> int:
        """Frames after the initial one: frame k is at k / fps <= duration_s."""
    @property
    def particle_radius_m(self) -> float:
        """Radius of a liquid particle (m)."""
    def to_json(self) -> str:
        """The resolved scene as JSON (as `summary.json` records it; not a scene file)."""

class Simulation:
    """A running simulation of one scene.

    Particle arrays are copies in the engine's memory order (see `ids`). To reproduce
    `pour run` exactly, advance frame by frame:
    `for k in range(1, scene.frame_count + 1): sim.advance_to(k / scene.fps)`.
    Stepping releases the GIL; a call on the same simulation from another thread
    meanwhile raises `RuntimeError`.
    """

    def __init__(self, scene: Scene) -> None:
        """Sets up `scene` at time zero (densities computed, as frame 0 of `pour run`)."""
    def checkpoint(self) -> bytes:
        """The whole state as bytes (particles, time, warm starts, solids' poses and
        motions); `Simulation.from_checkpoint(scene, data)` goes on from it bit for bit."""
    @staticmethod
    def from_checkpoint(scene: Scene, data: bytes) -> "Simulation":
        """The simulation of `scene` in the state of `data` (no settling); `SceneError`
        if the data is damaged or of another scene."""
    def reset(self) -> None:
        """Back to the state it was made in (time zero, fills settled; or its
        checkpoint), without settling again."""
    def copy(self) -> "Simulation":
        """An independent copy in the state now (the walls' density maps shared);
        `copy.copy` and `copy.deepcopy` too."""
    def __copy__(self) -> "Simulation": ...
    def __deepcopy__(self, memo: Any) -> "Simulation": ...
    def __reduce__(self) -> Tuple[Any, Tuple[Any, ...]]:
        """Pickling: the scene, the state now and the start, as checkpoint bytes."""
    @property
    def scene(self) -> Scene:
        """A copy of the scene this simulation runs."""
    def step(self, t_end: Optional[float] = None) -> None:
        """One adaptive step, not past `t_end` (default: a full step, t_end = infinity).
        `ValueError` if `t_end` is before the current time by more than the shortest
        step; a `t_end` closer than the solver's shortest step (DFSPH: 0.01 s per metre
        of spacing) moves the clock alone, so repeated calls closer than that do not
        move the liquid. After a `SimulationError`, stepping, read-outs, checkpoints,
        pickling, frames and poses raise it again until `reset()`; the arrays, time and
        solids stay readable."""
    def advance_to(self, t: float) -> None:
        """Advances to time `t` (s) exactly, GIL released; `SimulationError` if unstable
        (and from then on, until `reset()`)."""
    @property
    def time(self) -> float:
        """Simulated time (s)."""
    @property
    def steps(self) -> int:
        """Steps taken."""
    @property
    def particle_count(self) -> int:
        """Number of particles present."""
    @property
    def sources_done(self) -> bool:
        """Whether every source has delivered all its particles."""
    @property
    def positions(self) -> npt.NDArray[np.float32]:
        """Positions (m), (n, 3) float32, memory order; a copy."""
    @property
    def velocities(self) -> npt.NDArray[np.float32]:
        """Velocities (m/s), (n, 3) float32, memory order; a copy."""
    @property
    def densities(self) -> npt.NDArray[np.float32]:
        """Densities (kg/m^3), (n,) float32, memory order; a copy."""
    @property
    def pressures(self) -> npt.NDArray[np.float32]:
        """Pressures (Pa), (n,) float32, memory order; a copy."""
    @property
    def ids(self) -> npt.NDArray[np.uint32]:
        """Each row's particle number in order of creation, (n,) uint32."""
    def positions_by_id(self) -> npt.NDArray[np.float32]:
        """Positions (m), (n, 3) float32, row k = particle k; a copy."""
    def particles_by_id(self) -> ParticleColumns:
        """Every column of the frame files, rows in order of creation; copies."""
    def readouts(self) -> Readout:
        """The read-outs now (held, airborne, spilled, total), as `readouts.csv` has them."""
    @property
    def settling(self) -> Settling:
        """How the fills settled before time zero (steps, duration_s, first_speed_m_s,
        last_speed_m_s; all zero without a fill source)."""
    def solids(self) -> List[Dict[str, Any]]:
        """The solids now: name, container, moves, position (m), quaternion (x, y, z, w),
        velocity (m/s), angular_velocity (rad/s)."""
    def set_pose(
        self,
        solid: str,
        position: Sequence[float],
        quaternion: Sequence[float],
        velocity: Optional[Sequence[float]] = None,
        angular_velocity: Optional[Sequence[float]] = None,
    ) -> None:
        """Moves `solid` from now on from this pose with these constant velocities (its
        walls move with them exactly; the liquid follows). Raises SceneError (also for
        coordinates or speeds beyond ±1e4, or a zero quaternion)."""
    def set_tilt(
        self,
        solid: str,
        angle_deg: float,
        rate_deg_s: float = 0.0,
        pivot: Optional[Sequence[float]] = None,
        axis: Optional[Sequence[float]] = None,
    ) -> None:
        """Tilts `solid` from now on: `angle_deg` from its placement about its tilt axis
        (the scene's, or `pivot` and `axis`), changing at `rate_deg_s` (both within
        ±1e6; the pivot within ±1e4 m). Raises SceneError."""
    def tilt(self, solid: str) -> Optional[Tuple[float, float]]:
        """The tilt angle (degrees) and rate (degrees/s) of `solid` now, or None."""
    def write_frame(
        self,
        folder: _Path,
        index: Optional[int] = None,
        formats: Optional[Sequence[str]] = None,
        surface: bool = True,
    ) -> List[pathlib.Path]:
        """Writes particles/, surface/ and solids/ files of the current frame as `pour run`
        names them (formats default: `vtu` and `ply`); returns the paths written."""
    def render_png(
        self, path: _Path, width: Optional[int] = None, height: Optional[int] = None
    ) -> None:
        """Renders the liquid surface in the vessel to a PNG, as `pour run` renders frames."""
