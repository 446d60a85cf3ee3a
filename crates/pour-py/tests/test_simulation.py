"""Stepping, particle arrays, read-outs, files, pictures, errors and the GIL."""
import math
import pathlib
import threading
import time

import numpy as np
import pytest

import pour


def small(name="cube", particles=300, preset=None):
    s = pour.Scene.built_in(name)
    if preset:
        s.preset = preset
    s.particles = particles
    return s


def test_steps_and_advance_to_land_on_the_time():
    sim = pour.Simulation(small())
    assert (sim.time, sim.steps, sim.particle_count) == (0.0, 0, 300)
    sim.step()
    assert sim.steps == 1 and sim.time > 0
    sim.step(t_end=0.01)
    assert sim.time <= 0.01
    sim.advance_to(0.1)
    assert sim.time == 0.1
    steps = sim.steps
    sim.advance_to(0.05)  # in the past: nothing happens
    assert (sim.time, sim.steps) == (0.1, steps)
    for bad in (math.inf, math.nan):
        with pytest.raises(ValueError):
            sim.advance_to(bad)


def test_particle_arrays_have_their_shapes_and_the_ids_their_rows():
    sim = pour.Simulation(small(particles=500, preset="water"))
    sim.advance_to(0.3)  # past a few reorderings (every 16 steps)
    n = sim.particle_count
    x, v, rho, p, ids = sim.positions, sim.velocities, sim.densities, sim.pressures, sim.ids
    assert x.shape == (n, 3) and v.shape == (n, 3) and rho.shape == (n,) and p.shape == (n,)
    assert x.dtype == v.dtype == rho.dtype == p.dtype == np.float32 and ids.dtype == np.uint32
    assert sorted(ids.tolist()) == list(range(n))
    assert not np.array_equal(ids, np.arange(n)), "expected the engine to have reordered"
    order = np.argsort(ids)
    np.testing.assert_array_equal(sim.positions_by_id(), x[order])
    cols = sim.particles_by_id()
    np.testing.assert_array_equal(cols["position"], x[order])
    np.testing.assert_array_equal(cols["velocity"], v[order])
    np.testing.assert_array_equal(cols["density"], rho[order])
    np.testing.assert_array_equal(cols["pressure"], p[order])
    np.testing.assert_array_equal(cols["id"], np.arange(n))
    # Copies: writing into one changes neither the engine nor the next read.
    x[:] = 0
    assert not np.array_equal(sim.positions, x)
    assert np.all(rho > 0)


def test_densities_are_computed_at_time_zero():
    sim = pour.Simulation(small())
    assert sim.time == 0 and np.all(sim.densities > 0) and np.ptp(sim.densities) > 0


@pytest.mark.parametrize("preset", ["paper", "water"])
def test_read_outs_add_up(preset):
    s = pour.Scene.built_in("glass")  # a stream: liquid in the air, in the glass, spilled
    s.preset = preset
    s.particles = 800
    sim = pour.Simulation(s)
    held_seen = airborne_seen = 0
    for t in (0.3, 0.8, 1.5):
        sim.advance_to(t)
        r = sim.readouts()
        (c,) = r["containers"]
        assert c["name"] == "vessel" and r["time_s"] == t
        held, airborne, spilled = c["held_particles"], r["airborne_particles"], r["spilled_particles"]
        assert held + airborne + spilled == r["total_particles"] == sim.particle_count
        volumes = c["held_m3"] + r["airborne_m3"] + r["spilled_m3"]
        assert math.isclose(volumes, r["total_m3"], rel_tol=1e-12)
        assert math.isclose(c["held_ml"], c["held_m3"] * 1e6)
        assert math.isclose(r["spilled_ml"], r["spilled_m3"] * 1e6)
        assert c["fill_height_m"] >= 0 and (c["fill_height_m"] > 0) == (held > 0)
        held_seen, airborne_seen = held_seen + held, airborne_seen + airborne
    # The pour was caught on its way and in the glass, not only in one place.
    assert held_seen > 0 and airborne_seen > 0


def test_an_unstable_run_raises_simulation_error_naming_the_parameter(scenes_dir):
    text = (scenes_dir / "glass.toml").read_text().replace(
        'colour = "red-wine"', 'colour = "red-wine"\n[liquid.params]\nviscosity_pa_s = 10000'
    )
    sim = pour.Simulation(pour.Scene.from_toml(text, file="thick.toml"))
    with pytest.raises(pour.SimulationError) as e:
        sim.advance_to(5.0)
    assert "simulation stopped at step" in str(e.value) and "viscosity_pa_s" in str(e.value), e.value
    assert isinstance(e.value, pour.PourError)


def test_write_frame_writes_the_files_of_pour_run(tmp_path):
    sim = pour.Simulation(small())
    sim.advance_to(0.08)  # frame 2 at 25 fps
    paths = sim.write_frame(tmp_path)
    assert all(isinstance(p, pathlib.Path) for p in paths)
    written = {str(p.relative_to(tmp_path)) for p in paths}
    assert written == {
        "particles/frame_00002.vtu", "particles/frame_00002.ply",
        "surface/frame_00002.vtu", "surface/frame_00002.ply",
        "solids/vessel.vtu", "solids/vessel.ply",
    }
    # The vessel is written once per folder; other formats and frame numbers on demand.
    again = sim.write_frame(tmp_path, index=7, formats=["bgeo", "obj"], surface=True)
    assert {str(p.relative_to(tmp_path)) for p in again} == {
        "particles/frame_00007.bgeo", "surface/frame_00007.obj", "solids/vessel.obj",
    }
    assert [str(p.relative_to(tmp_path)) for p in sim.write_frame(tmp_path, formats=["ply"], surface=False)] == [
        "particles/frame_00002.ply"
    ]
    with pytest.raises(ValueError, match="format `png`"):
        sim.write_frame(tmp_path, formats=["png"])


def test_write_frame_into_an_unwritable_place_is_an_os_error(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    with pytest.raises(OSError):
        pour.Simulation(small()).write_frame(blocker / "out")


def test_render_png_writes_a_picture(tmp_path):
    sim = pour.Simulation(small())
    sim.advance_to(0.2)
    path = tmp_path / "pic.png"
    sim.render_png(path, width=96, height=72)
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
    assert (width, height) == (96, 72)


def test_other_threads_run_while_advance_to_runs():
    """The GIL is released while stepping: a Python thread counts on meanwhile."""
    sim = pour.Simulation(small(particles=2000))
    ticks = []
    stop = threading.Event()

    def count():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    thread = threading.Thread(target=count)
    thread.start()
    try:
        time.sleep(0.05)
        start = time.perf_counter()
        sim.advance_to(1.0)
        end = time.perf_counter()
    finally:
        stop.set()
        thread.join()
    during = [t for t in ticks if start < t < end]
    assert end - start > 0.1, "the run was too short to tell"
    # Held GIL: no tick at all while the call runs (a thread switch needs the GIL).
    # Released: a tick about every millisecond (fewer on a busy machine).
    assert len(during) >= 20, (len(during), end - start)


def test_a_second_call_during_a_run_is_refused_not_a_crash():
    sim = pour.Simulation(small(particles=2000))
    errors = []

    def read():
        time.sleep(0.05)
        try:
            sim.positions
        except RuntimeError as e:
            errors.append(e)

    thread = threading.Thread(target=read)
    thread.start()
    sim.advance_to(1.0)
    thread.join()
    assert errors and "borrow" in str(errors[0]).lower(), errors


def test_a_signal_stops_a_long_advance_between_two_steps():
    """Ctrl-C (here SIGALRM raising KeyboardInterrupt) is seen while stepping."""
    import signal

    def interrupt(signum, frame):
        raise KeyboardInterrupt

    sim = pour.Simulation(small(particles=2000))
    old = signal.signal(signal.SIGALRM, interrupt)
    try:
        signal.setitimer(signal.ITIMER_REAL, 0.2)
        start = time.perf_counter()
        with pytest.raises(KeyboardInterrupt):
            sim.advance_to(60.0)
        took = time.perf_counter() - start
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    assert took < 5.0, took
    # The state is whole: stepping goes on from where it stopped.
    t = sim.time
    assert 0 < t < 60.0
    sim.advance_to(t + 0.01)
    assert sim.time == t + 0.01
