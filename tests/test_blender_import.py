"""tools/blender/pour_import.py in a real Blender (the `bpy` module from PyPI), headless:
a short run imported as an animated scene, checked, and one small frame rendered."""
import json
import pathlib
import zlib
import subprocess
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parent.parent
CHECK = r'''
import json, sys
sys.path.insert(0, sys.argv[1])
import bpy, numpy as np
import pour_import
run, png = sys.argv[2], sys.argv[3]
made = pour_import.import_run(run, clear=True)
scene = bpy.context.scene
out = {"made": made, "objects": sorted(o.name for o in bpy.data.objects),
       "frame_range": [scene.frame_start, scene.frame_end],
       "fps": scene.render.fps / scene.render.fps_base, "visible": {}, "bounds": {}}
for k in (1, scene.frame_end):
    scene.frame_set(k)
    shown = [o.name for o in bpy.data.objects if o.name.startswith("liquid_") and not o.hide_render]
    out["visible"][k] = shown
    obj = bpy.data.objects[shown[0]]
    co = np.array([(obj.matrix_world @ v.co)[:] for v in obj.data.vertices])
    out["bounds"][k] = [co.min(axis=0).tolist(), co.max(axis=0).tolist()]
mat = bpy.data.objects["liquid_00001"].active_material
out["liquid_colour"] = list(mat.node_tree.nodes["Principled BSDF"].inputs["Base Color"].default_value)[:3]
out["camera"] = list(bpy.data.objects["pour camera"].location)
out["vessel_animated"] = bpy.data.objects["vessel"].animation_data is not None
pour_import.render_frame(png, 2, size=(64, 48), samples=2)
print("RESULT " + json.dumps(out))
'''


def ply_bounds(path):
    from plyfile import PlyData
    v = PlyData.read(str(path))["vertex"]
    xyz = np.c_[v["x"], v["y"], v["z"]]
    return xyz.min(axis=0), xyz.max(axis=0)


def test_a_run_imports_as_an_animated_scene_and_renders(short_run, tmp_path):
    png = tmp_path / "frame.png"
    proc = subprocess.run(
        [sys.executable, "-c", CHECK, str(ROOT / "tools" / "blender"), str(short_run), str(png)],
        capture_output=True, text=True, timeout=600,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    line = next(l for l in proc.stdout.splitlines() if l.startswith("RESULT "))
    got = json.loads(line[len("RESULT "):])
    summary = json.loads((short_run / "summary.json").read_text())
    frames = summary["frames"]
    liquid = [f"liquid_{k:05}" for k in range(frames)]
    assert set(liquid + ["vessel", "pour camera", "pour sun"]) <= set(got["objects"])
    assert got["frame_range"] == [0, frames - 1]
    assert abs(got["fps"] - summary["scene"]["fps"]) < 1e-6
    for k, (lo, hi) in got["bounds"].items():
        k = int(k)
        assert got["visible"][str(k)] == [f"liquid_{k:05}"], got["visible"]
        want_lo, want_hi = ply_bounds(short_run / f"surface/frame_{k:05}.ply")
        assert np.allclose(lo, want_lo, atol=1e-5) and np.allclose(hi, want_hi, atol=1e-5), (k, lo, want_lo)
    # z up is kept: the liquid lies above the floor and within the vessel's height.
    assert got["bounds"][str(frames - 1)][0][2] > 0.0
    assert np.allclose(got["liquid_colour"], summary["scene"]["liquid"]["colour_rgb"], atol=1e-6)
    assert np.allclose(got["camera"], summary["camera"]["position_m"], atol=1e-5)
    assert got["vessel_animated"], "the vessel's poses were not keyed"
    # The PNG exists, has the size asked for and is not one flat colour.
    data = png.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    w, h = int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
    assert (w, h) == (64, 48)
    idat, at = b"", 8
    while at < len(data):
        n = int.from_bytes(data[at:at + 4], "big")
        if data[at + 4:at + 8] == b"IDAT":
            idat += data[at + 8:at + 8 + n]
        at += 12 + n
    pixels = zlib.decompress(idat)
    assert len(set(pixels)) > 16, "the render is one flat colour"
