"""A run's VTU frames and PVD collections, opened with VTK as ParaView and PyVista do:
every array with its size, and the times in simulated seconds."""
import json

import numpy as np
import plyfile
import pyvista as pv
import vtk


def frame_times(run):
    summary = json.loads((run / "summary.json").read_text())
    fps = summary["scene"]["fps"]
    return summary, [k / fps for k in range(summary["frames"])]


def test_particle_collection_has_every_array_and_the_simulated_times(short_run):
    summary, times = frame_times(short_run)
    reader = pv.get_reader(str(short_run / "particles.pvd"))
    assert np.allclose(reader.time_values, times), reader.time_values
    n = summary["particle_count"]
    for k in (1, len(times) - 1):
        reader.set_active_time_value(times[k])
        data = reader.read()
        grid = data[0] if isinstance(data, pv.MultiBlock) else data
        assert grid.n_points == n and grid.n_cells == n
        assert grid.point_data["velocity"].shape == (n, 3)
        for name in ("density", "pressure", "id"):
            assert grid.point_data[name].shape == (n,), name
        assert sorted(grid.point_data["id"]) == list(range(n))
        # The same values as the PLY of the frame (both in id order).
        ply = plyfile.PlyData.read(str(short_run / f"particles/frame_{k:05}.ply"))["vertex"]
        assert np.array_equal(ply["id"], grid.point_data["id"])
        assert np.allclose(np.c_[ply["x"], ply["y"], ply["z"]], grid.points)
        assert np.allclose(np.c_[ply["vx"], ply["vy"], ply["vz"]], grid.point_data["velocity"])
        assert np.allclose(ply["density"], grid.point_data["density"])
        # Each file carries its own time too, for readers without the collection.
        raw = vtk.vtkXMLUnstructuredGridReader()
        raw.SetFileName(str(short_run / f"particles/frame_{k:05}.vtu"))
        raw.Update()
        t = raw.GetOutput().GetFieldData().GetArray("TimeValue").GetValue(0)
        assert abs(t - times[k]) < 1e-9
    series = json.loads((short_run / "particles.vtu.series").read_text())
    assert [f["time"] for f in series["files"]] == reader.time_values


def test_surface_and_solid_collections_open_as_triangle_meshes(short_run):
    _, times = frame_times(short_run)
    for name in ("surface", "solids"):
        reader = pv.get_reader(str(short_run / f"{name}.pvd"))
        assert np.allclose(reader.time_values, times), name
        reader.set_active_time_value(times[-1])
        data = reader.read()
        grid = data[0] if isinstance(data, pv.MultiBlock) else data
        assert grid.n_cells > 0, name
        assert set(np.unique(grid.celltypes)) == {vtk.VTK_TRIANGLE}, name
        assert grid.point_data["normals"].shape == (grid.n_points, 3), name
    vessel = pv.read(str(short_run / "solids/vessel.vtu")).extract_surface(algorithm="dataset_surface")
    assert vessel.n_open_edges == 0 and vessel.is_manifold
    surface_ply = plyfile.PlyData.read(str(short_run / f"surface/frame_{len(times) - 1:05}.ply"))
    assert grid.n_points > 0 and len(surface_ply["face"]) > 0
