"""Pour a target volume of wine from a bottle into a glass, in a closed loop.

A controller drives the bottle from Python, reading the simulation between steps as a
robot reads its sensors:

1. carry: from standing beside the glass to its mouth over the glass, tipped 75°
   (a pose and constant velocities, `sim.set_pose`);
2. pour: tilt about the mouth (`sim.set_tilt`) at a rate that falls as the glass fills,
   watching the volume in the glass and in the air (`sim.readouts()`);
3. stop: when what has arrived, plus what is on its way and what the measured flow will
   still bring while the bottle turns back, reaches the target, tilt back upright fast.

It ends when the flow has stopped and prints the volumes. `--quick` uses coarser
particles (5 mm) for a test; the default (4 mm) is the `wine-pour` scene's resolution.

    python examples/pour_to_target.py [--target-ml 150] [--quick] [--json]
"""
import argparse
import json
import math
import sys
import time

import pour

SCENE = """
name = "pour-to-target"
duration_s = 20.0
[liquid]
preset = "wine"
colour = "red-wine"
[liquid.params]
particle_spacing_m = {spacing}
[[solid]]
name = "glass"
shape = "glass"
radius_m = 0.04
height_m = 0.1
wall_thickness_m = 0.003
[[solid]]
name = "bottle"
shape = "mesh"
file = "meshes/bottle.obj"
position_m = [-0.22, 0.0, 0.0]
[[source]]
kind = "fill"
solid = "bottle"
volume_ml = {fill_ml}
[domain]
half_width_m = 0.4
height_m = 0.6
"""

NECK_TOP_M = 0.30  # the bottle's mouth above its origin (meshes/bottle.obj)
MOUTH_OVER_GLASS = (-0.04, 0.0, 0.13)  # where the mouth pours from: over the near rim (m)


def rotation_y(deg):
    """The quaternion (x, y, z, w) of a turn of `deg` about +y."""
    h = math.radians(deg) / 2
    return [0.0, math.sin(h), 0.0, math.cos(h)]


def volumes(sim):
    r = sim.readouts()
    c = {k["name"]: k["held_ml"] for k in r["containers"]}
    return c["glass"], c["bottle"], r["airborne_m3"] * 1e6, r["spilled_ml"]


def pour_to_target(target_ml=150.0, quick=False, log=print):
    spacing = 0.005 if quick else 0.004
    fill_ml = 300.0 if quick else 400.0
    sim = pour.Simulation(pour.Scene.from_toml(SCENE.format(spacing=spacing, fill_ml=fill_ml)))
    started = time.perf_counter()
    poured_from = volumes(sim)[1]

    # 1. Carry: origin and tilt change at constant rates to the pouring pose in 0.8 s.
    tip, carry_s = 75.0, 0.8
    s, c = math.sin(math.radians(tip)), math.cos(math.radians(tip))
    mx, my, mz = MOUTH_OVER_GLASS
    end = [mx - NECK_TOP_M * s, my, mz - NECK_TOP_M * c]
    start = [-0.22, 0.0, 0.0]
    velocity = [(e - b) / carry_s for e, b in zip(end, start)]
    omega = [0.0, math.radians(tip) / carry_s, 0.0]
    sim.set_pose("bottle", start, [0, 0, 0, 1], velocity=velocity, angular_velocity=omega)
    sim.advance_to(carry_s)
    sim.set_pose("bottle", end, rotation_y(tip))  # hold there

    # 2. Pour: tilt about the mouth; slow down as the glass fills.
    dt = 0.02
    sim.set_tilt("bottle", 0.0, 40.0, pivot=list(MOUTH_OVER_GLASS), axis=[0.0, 1.0, 0.0])
    history = []
    while True:
        sim.advance_to(sim.time + dt)
        glass, bottle, air, spilled = volumes(sim)
        arriving = glass + air
        history.append((sim.time, arriving))
        # The flow over the last 0.1 s (mL/s), and what it brings while turning back.
        past = [a for t, a in history if t >= sim.time - 0.1 - 1e-9]
        flow = max(0.0, (past[-1] - past[0]) / max(0.1, 1e-9))
        tail = flow * 0.18
        angle, _ = sim.tilt("bottle")
        if arriving + tail >= target_ml or angle >= 60.0 or sim.time > 12.0:
            break
        # Faster while nothing flows, slower as the target nears (degrees/s).
        remaining = 1.0 - arriving / target_ml
        rate = 40.0 if flow < 5.0 else max(2.0, 25.0 * remaining)
        sim.set_tilt("bottle", angle, rate)

    # 3. Stop: back to the carry pose's tilt at 150°/s, then hold until nothing flows.
    angle, _ = sim.tilt("bottle")
    back_s = angle / 150.0
    sim.set_tilt("bottle", angle, -150.0)
    sim.advance_to(sim.time + back_s)
    sim.set_tilt("bottle", 0.0, 0.0)
    sim.set_pose("bottle", end, rotation_y(tip))
    t_stop = sim.time
    sim.set_pose(
        "bottle", end, rotation_y(tip), angular_velocity=[0.0, -math.radians(tip) / 0.6, 0.0]
    )
    sim.advance_to(sim.time + 0.6)
    pose = next(x for x in sim.solids() if x["name"] == "bottle")
    sim.set_pose("bottle", pose["position"], [0, 0, 0, 1])
    while True:
        before = volumes(sim)
        sim.advance_to(sim.time + 0.1)
        after = volumes(sim)
        if after[2] < 0.5 and abs(after[0] - before[0]) < 0.5:
            break
        if sim.time > t_stop + 3.0:
            break
    glass, bottle, air, spilled = volumes(sim)
    result = {
        "target_ml": target_ml,
        "arrived_ml": glass,
        "error_percent": 100.0 * (glass / target_ml - 1.0),
        "spilled_ml": spilled + air,
        "poured_from_ml": poured_from - bottle,
        "left_in_bottle_ml": bottle,
        "simulated_s": sim.time,
        "wall_s": time.perf_counter() - started,
        "particles": sim.particle_count,
        "spacing_m": spacing,
    }
    log(
        f"target {target_ml:.0f} mL: {glass:.1f} mL arrived ({result['error_percent']:+.1f} %), "
        f"{result['spilled_ml']:.1f} mL spilled, {bottle:.1f} mL left in the bottle; "
        f"{sim.time:.2f} s simulated in {result['wall_s']:.1f} s"
    )
    return result


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--target-ml", type=float, default=150.0)
    ap.add_argument("--quick", action="store_true", help="5 mm particles (a test)")
    ap.add_argument("--json", action="store_true", help="print the result as JSON last")
    args = ap.parse_args()
    log = (lambda s: print(s, file=sys.stderr)) if args.json else print
    result = pour_to_target(args.target_ml, args.quick, log)
    if args.json:
        print(json.dumps(result))


if __name__ == "__main__":
    main()
