#!/usr/bin/env python3
"""How fast `pour` steps from Python against `pour run`, and what a particle read costs.

    python examples/python_speed.py --pour target/release/pour [--threads N]

1. Stepping: the same scene run by `pour run` (wall: its `simulate` stage time from
   summary.json, the steps and the frame copies, files written on another thread; CPU:
   the process's, less that of a run of one frame) and from Python (`advance_to`
   frame by frame, as `pour run` steps, in a fresh Python process as `pour run` is
   one; wall and CPU time around that loop), best of `--repeat` runs each, alternating. With
   `--threads N` both use N worker threads (`pour --threads N`; RAYON_NUM_THREADS for
   the module, read at its first simulation).
2. Reads: `sim.positions` and the other arrays for `--read-particles` particles
   (median of 50 reads), beside a plain numpy copy of an array of the same size.

The README's "Python" section has the figures of this machine.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import pour


READ_SCENE = """
name = "reads"
duration_s = 0.1
[liquid]
preset = "water"
[vessel]
shape = "cube"
width_m = 2.0
height_m = 0.5
wall_thickness_m = 0.03
[[source]]
kind = "block"
center_m = [0.0, 0.0, 1.2]
count = {count}
"""


def children_cpu_s() -> float:
    """CPU time (user + system, s) of this process's finished children."""
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def cli_run(
    pour_bin: str, threads: list[str], scene: str, preset: str, duration: float, out: Path
) -> tuple[float, float]:
    """`pour run`'s simulate stage (s) for the scene, and the whole process's CPU time."""
    cpu = children_cpu_s()
    subprocess.run(
        [pour_bin, *threads, "run", scene, "--preset", preset, "--duration", str(duration),
         "--out", str(out), "--no-render", "--no-surface", "--formats", "ply", "--quiet"],
        check=True,
    )
    cpu = children_cpu_s() - cpu
    return json.loads((out / "summary.json").read_text())["stage_times_s"]["simulate"], cpu


def python_run(scene_name: str, preset: str, duration: float) -> tuple[float, float, int]:
    """Wall and CPU time (s) of the stepping and the steps of the same run from Python,
    frame by frame, in a fresh Python process (as `pour run` is a fresh process: the
    same footing on a busy machine's scheduler)."""
    out = subprocess.run(
        [sys.executable, __file__, "--child", scene_name, preset, str(duration)],
        check=True, capture_output=True, text=True,
    ).stdout
    r = json.loads(out)
    return r["wall_s"], r["cpu_s"], r["steps"]


def child(scene_name: str, preset: str, duration: float) -> None:
    """The Python side of one stepping measurement: prints wall and CPU time, steps."""
    scene = pour.Scene.built_in(scene_name)
    scene.preset = preset
    scene.duration_s = duration
    sim = pour.Simulation(scene)
    # As `pour run`'s simulate stage: the steps, not the set-up.
    started, cpu = time.perf_counter(), time.process_time()
    for k in range(1, scene.frame_count + 1):
        sim.advance_to(k / scene.fps)
    wall, cpu = time.perf_counter() - started, time.process_time() - cpu
    print(json.dumps({"wall_s": wall, "cpu_s": cpu, "steps": sim.steps}))


def median_ms(f, n: int = 50) -> float:
    times = []
    for _ in range(n):
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return 1e3 * statistics.median(times)


def main() -> None:
    if len(sys.argv) == 5 and sys.argv[1] == "--child":
        return child(sys.argv[2], sys.argv[3], float(sys.argv[4]))
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--pour", default="target/release/pour", help="the pour binary")
    ap.add_argument("--scene", default="glass")
    ap.add_argument("--presets", default="paper,water")
    ap.add_argument("--duration", type=float, default=2.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--read-particles", type=int, default=100_000)
    ap.add_argument(
        "--threads", type=int, default=None, help="worker threads of both (default: all cores)"
    )
    args = ap.parse_args()
    threads = []
    if args.threads:
        threads = ["--threads", str(args.threads)]
        os.environ["RAYON_NUM_THREADS"] = str(args.threads)

    n_threads = args.threads or os.cpu_count()
    print(f"pour {pour.__version__}, numpy {np.__version__}, threads {n_threads}")
    for preset in args.presets.split(","):
        cli_wall, cli_cpu, py_wall, py_cpu, steps = [], [], [], [], 0
        with tempfile.TemporaryDirectory() as tmp:
            for i in range(args.repeat):
                run = lambda d, name: cli_run(  # noqa: E731
                    args.pour, threads, args.scene, preset, d, Path(tmp) / f"{name}{i}"
                )
                wall, cpu = run(args.duration, "r")
                # The CPU time of the steps: that of the run less that of a run of one
                # frame (the set-up, frame 0 and the files of a frame).
                cli_wall.append(wall)
                cli_cpu.append(cpu - run(1.0 / 25.0, "one")[1])
                wall, cpu, steps = python_run(args.scene, preset, args.duration)
                py_wall.append(wall)
                py_cpu.append(cpu)
        cw, pw, cc, pc = min(cli_wall), min(py_wall), min(cli_cpu), min(py_cpu)
        print(
            f"stepping {args.scene} ({preset}, {args.duration} s, {steps} steps): wall "
            f"pour run {cw:.3f} s, Python {pw:.3f} s ({100 * (pw / cw - 1):+.1f} %); CPU "
            f"pour run {cc:.3f} s, Python {pc:.3f} s ({100 * (pc / cc - 1):+.1f} %)"
        )

    # A block of water above a wide open cube (a built-in's block of 100 000 would
    # touch its walls).
    scene = pour.Scene.from_toml(READ_SCENE.format(count=args.read_particles), file="<reads>")
    sim = pour.Simulation(scene)
    sim.advance_to(0.05)  # a few steps: particles reordered in memory
    n = sim.particle_count
    x = sim.positions
    print(f"reads of {n} particles (median of 50):")
    for name, f in [
        ("sim.positions", lambda: sim.positions),
        ("sim.velocities", lambda: sim.velocities),
        ("sim.densities", lambda: sim.densities),
        ("sim.ids", lambda: sim.ids),
        ("sim.positions_by_id()", sim.positions_by_id),
        ("sim.particles_by_id()", sim.particles_by_id),
        ("numpy copy of an (n, 3) float32 array", x.copy),
    ]:
        print(f"  {name}: {median_ms(f):.3f} ms")


if __name__ == "__main__":
    main()
