"""Imports a glTF file with Blender's own importer and prints where every
bone's head is at the times asked, for tests/gltf_clients.rs.

Run inside Blender:
    blender -b --factory-startup -noaudio --python tests/blender_gltf.py -- FILE.glb OUT.json T0 T1 ...
Times are in seconds. The importer keys the animation at time x scene fps
(24 here), so time t is Blender frame 24 t, a fractional frame in general,
evaluated with a subframe. Blender is Z-up: positions are turned back into
glTF's Y-up axes (x, z, -y), in metres. OUT.json gets
{"bones": [names], "positions": [[[x, y, z] per bone] per time]}.
"""
import json
import math
import sys

import numpy

# Blender 3.4's importer uses numpy.bool, which numpy 1.24 (Debian's) removed.
if "bool" not in numpy.__dict__:
    numpy.bool = bool

import bpy

args = sys.argv[sys.argv.index("--") + 1:]
path, out, times = args[0], args[1], [float(t) for t in args[2:]]
bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
result = bpy.ops.import_scene.gltf(filepath=path)
if result != {"FINISHED"}:
    raise SystemExit(f"blender_gltf: import of {path} gave {result}")
armatures = [o for o in bpy.data.objects if o.type == "ARMATURE"]
if len(armatures) != 1:
    raise SystemExit(f"blender_gltf: {path}: expected one armature, found {len(armatures)}")
arm = armatures[0]
fps = scene.render.fps / scene.render.fps_base
bones = [b.name for b in arm.pose.bones]
positions = []
for t in times:
    frame = t * fps
    whole = math.floor(frame)
    scene.frame_set(whole, subframe=frame - whole)
    world = arm.matrix_world
    row = []
    for b in arm.pose.bones:
        p = world @ b.head
        row.append([p.x, p.z, -p.y])
    positions.append(row)
with open(out, "w") as f:
    json.dump({"bones": bones, "fps": fps, "positions": positions}, f)
print(f"blender_gltf: {path}: {len(bones)} bones at {len(times)} times")
