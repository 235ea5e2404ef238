"""Blender reads jetflex's glTF export (scripts/test-gltf).

Run by Blender, headless:

    blender --background --factory-startup --python tests/blender/check_glb.py -- \
        FILE.glb TRACE.csv T ACTUATOR [--render OUT.png]

Imports FILE.glb with Blender's own glTF importer and checks, against the file's JSON (read here
without Blender) and against jetflex's trace.csv of the same run:
- the importer made one object per glTF node;
- the animation, as Blender keys it, is as long as the file's (its last sample's time);
- the tip of actuator ACTUATOR (the end of its last segment: the far end of that object's mesh
  along its own x, through the object's world matrix at T) is where the trace has it at T,
  within 0.1 mm on each axis, with Blender's Z-up turned back into glTF's Y-up.
Prints one JSON line and exits 1 when a check fails. With --render, also renders the frame at T
with Cycles (CPU) through the file's camera into OUT.png.
"""

import json
import struct
import sys

import bpy
import numpy
from mathutils import Vector

# Debian 12's Blender 3.4.1 glTF importer still writes `np.bool`, an alias numpy 1.24 (Debian 12's
# python3-numpy) removed; it imports nothing without it. The alias is the builtin bool, as it was.
if not hasattr(numpy, "bool"):
    numpy.bool = bool

argv = sys.argv[sys.argv.index("--") + 1:]
render_to = None
if "--render" in argv:
    k = argv.index("--render")
    render_to = argv[k + 1]
    del argv[k:k + 2]
glb_path, trace_path, t_arg, actuator = argv
t = float(t_arg)

# The file's own JSON chunk: its node names and its animation's last time.
with open(glb_path, "rb") as f:
    data = f.read()
json_len = struct.unpack_from("<I", data, 12)[0]
doc = json.loads(data[20:20 + json_len])
bin_at = 20 + json_len + 8
node_names = [n.get("name", "") for n in doc["nodes"]]
anim = doc["animations"][0]
duration = max(doc["accessors"][s["input"]]["max"][0] for s in anim["samplers"])

bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
bpy.ops.import_scene.gltf(filepath=glb_path)
objects = list(scene.objects)
fps = scene.render.fps / scene.render.fps_base
ends = [a.frame_range[1] for a in bpy.data.actions]
starts = [a.frame_range[0] for a in bpy.data.actions]
blender_duration = (max(ends) - min(starts)) / fps

# Blender keys a glTF time s at frame s·fps (its importer's default), from frame 0.
frame = t * fps
scene.frame_set(int(frame), subframe=frame - int(frame))
bpy.context.view_layer.update()

segments = sorted(
    (n for n in node_names if n.startswith(f"actuator {actuator} segment ")),
    key=lambda n: int(n.rsplit(" ", 1)[1]),
)
tip_obj = scene.objects[segments[-1]]
far = max((v.co for v in tip_obj.data.vertices), key=lambda co: co.x)
tip_local = Vector((far.x, 0.0, 0.0))
w = tip_obj.matrix_world @ tip_local
# Blender is Z up: glTF (x, y, z) is Blender (x, −z, y).
tip = (w.x, w.z, -w.y)

with open(trace_path) as f:
    header = f.readline().strip().split(",")
    rows = [line.strip().split(",") for line in f if line.strip()]
col = {name: k for k, name in enumerate(header)}
row = min(rows, key=lambda r: abs(float(r[0]) - t))
names = [h[: -len("_tip_x_mm")] for h in header if h.endswith("_tip_x_mm")]
trace_name = names[int(actuator)]
want = [float(row[col[f"{trace_name}_tip_{a}_mm"]]) for a in "xyz"]
got = [1e3 * c for c in tip]
errors = [g - w_ for g, w_ in zip(got, want)]

out = {
    "glb": glb_path,
    "blender": bpy.app.version_string,
    "nodes_in_file": len(node_names),
    "objects_imported": len(objects),
    "duration_file_s": duration,
    "duration_blender_s": blender_duration,
    "t": t,
    "actuator": trace_name,
    "tip_blender_mm": got,
    "tip_trace_mm": want,
    "tip_error_mm": errors,
}
ok = (
    len(objects) == len(node_names)
    and abs(blender_duration - duration) <= 0.5 / fps
    and all(abs(e) <= 0.1 for e in errors)
)

if render_to:
    cams = [o for o in objects if o.type == "CAMERA"]
    scene.camera = cams[0]
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = 64
    scene.cycles.use_denoising = False
    scene.render.resolution_x, scene.render.resolution_y = 960, 720
    scene.render.resolution_percentage = 100
    scene.render.film_transparent = False
    # The colours as the file gives them (sRGB out), not Filmic's flattened highlights.
    scene.view_settings.view_transform = "Standard"
    world = bpy.data.worlds.new("sky")
    world.use_nodes = True
    world.node_tree.nodes["Background"].inputs[0].default_value = (1.0, 1.0, 1.0, 1.0)
    world.node_tree.nodes["Background"].inputs[1].default_value = 0.45
    scene.world = world
    sun = bpy.data.objects.new("sun", bpy.data.lights.new("sun", "SUN"))
    sun.data.energy = 3.0
    sun.data.angle = 0.2
    # jetflex's light comes from (0.45, 1.0, 0.6) (glTF axes): Blender (0.45, −0.6, 1.0).
    sun.rotation_euler = (Vector((0.45, -0.6, 1.0)).to_track_quat("Z", "Y")).to_euler()
    scene.collection.objects.link(sun)
    scene.render.filepath = render_to
    bpy.ops.render.render(write_still=True)
    out["render"] = render_to

print("CHECK " + json.dumps(out))
sys.stdout.flush()
sys.exit(0 if ok else 1)
