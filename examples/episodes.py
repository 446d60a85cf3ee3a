"""Episodes from one settled start, as a learning loop runs them: pour from cup to cup
at several tilt rates, going back to the start with `sim.reset()` between episodes.

The scene (two cups, 200 mL in the source) is made once; making it settles the water
in the source cup (about 200 steps, seconds). Each episode then starts from that state
in well under a millisecond, and runs the same policy with its own tilt rate:

1. lift the source cup beside the target, its lip 8 cm over the target's near rim
   (`sim.set_pose` with constant velocities);
2. tilt it about its lip at the episode's rate (`sim.set_tilt`) up to 100°, hold;
3. read what the target holds and what was spilled (`sim.readouts()`): the faster the
   tilt, the farther the stream shoots, and over 100°/s some of it lands beyond.

An episode run twice with the same rate gives the same volumes to the last bit: a reset
simulation is the same as a new one. `--quick` uses coarser particles (7 mm) for a test.

    python examples/episodes.py [--rates 30,60,120] [--quick] [--json]
"""
import argparse
import json
import time

import pour

SCENE = """
name = "episodes"
duration_s = 10.0
[liquid]
preset = "water"
[liquid.params]
particle_spacing_m = {spacing}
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

LIFT_S = 0.8  # the carry over the target (s)
# The carry ends with the source's lip (its outer edge) 8 cm over the target's near rim
# and the source wholly beside the target, so that the two cups never overlap.
LIFT_VELOCITY = [0.08625, 0.0, 0.1]  # m/s over LIFT_S
LIP = [-0.16 + 0.045 + 0.08625 * LIFT_S, 0.0, 0.1 + 0.1 * LIFT_S]  # the lip then (m)
MAX_TILT_DEG = 100.0
HOLD_S = 0.6  # after the tilt, for the stream to land


def held_ml(sim, name):
    return next(c["held_ml"] for c in sim.readouts()["containers"] if c["name"] == name)


def episode(sim, rate_deg_s):
    """One pour at `rate_deg_s` from the simulation's state now (its start)."""
    t0 = sim.time
    sim.set_pose("source", [-0.16, 0.0, 0.0], [0, 0, 0, 1], velocity=LIFT_VELOCITY)
    sim.advance_to(t0 + LIFT_S)
    here = next(s for s in sim.solids() if s["name"] == "source")
    sim.set_pose("source", here["position"], here["quaternion"])
    sim.set_tilt("source", 0.0, rate_deg_s, pivot=LIP, axis=[0.0, 1.0, 0.0])
    tilt_end = sim.time + MAX_TILT_DEG / rate_deg_s
    sim.advance_to(tilt_end)
    sim.set_tilt("source", MAX_TILT_DEG, 0.0)
    sim.advance_to(tilt_end + HOLD_S)
    r = sim.readouts()
    return {
        "rate_deg_s": rate_deg_s,
        "target_ml": held_ml(sim, "target"),
        "source_ml": held_ml(sim, "source"),
        "airborne_ml": r["airborne_m3"] * 1e6,
        "spilled_ml": r["spilled_ml"],
        "simulated_s": sim.time - t0,
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rates", default="30,60,120", help="tilt rates (deg/s), one episode each")
    parser.add_argument("--quick", action="store_true", help="7 mm particles (a test)")
    parser.add_argument("--json", action="store_true", help="print the results as JSON")
    args = parser.parse_args()
    rates = [float(r) for r in args.rates.split(",")]
    scene = pour.Scene.from_toml(SCENE.format(spacing=0.007 if args.quick else 0.005))
    t = time.perf_counter()
    sim = pour.Simulation(scene)
    made_s = time.perf_counter() - t
    rows = []
    for rate in rates:
        t = time.perf_counter()
        sim.reset()
        reset_s = time.perf_counter() - t
        t = time.perf_counter()
        row = episode(sim, rate)
        row.update(reset_ms=reset_s * 1e3, wall_s=time.perf_counter() - t)
        rows.append(row)
    result = {"particles": sim.particle_count, "made_s": made_s, "episodes": rows}
    if args.json:
        print(json.dumps(result))
        return
    print(f"{sim.particle_count} particles; the scene made (and settled) in {made_s:.2f} s")
    print("rate (deg/s)  target (mL)  source (mL)  in the air (mL)  spilled (mL)  reset (ms)  wall (s)")
    for r in rows:
        print(
            f"{r['rate_deg_s']:12.0f}  {r['target_ml']:11.1f}  {r['source_ml']:11.1f}"
            f"  {r['airborne_ml']:15.1f}  {r['spilled_ml']:12.1f}  {r['reset_ms']:10.2f}  {r['wall_s']:8.1f}"
        )


if __name__ == "__main__":
    main()
