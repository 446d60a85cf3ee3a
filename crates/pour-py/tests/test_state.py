"""Saving and restoring a simulation's state from Python: `reset()` goes back to the
start without settling the fills again, `copy()` branches a run, and checkpoints go on
bit for bit, under a controller's motion too."""
import copy

import numpy as np
import pytest

import pour

from test_control import CUPS


def same_state(a, b):
    """Whether two simulations hold the same state, bit for bit."""
    return a.checkpoint() == b.checkpoint()


def test_reset_goes_back_to_the_start_as_a_new_simulation_would():
    scene = pour.Scene.from_toml(CUPS)
    fresh = pour.Simulation(scene)
    sim = pour.Simulation(scene)
    settled = sim.settling
    assert settled["steps"] >= 25
    # A controller moves the cup and the run goes on; then back to the start.
    sim.set_pose("source", [-0.16, 0.0, 0.0], [0, 0, 0, 1], velocity=[0.0, 0.1, 0.05])
    sim.advance_to(0.3)
    assert not same_state(sim, fresh)
    sim.reset()
    assert sim.time == 0.0 and sim.steps == 0
    assert sim.settling == settled
    assert same_state(sim, fresh)
    # The cup stands where the scene puts it again, at rest.
    source = next(s for s in sim.solids() if s["name"] == "source")
    np.testing.assert_allclose(source["position"], [-0.16, 0.0, 0.0], atol=1e-6)
    assert source["velocity"] == [0.0, 0.0, 0.0]
    # And runs as the new one does.
    for s in (sim, fresh):
        s.advance_to(0.2)
    np.testing.assert_array_equal(sim.positions, fresh.positions)


def test_a_copy_branches_the_run_and_each_branch_goes_on_alone():
    sim = pour.Simulation(pour.Scene.from_toml(CUPS))
    sim.advance_to(0.1)
    branch = sim.copy()
    assert same_state(branch, sim)
    assert same_state(copy.copy(sim), sim) and same_state(copy.deepcopy(sim), sim)
    # Under the same controller both go on alike; a change to one leaves the other be.
    for s in (sim, branch):
        s.set_tilt("source", 0.0, 30.0, pivot=[-0.115, 0.0, 0.1], axis=[0.0, 1.0, 0.0])
        s.advance_to(0.25)
    assert same_state(branch, sim)
    branch.set_tilt("source", branch.tilt("source")[0], -30.0)
    branch.advance_to(0.3)
    sim.advance_to(0.3)
    assert not same_state(branch, sim)
    assert sim.tilt("source")[1] == pytest.approx(30.0)
    assert branch.tilt("source")[1] == pytest.approx(-30.0)
    # Both reset to the same start.
    sim.reset()
    branch.reset()
    assert same_state(branch, sim) and sim.time == 0.0


def test_a_checkpoint_restores_in_a_new_simulation_and_refuses_other_data():
    scene = pour.Scene.from_toml(CUPS)
    sim = pour.Simulation(scene)
    sim.set_pose("source", [-0.16, 0.0, 0.0], [0, 0, 0, 1], velocity=[0.05, 0.0, 0.1])
    sim.advance_to(0.15)
    data = sim.checkpoint()
    assert isinstance(data, bytes)
    restored = pour.Simulation.from_checkpoint(scene, data)
    assert restored.time == sim.time and same_state(restored, sim)
    # The controller's motion goes on in the restored run.
    for s in (sim, restored):
        s.advance_to(0.3)
    assert same_state(restored, sim)
    # Its reset goes back to the checkpoint it came from.
    restored.reset()
    assert restored.time == pytest.approx(0.15) and restored.checkpoint() == data
    with pytest.raises(pour.SceneError, match="checkpoint"):
        pour.Simulation.from_checkpoint(scene, data[: len(data) // 2])
    other = pour.Scene.from_toml(CUPS)
    other.duration_s = 3.0
    with pytest.raises(pour.SceneError, match="another scene"):
        pour.Simulation.from_checkpoint(other, data)


def test_the_episodes_example_repeats_an_episode_to_the_bit():
    """examples/episodes.py: episodes from one settled start with reset(); the same
    tilt rate twice gives the same volumes exactly, and each episode's volumes add up to
    the 200 mL poured."""
    import json
    import pathlib
    import subprocess
    import sys

    root = pathlib.Path(__file__).resolve().parents[3]
    out = subprocess.run(
        [sys.executable, str(root / "examples" / "episodes.py"), "--quick", "--json", "--rates", "120,30,120"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    result = json.loads(out)
    runs = result["episodes"]
    assert [r["rate_deg_s"] for r in runs] == [120.0, 30.0, 120.0]
    keys = ["target_ml", "source_ml", "airborne_ml", "spilled_ml", "simulated_s"]
    assert [runs[0][k] for k in keys] == [runs[2][k] for k in keys]
    for r in runs:
        total = r["target_ml"] + r["source_ml"] + r["airborne_ml"] + r["spilled_ml"]
        assert total == pytest.approx(200.0, abs=2.0), r
        assert r["target_ml"] > 150.0, r


def test_scenes_and_simulations_pickle_and_go_on_bit_for_bit():
    import pickle

    scene = pour.Scene.built_in("cube")
    scene.particles = 300
    scene.preset = "water"
    back = pickle.loads(pickle.dumps(scene))
    assert back.to_json() == scene.to_json() and back.particles == 300
    toml = pickle.loads(pickle.dumps(pour.Scene.from_toml(CUPS)))
    assert toml.to_json() == pour.Scene.from_toml(CUPS).to_json()

    sim = pour.Simulation(pour.Scene.from_toml(CUPS))
    sim.set_pose("source", [-0.16, 0.0, 0.0], [0, 0, 0, 1], velocity=[0.0, 0.05, 0.05])
    sim.advance_to(0.1)
    other = pickle.loads(pickle.dumps(sim))
    assert same_state(other, sim)
    for s in (sim, other):
        s.advance_to(0.2)
    assert same_state(other, sim)
    # The start comes along: both reset to time zero, the fills settled.
    for s in (sim, other):
        s.reset()
    assert same_state(other, sim) and other.time == 0.0
