"""Checks that a `pour run` output folder opens as it is in Python's common readers.

Usage: python3 tests/check_outputs.py OUT_DIR
Reads the particle frames with plyfile and meshio, the surface meshes (and the vessel's
wall) with trimesh and meshio, and checks counts against summary.json and that the last
mesh and the wall are watertight. VTU/PVD are checked by test_paraview.py, Blender by
test_blender_import.py.
"""
import json
import pathlib
import sys

import meshio
import numpy as np
import plyfile
import trimesh

out = pathlib.Path(sys.argv[1])
summary = json.loads((out / "summary.json").read_text())
frames = sorted((out / "particles").glob("frame_*.ply"))
assert len(frames) == summary["frames"], (len(frames), summary["frames"])

last = frames[-1]
ply = plyfile.PlyData.read(str(last))
v = ply["vertex"]
names = [p.name for p in v.properties]
assert names == ["x", "y", "z", "vx", "vy", "vz", "density", "pressure", "id"], names
assert sorted(v["id"]) == list(range(len(v)))
assert len(v) == summary["particle_count"]
points = meshio.read(str(last)).points
assert points.shape == (summary["particle_count"], 3)
assert np.isfinite(points).all()

meshes = sorted((out / "surface").glob("frame_*.ply"))
assert len(meshes) == summary["frames"]
last_meshes = [meshes[-1]] + [p for p in [meshes[-1].with_suffix(".obj")] if p.exists()]
# Every frame's surface is closed (the README's promise), not only the last one's.
for path in meshes:
    mesh = trimesh.load(str(path), force="mesh", process=False)
    if len(mesh.faces) == 0:
        continue
    assert mesh.is_watertight, f"{path} is not watertight"
    assert mesh.is_winding_consistent, f"{path} has inconsistent winding"
    assert (mesh.area_faces > 0).all(), f"{path} has zero-area triangles"
surface_faces = None
for path in last_meshes + [out / "solids" / "vessel.ply"]:
    mesh = trimesh.load(str(path), force="mesh", process=False)
    assert len(mesh.faces) > 0, path
    # Welded meshes: trimesh's own merge must not change the vertex count.
    merged = mesh.copy()
    merged.merge_vertices()
    assert len(merged.vertices) == len(mesh.vertices), path
    assert mesh.is_watertight, f"{path} is not watertight"
    assert mesh.is_winding_consistent, f"{path} has inconsistent winding"
    assert mesh.volume > 0, f"{path} is inside out"
    m = meshio.read(str(path))
    assert m.cells_dict["triangle"].shape == (len(mesh.faces), 3)
    if surface_faces is None:
        surface_faces, surface_volume = len(mesh.faces), mesh.volume
print(f"python readers: ok ({len(frames)} frames, last surface {surface_faces} triangles, "
      f"volume {surface_volume:.4f} m^3; vessel wall closed)")
