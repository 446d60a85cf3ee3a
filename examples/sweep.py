#!/usr/bin/env python3
"""A parameter sweep of pours on a Dask cluster: one task per pour, one row per task.

Each task builds a `pour.Simulation` of a built-in scene with one combination of the
swept parameters, runs it to the end of its duration and returns the read-outs at the
end (volume held by the vessel, fill height, spilled, in the air) as one row. The rows
are collected into a table, printed and written as CSV.

    python examples/sweep.py                           # a local cluster, 2 workers
    python examples/sweep.py --scheduler tcp://HOST:8786   # an existing cluster
    python examples/sweep.py --scene glass --particles 1000,2000 \
        --presets paper,water --durations 1,2 --out sweep.csv

Every worker needs `pour` installed (`pip install ./crates/pour-py`) and dask's
`distributed`; this file's code goes to the workers with the tasks (imported as a
module, it is uploaded to them with `Client.upload_file`). The README's "Python"
section says how to start a scheduler and workers on several machines.

The pouring sweep (`--tilt-rates`, with `--fills` and `--viscosities`) is the dataset
kind: a cup filled with `fill_ml` of water of kinematic viscosity `viscosity_m2_s` is
lifted over another and tilted about its lip at `tilt_rate_deg_s` for 1.2 s, then held;
each row has what the target holds, what is left in the source and what was spilled.

    python examples/sweep.py --tilt-rates 60,90,120 --fills 150,250 \
        --viscosities 1e-6,1e-5 --durations 2.5
"""

from __future__ import annotations

import argparse
import csv
import itertools
import os
import sys
import time
from typing import Any, Dict, Iterable, List, Optional, Sequence

# The swept parameters: a built-in scene's (scene, particles, preset, duration_s), or a
# pour's (tilt_rate_deg_s, fill_ml, viscosity_m2_s, duration_s).
PARAMETERS = (
    "scene",
    "particles",
    "preset",
    "duration_s",
    "tilt_rate_deg_s",
    "fill_ml",
    "viscosity_m2_s",
)

# The columns of a row after the parameters.
RESULTS = (
    "time_s",
    "steps",
    "particle_count",
    "held_ml",
    "fill_height_m",
    "spilled_ml",
    "airborne_ml",
    "total_ml",
    "target_ml",
    "source_ml",
    "wall_s",
    "error",
)

# The pour of the pouring sweep: two built-in cups, the source filled.
CUPS = """
name = "sweep-pour"
duration_s = {duration}
[liquid]
preset = "water"
[liquid.params]
particle_spacing_m = 0.006
kinematic_viscosity_m2_s = {viscosity}
[[solid]]
name = "target"
shape = "mesh"
file = "meshes/cup.obj"
[[solid]]
name = "source"
shape = "mesh"
file = "meshes/cup.obj"
position_m = [-0.16, 0.0, 0.0]
[[source]]
kind = "fill"
solid = "source"
volume_ml = {fill}
[domain]
half_width_m = 0.3
height_m = 0.4
"""


def run_pour(pour: Any, params: Dict[str, Any]) -> Any:
    """The pour of a pouring-sweep row: lift over the target (0.8 s), tilt about the
    lip at the row's rate for 1.2 s, hold to the end."""
    duration = float(params.get("duration_s") or 2.5)
    sim = pour.Simulation(
        pour.Scene.from_toml(
            CUPS.format(
                duration=duration,
                viscosity=float(params["viscosity_m2_s"]),
                fill=float(params["fill_ml"]),
            )
        )
    )
    sim.set_pose("source", [-0.16, 0.0, 0.0], [0, 0, 0, 1], velocity=[0.12, 0.0, 0.2])
    sim.advance_to(0.8)
    sim.set_tilt(
        "source", 0.0, float(params["tilt_rate_deg_s"]), pivot=[-0.015, 0.0, 0.26], axis=[0, 1, 0]
    )
    sim.advance_to(min(duration, 2.0))
    angle, _ = sim.tilt("source")
    sim.set_tilt("source", angle, 0.0)
    sim.advance_to(duration)
    return sim


def pour_task(params: Dict[str, Any]) -> Dict[str, Any]:
    """Runs one pour with `params` (keys of `PARAMETERS`, plus optional
    `engine_threads`) and returns its row: the parameters and the read-outs at the end.
    A pour that fails (an invalid combination, an unstable run) gives a row whose
    `error` says why, so one bad pour does not stop the sweep."""
    threads = params.get("engine_threads")
    if threads:
        # The engine's thread pool starts at the first simulation in this process and
        # reads this once; later changes do nothing.
        os.environ.setdefault("RAYON_NUM_THREADS", str(threads))
    import pour

    row: Dict[str, Any] = {k: params.get(k) for k in PARAMETERS}
    row.update({k: None for k in RESULTS})
    started = time.perf_counter()
    try:
        if params.get("tilt_rate_deg_s") is not None:
            sim = run_pour(pour, params)
        else:
            scene = pour.Scene.built_in(params["scene"])
            if params.get("preset") is not None:
                scene.preset = params["preset"]
            if params.get("particles") is not None:
                scene.particles = int(params["particles"])
            if params.get("duration_s") is not None:
                scene.duration_s = float(params["duration_s"])
            sim = pour.Simulation(scene)
            sim.advance_to(scene.duration_s)
        r = sim.readouts()
        vessel = r["containers"][0]
        held = {c["name"]: c["held_ml"] for c in r["containers"]}
        row.update(
            time_s=r["time_s"],
            steps=sim.steps,
            particle_count=sim.particle_count,
            held_ml=vessel["held_ml"],
            fill_height_m=vessel["fill_height_m"],
            spilled_ml=r["spilled_ml"],
            airborne_ml=r["airborne_m3"] * 1e6,
            total_ml=r["total_m3"] * 1e6,
            target_ml=held.get("target"),
            source_ml=held.get("source"),
        )
    except pour.PourError as e:
        row["error"] = f"{type(e).__name__}: {e}"
    row["wall_s"] = round(time.perf_counter() - started, 3)
    return row


def grid(
    scenes: Sequence[str],
    particles: Sequence[int],
    presets: Sequence[str],
    durations: Sequence[float],
    engine_threads: Optional[int] = None,
) -> List[Dict[str, Any]]:
    """Every combination of the values, as task parameters."""
    return [
        {
            "scene": s,
            "particles": n,
            "preset": p,
            "duration_s": d,
            "tilt_rate_deg_s": None,
            "fill_ml": None,
            "viscosity_m2_s": None,
            "engine_threads": engine_threads,
        }
        for s, n, p, d in itertools.product(scenes, particles, presets, durations)
    ]


def grid_pours(
    tilt_rates: Sequence[float],
    fills: Sequence[float],
    viscosities: Sequence[float],
    durations: Sequence[float],
    engine_threads: Optional[int] = None,
) -> List[Dict[str, Any]]:
    """Every combination of tilt rate × fill volume × viscosity × duration, as pours."""
    return [
        {
            "scene": None,
            "particles": None,
            "preset": None,
            "tilt_rate_deg_s": r,
            "fill_ml": f,
            "viscosity_m2_s": v,
            "duration_s": d,
            "engine_threads": engine_threads,
        }
        for r, f, v, d in itertools.product(tilt_rates, fills, viscosities, durations)
    ]


def run_sweep(
    client: Any, tasks: Iterable[Dict[str, Any]], timeout: Optional[float] = None
) -> List[Dict[str, Any]]:
    """Runs one `pour_task` per task on the Dask `client`'s cluster and returns the
    rows in the order of the tasks. With `timeout` (s), raises `TimeoutError` if the
    tasks are not all done by then."""
    from distributed import wait

    if __name__ != "__main__":
        # Imported (a test, another script): the tasks refer to this module by name, so
        # the workers need it too. (Run as a script, the tasks carry their code.)
        client.upload_file(__file__)
    # pure=False: each task is a pour to run, not a value to cache by its arguments.
    futures = client.map(pour_task, list(tasks), pure=False)
    wait(futures, timeout=timeout)
    return client.gather(futures)


def write_csv(rows: Sequence[Dict[str, Any]], path: str) -> None:
    """Writes the rows as CSV with the columns of `PARAMETERS` and `RESULTS`."""
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(PARAMETERS + RESULTS))
        w.writeheader()
        w.writerows(rows)


def format_table(rows: Sequence[Dict[str, Any]]) -> str:
    """The rows as an aligned text table."""
    columns = [c for c in PARAMETERS + RESULTS if any(r.get(c) is not None for r in rows)]

    def cell(v: Any) -> str:
        return f"{v:.4g}" if isinstance(v, float) else str(v)

    cells = [[cell(r.get(c)) for c in columns] for r in rows]
    widths = [max([len(c)] + [len(row[i]) for row in cells]) for i, c in enumerate(columns)]
    lines = ["  ".join(c.rjust(w) for c, w in zip(columns, widths))]
    lines += ["  ".join(v.rjust(w) for v, w in zip(row, widths)) for row in cells]
    return "\n".join(lines)


def main(argv: Optional[Sequence[str]] = None) -> int:
    """The command line: parse, connect or start a cluster, sweep, print, write."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="address of a running Dask scheduler (tcp://HOST:8786); default: a local cluster",
    )
    ap.add_argument(
        "--workers", type=int, default=2, help="local cluster's worker processes (default 2)"
    )
    ap.add_argument(
        "--scene", default="cube", help="built-in scene(s), comma-separated (default cube)"
    )
    ap.add_argument(
        "--particles", default="300,600", help="total particle counts (default 300,600)"
    )
    ap.add_argument("--presets", default="paper,water", help="liquid presets (default paper,water)")
    ap.add_argument("--durations", default="0.5", help="simulated times in s (default 0.5)")
    ap.add_argument(
        "--engine-threads",
        type=int,
        default=None,
        help="threads of the engine in each task (default: cores / workers on a local "
        "cluster, the engine's default on a remote one)",
    )
    ap.add_argument(
        "--tilt-rates",
        default=None,
        help="a pouring sweep: tilt rates in degrees/s, comma-separated (with --fills, "
        "--viscosities, --durations)",
    )
    ap.add_argument("--fills", default="200", help="pouring sweep: fill volumes in mL")
    ap.add_argument(
        "--viscosities", default="1.004e-6", help="pouring sweep: kinematic viscosities m²/s"
    )
    ap.add_argument("--out", default="sweep.csv", help="CSV file to write (default sweep.csv)")
    args = ap.parse_args(argv)

    from distributed import Client, LocalCluster

    split = lambda s: [x.strip() for x in s.split(",") if x.strip()]  # noqa: E731
    cluster = None
    if args.scheduler:
        client = Client(args.scheduler)
        threads = args.engine_threads
    else:
        cluster = LocalCluster(
            n_workers=args.workers, threads_per_worker=1, dashboard_address=None
        )
        client = Client(cluster)
        threads = args.engine_threads or max(1, (os.cpu_count() or 1) // args.workers)
    try:
        if args.tilt_rates:
            tasks = grid_pours(
                [float(x) for x in split(args.tilt_rates)],
                [float(x) for x in split(args.fills)],
                [float(x) for x in split(args.viscosities)],
                [max(2.0, float(x)) for x in split(args.durations)],
                threads,
            )
        else:
            tasks = grid(
                split(args.scene),
                [int(x) for x in split(args.particles)],
                split(args.presets),
                [float(x) for x in split(args.durations)],
                threads,
            )
        started = time.perf_counter()
        rows = run_sweep(client, tasks)
        wall = time.perf_counter() - started
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    print(format_table(rows))
    write_csv(rows, args.out)
    failed = sum(1 for r in rows if r["error"])
    print(f"{len(rows)} pours in {wall:.1f} s ({failed} failed); table in {args.out}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
