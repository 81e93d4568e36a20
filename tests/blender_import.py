"""Runs inside Blender: import a BVH and print its frame count and joint world positions.

Usage: blender -b --factory-startup --python tests/blender_import.py -- FILE FRAME [FRAME ...]
Prints one line 'GWO_KEYS_RESULT {json}'. Frames are 0-based, as in gwo-keys.
"""
import builtins
import json
import sys

import bpy

# Blender 3.4's BVH importer opens files with mode 'rU', which Python 3.11 rejects.
_open = builtins.open


def _open_without_u(file, mode="r", *args, **kwargs):
    return _open(file, mode.replace("U", ""), *args, **kwargs)


builtins.open = _open_without_u

argv = sys.argv[sys.argv.index("--") + 1:]
path, frames = argv[0], [int(f) for f in argv[1:]]
bpy.ops.wm.read_factory_settings(use_empty=True)
# Forward Y and up Z is Blender's own frame, so no axis conversion is applied.
bpy.ops.import_anim.bvh(
    filepath=path,
    axis_forward="Y",
    axis_up="Z",
    global_scale=1.0,
    frame_start=1,
    update_scene_fps=True,
    update_scene_duration=True,
    rotate_mode="NATIVE",
)
arm = next(o for o in bpy.context.scene.objects if o.type == "ARMATURE")
scene = bpy.context.scene
# The action's keyed range is the clip (the scene range only ever grows on import).
start, end = arm.animation_data.action.frame_range
out = {"frames": int(round(end - start)) + 1, "positions": {}}
for f in frames:
    scene.frame_set(int(round(start)) + f)
    out["positions"][str(f)] = {
        pb.name: list(arm.matrix_world @ pb.head) for pb in arm.pose.bones
    }
print("GWO_KEYS_RESULT " + json.dumps(out))
