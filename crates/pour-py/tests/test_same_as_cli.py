"""Stepping from Python gives the particles of `pour run`, byte for byte."""
import json
import subprocess

import pytest

import pour


@pytest.mark.parametrize("preset", ["paper", "water"])
def test_frames_are_those_of_pour_run_byte_for_byte(tmp_path, pour_bin, preset):
    cli = tmp_path / "cli"
    subprocess.run(
        [str(pour_bin), "run", "cube", "--particles", "300", "--duration", "0.2",
         "--preset", preset, "--out", str(cli), "--no-render", "--quiet"],
        check=True,
    )
    scene = pour.Scene.built_in("cube")
    scene.particles = 300
    scene.duration_s = 0.2
    scene.preset = preset
    sim = pour.Simulation(scene)
    py = tmp_path / "py"
    # As `pour run`: frame 0 at t = 0, then frame by frame.
    names = [p.relative_to(py) for p in sim.write_frame(py)]
    for k in range(1, scene.frame_count + 1):
        sim.advance_to(k / scene.fps)
        names += [p.relative_to(py) for p in sim.write_frame(py)]
    assert scene.frame_count == 5 and len(names) == 6 * 4 + 2
    for name in names:
        assert (py / name).read_bytes() == (cli / name).read_bytes(), name
    # The same steps, and the same read-outs as the run's last row.
    summary = json.loads((cli / "summary.json").read_text())
    assert summary["run"]["steps"] == sim.steps
    last = (cli / "readouts.csv").read_text().splitlines()[-1].split(",")
    r = sim.readouts()
    assert float(last[0]) == r["time_s"] and int(last[1]) == r["containers"][0]["held_particles"]
