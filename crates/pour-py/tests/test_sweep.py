"""examples/sweep.py on a local Dask cluster started here: one row per task."""
import importlib.util
import math

import pytest

from conftest import ROOT

distributed = pytest.importorskip("distributed")


def load_sweep():
    spec = importlib.util.spec_from_file_location("sweep", ROOT / "examples" / "sweep.py")
    module = importlib.util.module_from_spec(spec)
    import sys

    sys.modules["sweep"] = module
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None)
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


def test_the_sweep_returns_one_row_per_task(client, tmp_path):
    sweep = load_sweep()
    tasks = sweep.grid(["cube"], [200, 400], ["paper", "water"], [0.3], engine_threads=1)
    tasks.append({"scene": "cube", "particles": 0, "preset": "paper", "duration_s": 0.3})
    rows = sweep.run_sweep(client, tasks, timeout=300)
    assert len(rows) == len(tasks) == 5
    for task, row in zip(tasks[:4], rows[:4]):
        assert {k: row[k] for k in sweep.PARAMETERS} == {k: task[k] for k in sweep.PARAMETERS}
        assert row["error"] is None, row
        assert row["particle_count"] == task["particles"] and row["time_s"] == 0.3
        assert math.isclose(row["held_ml"] + row["spilled_ml"] + row["airborne_ml"], row["total_ml"])
    # A bad combination is a row that says why, not a failed sweep.
    assert rows[4]["error"].startswith("SceneError") and "particles" in rows[4]["error"]
    out = tmp_path / "sweep.csv"
    sweep.write_csv(rows, str(out))
    lines = out.read_text().splitlines()
    assert len(lines) == 1 + len(tasks) and lines[0].startswith("scene,particles,preset,duration_s")


def test_the_command_line_runs_a_local_cluster(tmp_path):
    import subprocess
    import sys

    out = tmp_path / "rows.csv"
    done = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "sweep.py"), "--particles", "200",
         "--presets", "paper,water", "--durations", "0.2", "--out", str(out)],
        capture_output=True, text=True, timeout=300,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    assert "2 pours in" in done.stdout and len(out.read_text().splitlines()) == 3


def test_a_pouring_sweep_returns_the_volumes_of_each_pour(client):
    sweep = load_sweep()
    tasks = sweep.grid_pours([60.0, 90.0], [150.0], [1.004e-6], [2.0], engine_threads=1)
    rows = sweep.run_sweep(client, tasks, timeout=600)
    assert len(rows) == 2
    for task, row in zip(tasks, rows):
        assert {k: row[k] for k in sweep.PARAMETERS} == {k: task[k] for k in sweep.PARAMETERS}
        assert row["error"] is None, row
        parts = row["target_ml"] + row["source_ml"] + row["spilled_ml"] + row["airborne_ml"]
        assert math.isclose(parts, row["total_ml"], rel_tol=1e-9), row
        assert row["source_ml"] < 150.0, row  # it poured
