"""What a review of the Python API found, each kept fixed: forked workers, slivers and
steps back, a failed run's state, scene files' meshes after an edit, a scene edited while
a simulation of it is made, poses beyond f32, and a particle count shared to nothing."""
import math
import multiprocessing as mp
import pathlib
import pickle
import shutil
import sys
import threading

import numpy as np
import pytest

import pour

ROOT = pathlib.Path(__file__).resolve().parents[3]


def small_cups():
    s = pour.Scene.built_in("cup-to-cup")
    s.particles = 300
    return s


def _steps_in_child(n):
    s = pour.Scene.built_in("cube")
    s.particles = n
    sim = pour.Simulation(s)
    sim.advance_to(0.02)
    return sim.steps


@pytest.mark.skipif(sys.platform != "linux", reason="fork is the default start method on Linux")
def test_a_forked_worker_is_told_what_to_do_instead_of_hanging():
    _steps_in_child(200)  # the parent starts the engine's thread pool
    ctx = mp.get_context("fork")
    with ctx.Pool(1) as pool:
        result = pool.map_async(_steps_in_child, [200])
        with pytest.raises(pour.PourError, match="spawn"):
            result.get(timeout=120)
    # The advice works.
    with mp.get_context("spawn").Pool(1) as pool:
        assert pool.map(_steps_in_child, [200])[0] > 0


def test_a_sliver_moves_the_clock_and_a_step_back_is_refused():
    sim = pour.Simulation(small_cups())
    sim.advance_to(0.1)
    steps, x = sim.steps, sim.positions
    sim.advance_to(np.float32(0.1))  # 1.5 ns later: it threw the water at 3 km/s
    sim.step(sim.time)  # no time at all: it made the state NaN
    assert sim.steps == steps
    np.testing.assert_array_equal(sim.positions, x)
    with pytest.raises(ValueError, match="does not go back"):
        sim.step(0.05)
    sim.step(np.float32(0.1) - 1e-7)  # a float32 rounding below now: nothing either
    assert sim.steps == steps
    sim.advance_to(0.2)
    assert float(np.abs(sim.velocities).max()) < 1.0


def test_after_a_failed_step_everything_but_reset_raises(scenes_dir):
    text = (scenes_dir / "glass.toml").read_text().replace(
        'colour = "red-wine"', 'colour = "red-wine"\n[liquid.params]\nviscosity_pa_s = 10000'
    )
    s = pour.Scene.from_toml(text, file="thick.toml")
    s.particles = 300
    sim = pour.Simulation(s)
    with pytest.raises(pour.SimulationError):
        sim.advance_to(5.0)
    for call in (
        lambda: sim.readouts(),
        lambda: sim.advance_to(1.0),
        lambda: sim.step(),
        lambda: sim.checkpoint(),
        lambda: pickle.dumps(sim),
    ):
        with pytest.raises(pour.SimulationError, match="earlier step failed"):
            call()
    sim.reset()
    r = sim.readouts()
    assert sim.time == 0.0 and r["spilled_particles"] == 0, r


def test_a_scene_file_keeps_its_meshes_after_an_edit_and_a_pickle(tmp_path, monkeypatch):
    (tmp_path / "m").mkdir()
    cup = tmp_path / "m" / "mycup.obj"
    shutil.copy(ROOT / "scenes" / "meshes" / "cup.obj", cup)
    text = (ROOT / "scenes" / "cup-to-cup.toml").read_text()
    (tmp_path / "scene.toml").write_text(text.replace("meshes/cup.obj", "m/mycup.obj"))
    monkeypatch.chdir(ROOT)  # another folder than the scene's
    sc = pour.Scene.from_file(tmp_path / "scene.toml")
    sc.particles = 300  # it looked for m/mycup.obj here
    again = pickle.loads(pickle.dumps(sc))
    assert again.particles == 300


def test_a_scene_may_be_edited_while_a_simulation_of_it_is_made():
    scene = small_cups()
    errors = []

    def make():
        try:
            pour.Simulation(scene)
        except Exception as e:  # noqa: BLE001 - any error is the failure
            errors.append(e)

    t = threading.Thread(target=make)
    t.start()
    for n in range(301, 341):
        scene.particles = n  # "Already borrowed" while the other thread made it
    t.join()
    assert not errors, errors


def test_poses_beyond_f32_are_refused_and_large_quaternions_normalised():
    sim = pour.Simulation(small_cups())
    p = sim.solids()[1]["position"]
    sim.set_pose("source", p, [3e19, 0, 0, 3e19])  # a 90° turn about x, of any length
    q = sim.solids()[1]["quaternion"]
    assert all(math.isfinite(c) for c in q)
    assert math.isclose(abs(q[0]), math.sqrt(0.5), rel_tol=1e-5)
    with pytest.raises(pour.SceneError, match="position"):
        sim.set_pose("source", [1e30, 0, 0], [0, 0, 0, 1])
    with pytest.raises(pour.SceneError, match="angle_deg"):
        sim.set_tilt("source", 1e300, pivot=p, axis=[0, 1, 0])
    with pytest.raises(pour.SceneError, match="pivot"):
        sim.set_tilt("source", 0.0, pivot=[1e30, 0, 0], axis=[0, 1, 0])
    sim.set_pose("source", p, [0, 0, 0, 1])
    sim.set_tilt("source", 0.0, pivot=p, axis=[0, 1e20, 0])  # an axis of any length
    sim.set_tilt("source", 30.0, pivot=p, axis=[0, 1e20, 0])
    turned = sim.solids()[1]["quaternion"]
    assert math.isclose(abs(turned[1]), math.sin(math.radians(15.0)), rel_tol=1e-4)


def test_a_particle_count_that_leaves_a_source_empty_is_refused_at_once():
    s = pour.Scene.from_toml(
        """
[vessel]
shape = "cube"
width_m = 0.5
[[source]]
kind = "block"
count = 100
center_m = [0.0, 0.0, 0.3]
[[source]]
kind = "block"
count = 100
center_m = [0.0, 0.0, 0.6]
"""
    )
    with pytest.raises(pour.SceneError, match="particles"):
        s.particles = 1
    assert s.particles == 200


def test_messages_name_the_argument_the_user_gave():
    s = pour.Scene.built_in("cube")
    with pytest.raises(ValueError, match="particles = -1"):
        s.particles = -1
    with pytest.raises(pour.SceneError, match="duration_s") as e:
        s.duration_s = 86400  # too many frames at 25 fps: it named fps
    assert "fps`" not in str(e.value), e.value
    with pytest.raises(pour.SceneError) as e:
        s.duration_s = 1e300
    assert len(str(e.value)) < 300 and "1e300" in str(e.value), e.value
    s.particles = 100
    sim = pour.Simulation(s)
    with pytest.raises(ValueError, match="width = 9000"):
        sim.render_png("never.png", width=9000)
    with pytest.raises(ValueError, match="index = -1"):
        sim.write_frame("never", index=-1)
