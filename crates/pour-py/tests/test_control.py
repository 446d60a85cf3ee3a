"""Kinematic control from Python: a moved container carries its liquid, a tilted one
pours, read-outs of several containers add up, and a closed-loop controller reaches its
target (examples/pour_to_target.py)."""
import math
import pathlib
import subprocess
import sys

import numpy as np
import pytest

import pour

ROOT = pathlib.Path(__file__).resolve().parents[3]

CUPS = """
name = "cups"
duration_s = 10.0
[liquid]
preset = "water"
[liquid.params]
particle_spacing_m = 0.007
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
volume_ml = 200
[domain]
half_width_m = 0.3
height_m = 0.4
"""


def held(sim, name):
    return next(c for c in sim.readouts()["containers"] if c["name"] == name)


def test_a_cup_moved_from_python_carries_its_liquid():
    sim = pour.Simulation(pour.Scene.from_toml(CUPS))
    n = sim.particle_count
    assert held(sim, "source")["held_particles"] == n
    # The fill settled before time zero, and the clock starts after it.
    settled = sim.settling
    assert settled["steps"] >= 25 and settled["duration_s"] > 0.0, settled
    assert settled["last_speed_m_s"] < 0.05, settled
    assert sim.time == 0.0 and sim.steps == 0
    y0 = sim.positions[:, 1].mean()
    # Carry it 0.1 m along y in 1 s, 2 cm up, then stop.
    sim.set_pose("source", [-0.16, 0.0, 0.0], [0, 0, 0, 1], velocity=[0.0, 0.1, 0.02])
    sim.advance_to(1.0)
    pose = next(s for s in sim.solids() if s["name"] == "source")
    np.testing.assert_allclose(pose["position"], [-0.16, 0.1, 0.02], atol=1e-5)
    sim.set_pose("source", pose["position"], pose["quaternion"])
    sim.advance_to(1.5)
    assert held(sim, "source")["held_particles"] >= 0.98 * n
    assert abs(sim.positions[:, 1].mean() - y0 - 0.1) < 0.01
    r = sim.readouts()
    total = sum(c["held_particles"] for c in r["containers"])
    assert total + r["airborne_particles"] + r["spilled_particles"] == r["total_particles"]


def test_a_tilt_from_python_pours_and_the_read_outs_add_up():
    sim = pour.Simulation(pour.Scene.from_toml(CUPS))
    # Lift the cup over the target, then tilt it about its lip at 60°/s.
    sim.set_pose("source", [-0.16, 0.0, 0.0], [0, 0, 0, 1], velocity=[0.12, 0.0, 0.2])
    sim.advance_to(0.8)
    lip = [-0.06 + 0.045, 0.0, 0.16 + 0.1]
    sim.set_tilt("source", 0.0, 110.0, pivot=lip, axis=[0.0, 1.0, 0.0])
    sim.advance_to(1.7)
    angle, rate = sim.tilt("source")
    assert abs(angle - 99.0) < 1e-6 and rate == 110.0
    sim.set_tilt("source", angle, 0.0)
    sim.advance_to(2.4)
    r = sim.readouts()
    # It poured: the source lost most of its 200 mL, some reached the target (aimed
    # roughly: the rest is spilled, and counted).
    assert held(sim, "source")["held_ml"] < 100.0, r
    assert held(sim, "target")["held_ml"] > 5.0, r
    total = sum(c["held_m3"] for c in r["containers"])
    assert math.isclose(total + r["airborne_m3"] + r["spilled_m3"], r["total_m3"], rel_tol=1e-12)


def test_control_errors_are_scene_errors():
    sim = pour.Simulation(pour.Scene.from_toml(CUPS))
    with pytest.raises(pour.SceneError, match="no solid `lid`"):
        sim.set_pose("lid", [0, 0, 0], [0, 0, 0, 1])
    with pytest.raises(pour.SceneError, match="no tilt motion"):
        sim.set_tilt("source", 10.0)
    with pytest.raises(pour.SceneError):
        sim.set_pose("source", [math.nan, 0, 0], [0, 0, 0, 1])
    with pytest.raises(ValueError):
        sim.set_tilt("source", 10.0, pivot=[0, 0, 0])


def test_the_controller_example_reaches_its_target():
    out = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "pour_to_target.py"), "--quick", "--json"],
        capture_output=True,
        text=True,
        check=True,
    )
    import json

    result = json.loads(out.stdout.strip().splitlines()[-1])
    assert abs(result["arrived_ml"] - result["target_ml"]) <= 0.05 * result["target_ml"], result
    assert result["spilled_ml"] <= 0.02 * result["poured_from_ml"], result
