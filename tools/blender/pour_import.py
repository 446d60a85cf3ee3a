"""Import a `pour run` output folder into Blender as an animated scene.

What it builds:
- the liquid's surface, one mesh object per frame (`liquid_00000`, ...) in the
  collection `pour liquid`, each visible (viewport and render) on its own frame only;
- every solid of `solids/poses.json` (today: `vessel`) with its pose keyframed per frame;
- a glass material for the solids and a liquid material coloured as the run's liquid
  (`summary.json`: `scene.liquid.colour_rgb`, linear RGB);
- the run's camera (`summary.json`: `camera`), its frame rate and image size, a sun and
  a grey world, so that a render shows the pour as `pour run` framed it.

pour writes metres with z up, as Blender uses: nothing is rotated. Files are read
directly (binary PLY, or OBJ as pour writes them), not through Blender's importers,
whose axis defaults differ by format and version.

Use it
- as an add-on: Edit > Preferences > Add-ons > Install... this file, then
  File > Import > pour run folder;
- from the command line (Blender 3.6 to 4.5):
      blender --background --python tools/blender/pour_import.py -- RUN_DIR \
          [--save scene.blend] [--render out.png --frame N --size W H --samples S]
- with Blender as a Python module (`pip install bpy`):
      python tools/blender/pour_import.py RUN_DIR [same options]
"""

import argparse
import json
import math
import pathlib
import sys

import bpy
import numpy as np
from mathutils import Quaternion, Vector

bl_info = {
    "name": "pour run importer",
    "author": "pour",
    "version": (0, 1, 0),
    "blender": (3, 6, 0),
    "location": "File > Import > pour run folder",
    "description": "Imports a pour simulation run: animated liquid surface, moving solids, camera",
    "category": "Import-Export",
}

LIQUID_COLLECTION = "pour liquid"


class PourImportError(Exception):
    """A run folder that cannot be imported: which file, and what is wrong."""


# ---------------------------------------------------------------- reading pour's files


def read_ply_mesh(path):
    """Vertices (n, 3) float32 and triangles (m, 3) int32 of a binary PLY mesh as pour
    writes it: vertex x y z [nx ny nz] float, face `list uchar int vertex_indices`."""
    data = pathlib.Path(path).read_bytes()
    end = data.find(b"end_header\n")
    if not data.startswith(b"ply") or end < 0:
        raise PourImportError(f"{path}: not a PLY file")
    header = data[:end].decode("ascii", "replace").splitlines()
    if "format binary_little_endian 1.0" not in header:
        raise PourImportError(f"{path}: expected binary little-endian PLY")
    counts, props, current = {}, {}, None
    for line in header:
        words = line.split()
        if words[:1] == ["element"]:
            current = words[1]
            counts[current] = int(words[2])
            props[current] = []
        elif words[:1] == ["property"] and current is not None:
            props[current].append(words[1:])
    n, m = counts.get("vertex", 0), counts.get("face", 0)
    vertex_props = props.get("vertex", [])
    if any(p[0] != "float" for p in vertex_props):
        raise PourImportError(f"{path}: vertex properties must all be float")
    names = [p[-1] for p in vertex_props]
    body = memoryview(data)[end + len(b"end_header\n"):]
    stride = 4 * len(names)
    if len(body) < n * stride + m * 13:
        raise PourImportError(f"{path}: truncated ({len(body)} bytes of data)")
    verts = np.frombuffer(body[: n * stride], dtype="<f4").reshape(n, len(names))
    xyz = verts[:, [names.index("x"), names.index("y"), names.index("z")]].copy()
    faces = np.frombuffer(body[n * stride: n * stride + m * 13], dtype=np.uint8).reshape(m, 13)
    if m and not (faces[:, 0] == 3).all():
        raise PourImportError(f"{path}: only triangles are supported")
    tris = np.ascontiguousarray(faces[:, 1:]).view("<i4").reshape(m, 3).copy()
    return xyz, tris


def read_obj_mesh(path):
    """Vertices and triangles of an OBJ as pour writes it (z up, `f a//a b//b c//c`)."""
    verts, tris = [], []
    for line in pathlib.Path(path).read_text().splitlines():
        if line.startswith("v "):
            verts.append([float(x) for x in line.split()[1:4]])
        elif line.startswith("f "):
            tris.append([int(w.split("/")[0]) - 1 for w in line.split()[1:4]])
    return (np.asarray(verts, dtype=np.float32).reshape(-1, 3),
            np.asarray(tris, dtype=np.int32).reshape(-1, 3))


def read_mesh(path):
    path = pathlib.Path(path)
    if path.suffix.lower() == ".ply":
        return read_ply_mesh(path)
    if path.suffix.lower() == ".obj":
        return read_obj_mesh(path)
    raise PourImportError(f"{path}: only .ply and .obj meshes are read")


def mesh_file(folder, stem):
    """`folder/stem.ply`, else `folder/stem.obj`, else None."""
    for ext in ("ply", "obj"):
        p = pathlib.Path(folder) / f"{stem}.{ext}"
        if p.is_file():
            return p
    return None


# ---------------------------------------------------------------- building the scene


def make_mesh_object(name, verts, tris, collection):
    mesh = bpy.data.meshes.new(name)
    mesh.vertices.add(len(verts))
    mesh.vertices.foreach_set("co", np.asarray(verts, dtype=np.float32).ravel())
    n = len(tris)
    mesh.loops.add(3 * n)
    mesh.loops.foreach_set("vertex_index", np.asarray(tris, dtype=np.int32).ravel())
    mesh.polygons.add(n)
    mesh.polygons.foreach_set("loop_start", np.arange(0, 3 * n, 3, dtype=np.int32))
    if hasattr(mesh.polygons, "foreach_set") and n:
        try:
            mesh.polygons.foreach_set("loop_total", np.full(n, 3, dtype=np.int32))
        except (AttributeError, TypeError, RuntimeError):
            pass  # Blender 4.x derives loop_total from loop_start
    mesh.update(calc_edges=True)
    mesh.validate(clean_customdata=False)
    obj = bpy.data.objects.new(name, mesh)
    collection.objects.link(obj)
    return obj


def set_input(node, names, value):
    """Sets the first of `names` that the node has (input names differ by version)."""
    for name in names:
        if name in node.inputs:
            node.inputs[name].default_value = value
            return


def principled_material(name, colour, transmission, ior, roughness):
    mat = bpy.data.materials.get(name) or bpy.data.materials.new(name)
    mat.use_nodes = True
    bsdf = next(n for n in mat.node_tree.nodes if n.type == "BSDF_PRINCIPLED")
    set_input(bsdf, ["Base Color"], (*colour, 1.0))
    set_input(bsdf, ["Transmission Weight", "Transmission"], transmission)
    set_input(bsdf, ["IOR"], ior)
    set_input(bsdf, ["Roughness"], roughness)
    mat.diffuse_color = (*colour, 1.0)
    return mat


def key_visible(obj, frame, first, last):
    """Visible on `frame` only (constant interpolation between keys)."""
    for f, hidden in ((frame - 1, True), (frame, False), (frame + 1, True)):
        if f < first - 1 or f > last + 1:
            continue
        obj.hide_render = hidden
        obj.hide_viewport = hidden
        obj.keyframe_insert("hide_render", frame=f)
        obj.keyframe_insert("hide_viewport", frame=f)
    if obj.animation_data and obj.animation_data.action:
        for fc in getattr(obj.animation_data.action, "fcurves", []):
            for k in fc.keyframe_points:
                k.interpolation = "CONSTANT"


def import_run(run_dir, clear=False):
    """Builds the scene of the run in `run_dir` in the current Blender scene; returns a
    dict of what was made (object names, frame range)."""
    run = pathlib.Path(run_dir)
    summary_path = run / "summary.json"
    if not summary_path.is_file():
        raise PourImportError(f"{summary_path}: missing; is {run} the folder of a pour run?")
    summary = json.loads(summary_path.read_text())
    scene_spec = summary["scene"]
    fps = float(scene_spec["fps"])
    frames = int(summary["frames"])
    colour = tuple(float(c) for c in scene_spec["liquid"]["colour_rgb"])
    if clear:
        for obj in list(bpy.data.objects):
            bpy.data.objects.remove(obj, do_unlink=True)
    scene = bpy.context.scene
    scene.unit_settings.system = "METRIC"
    scene.frame_start = 0
    scene.frame_end = frames - 1
    scene.render.fps = max(1, round(fps))
    scene.render.fps_base = scene.render.fps / fps
    made = {"liquid": [], "solids": [], "camera": None, "frames": (0, frames - 1)}

    liquid_mat = principled_material("pour liquid", colour, 1.0, 1.33, 0.02)
    glass_mat = principled_material("pour glass", (0.95, 0.97, 1.0), 1.0, 1.5, 0.02)

    liquid_col = bpy.data.collections.get(LIQUID_COLLECTION)
    if liquid_col is None:
        liquid_col = bpy.data.collections.new(LIQUID_COLLECTION)
        scene.collection.children.link(liquid_col)
    surface = run / "surface"
    for k in range(frames):
        path = mesh_file(surface, f"frame_{k:05}")
        if path is None:
            if k == 0 and (surface / "frame_00000.vtu").is_file():
                raise PourImportError(
                    f"{surface}: only VTU surfaces; run with --formats including ply (or obj)")
            if k == 0:
                break  # the run wrote no surfaces (--no-surface): nothing to animate
            raise PourImportError(f"{surface}/frame_{k:05}.ply: missing (the run has {frames} frames)")
        verts, tris = read_mesh(path)
        obj = make_mesh_object(f"liquid_{k:05}", verts, tris, liquid_col)
        obj.data.materials.append(liquid_mat)
        for poly in obj.data.polygons:
            poly.use_smooth = True
        key_visible(obj, k, 0, frames - 1)
        made["liquid"].append(obj.name)

    poses_path = run / "solids" / "poses.json"
    if poses_path.is_file():
        poses = json.loads(poses_path.read_text())
        objects = {}
        for solid in poses["solids"]:
            files = [run / f for f in solid["meshes"] if f.endswith((".ply", ".obj"))]
            if not files:
                continue
            verts, tris = read_mesh(files[0])
            obj = make_mesh_object(solid["name"], verts, tris, scene.collection)
            obj.data.materials.append(glass_mat)
            obj.rotation_mode = "QUATERNION"
            objects[solid["name"]] = obj
            made["solids"].append(obj.name)
        # One entry per frame, each solid's rigid motion from its mesh file.
        for frame in poses["frames"]:
            for pose in frame["poses"]:
                obj = objects.get(pose["solid"])
                if obj is None:
                    continue
                x, y, z, w = pose["quaternion_xyzw"]
                obj.location = Vector(pose["position_m"])
                obj.rotation_quaternion = Quaternion((w, x, y, z))
                obj.keyframe_insert("location", frame=frame["frame"])
                obj.keyframe_insert("rotation_quaternion", frame=frame["frame"])

    cam_spec = summary.get("camera")
    if cam_spec:
        data = bpy.data.cameras.new("pour camera")
        cam = bpy.data.objects.new("pour camera", data)
        scene.collection.objects.link(cam)
        eye, target = Vector(cam_spec["position_m"]), Vector(cam_spec["target_m"])
        cam.location = eye
        cam.rotation_mode = "QUATERNION"
        cam.rotation_quaternion = (target - eye).to_track_quat("-Z", "Y")
        data.sensor_fit = "VERTICAL"
        data.angle_y = math.radians(cam_spec["fov_deg"])
        data.clip_start, data.clip_end = 0.01, 100.0
        scene.camera = cam
        scene.render.resolution_x = int(cam_spec["width_px"])
        scene.render.resolution_y = int(cam_spec["height_px"])
        scene.render.resolution_percentage = 100
        made["camera"] = cam.name

    sun_data = bpy.data.lights.new("pour sun", type="SUN")
    sun_data.energy = 3.0
    sun = bpy.data.objects.new("pour sun", sun_data)
    sun.rotation_euler = (math.radians(40), 0.0, math.radians(30))
    scene.collection.objects.link(sun)
    world = scene.world or bpy.data.worlds.new("pour world")
    scene.world = world
    world.use_nodes = True
    bg = world.node_tree.nodes.get("Background")
    if bg is not None:
        bg.inputs["Color"].default_value = (0.6, 0.62, 0.65, 1.0)
    scene.frame_set(0)
    return made


def render_frame(path, frame, size=None, samples=8):
    """Renders `frame` with Cycles on the CPU (no GPU or display needed) to `path`."""
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = samples
    if hasattr(scene.cycles, "use_denoising"):
        scene.cycles.use_denoising = False
    if size:
        scene.render.resolution_x, scene.render.resolution_y = size
        scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = "PNG"
    scene.render.filepath = str(pathlib.Path(path).resolve())
    scene.frame_set(frame)
    bpy.ops.render.render(write_still=True)


# ---------------------------------------------------------------- add-on


class POUR_OT_import_run(bpy.types.Operator):
    """Import a pour run folder (its summary.json, surface/ and solids/)"""

    bl_idname = "import_scene.pour_run"
    bl_label = "Import pour run"
    bl_options = {"REGISTER", "UNDO"}

    directory: bpy.props.StringProperty(subtype="DIR_PATH")

    def execute(self, context):
        try:
            made = import_run(self.directory)
        except (PourImportError, OSError, KeyError, ValueError) as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        self.report({"INFO"}, f"pour: {len(made['liquid'])} frames, solids {made['solids']}")
        return {"FINISHED"}

    def invoke(self, context, event):
        context.window_manager.fileselect_add(self)
        return {"RUNNING_MODAL"}


def menu_import(self, context):
    self.layout.operator(POUR_OT_import_run.bl_idname, text="pour run folder")


def register():
    bpy.utils.register_class(POUR_OT_import_run)
    bpy.types.TOPBAR_MT_file_import.append(menu_import)


def unregister():
    bpy.types.TOPBAR_MT_file_import.remove(menu_import)
    bpy.utils.unregister_class(POUR_OT_import_run)


# ---------------------------------------------------------------- command line


def main(argv):
    parser = argparse.ArgumentParser(prog="pour_import.py", description=__doc__.split("\n")[0])
    parser.add_argument("run_dir", help="the output folder of a pour run")
    parser.add_argument("--save", help="save the scene as this .blend file")
    parser.add_argument("--render", help="render one frame to this PNG")
    parser.add_argument("--frame", type=int, default=0, help="the frame to render")
    parser.add_argument("--size", type=int, nargs=2, metavar=("W", "H"))
    parser.add_argument("--samples", type=int, default=8)
    parser.add_argument("--keep", action="store_true", help="keep the objects already in the scene")
    args = parser.parse_args(argv)
    try:
        made = import_run(args.run_dir, clear=not args.keep)
    except PourImportError as e:
        print(f"pour_import: {e}", file=sys.stderr)
        return 1
    print(f"pour_import: {len(made['liquid'])} liquid frames, solids {made['solids']}, camera {made['camera']}")
    if args.save:
        bpy.ops.wm.save_as_mainfile(filepath=str(pathlib.Path(args.save).resolve()))
    if args.render:
        render_frame(args.render, args.frame, args.size, args.samples)
    return 0


if __name__ == "__main__":
    # Inside Blender the script's own arguments follow `--`; as a module, all of them.
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]
    sys.exit(main(argv))
