"""Runs inside Blender: the add-on on one clip, checked against gwo-keys' rebuild.

Usage: blender -b --factory-startup -noaudio --python tests/blender_addon_inside.py --
       ADDON_ZIP BINARY CLIP WORKDIR MODE INTERP RATIO GLB
MODE is 'per-channel' or 'whole'. Prints one line 'GWO_KEYS_RESULT {json}' with the
largest distance, over every frame and bone head (and leaf tail), between what Blender
plays after the operator and the forward kinematics of `gwo-keys reconstruct` of the
add-on's BVH with the report's keys, relative to the skeleton's height.

Blender's importers are not patched here: the add-on must mend them itself. The
result also says which fixes this Blender needs (found here, on its own), which the
add-on applied, whether the BVH import failed before the add-on was enabled, whether
the glTF file GLB imports once it is, and what is left after it is disabled.
"""
import builtins
import json
import math
import os
import subprocess
import sys
import warnings

import bpy
from mathutils import Matrix, Vector

zip_path, binary, clip, work, mode, interp, ratio, glb = sys.argv[sys.argv.index("--") + 1:]
ratio = float(ratio)
builtin_open = builtins.open


def last_line(error):
    """The exception line of an operator's error (Blender adds its location after it)."""
    lines = str(error).strip().splitlines()
    return next((l for l in reversed(lines) if l.split(":")[0].endswith(("Error", "Exception"))),
                lines[-1])


# What this Blender needs, found without the add-on's code.
needed = []
with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    try:
        open(os.devnull, "rU").close()
    except ValueError:
        needed.append("io_anim_bvh.import_bvh.open without 'U'")
    try:
        import numpy
    except ImportError:
        numpy = None  # then the glTF importer cannot run, fix or not
    if numpy is not None and not hasattr(numpy, "bool"):
        needed.append("numpy.bool = numpy.bool_")
numpy_bool_before = numpy is not None and "bool" in vars(numpy)
try:
    bvh_import_before = sorted(bpy.ops.import_anim.bvh(filepath=clip))[0]
    for o in [o for o in bpy.context.scene.objects if o.type == "ARMATURE"]:
        bpy.data.objects.remove(o)
except RuntimeError as e:
    bvh_import_before = last_line(e)
# The importer module is loaded by now (the import above), so its own names can be read.
importer_before = sys.modules.get("io_anim_bvh.import_bvh")
bvh_open_before = importer_before is not None and "open" in vars(importer_before)

bpy.ops.preferences.addon_install(filepath=zip_path, overwrite=True)
bpy.ops.preferences.addon_enable(module="gwo_keys")
bpy.context.preferences.addons["gwo_keys"].preferences.binary = binary
from gwo_keys import bridge, compat  # noqa: E402 (importable once the add-on is installed)

fixes = compat.applied()

bpy.ops.import_anim.bvh(filepath=clip, axis_forward="Y", axis_up="Z", global_scale=1.0,
                        frame_start=1, update_scene_fps=True, update_scene_duration=True,
                        rotate_mode="NATIVE")
arm = next(o for o in bpy.context.scene.objects if o.type == "ARMATURE")
bpy.context.view_layer.objects.active = arm
action = arm.animation_data.action
start, end = (int(round(v)) for v in action.frame_range)
scene = bpy.context.scene


def points_now():
    return bridge.played_points(arm, start, end)


def read_bvh(path):
    """Joints (name, parent, offset, channels, end offset) and rows of a BVH file."""
    tokens = open(path).read().split()
    joints, stack, i = [], [], 0
    while tokens[i] != "MOTION":
        t = tokens[i]
        if t in ("ROOT", "JOINT"):
            joints.append({"name": tokens[i + 1], "parent": stack[-1] if stack else None,
                           "end": None})
            i += 2
        elif t == "End":
            off = [float(v) for v in tokens[i + 4:i + 7]]
            joints[stack[-1]]["end"] = Vector(off)
            i += 8
        elif t == "{":
            stack.append(len(joints) - 1)
            i += 1
        elif t == "}":
            stack.pop()
            i += 1
        elif t == "OFFSET":
            joints[stack[-1]]["offset"] = Vector([float(v) for v in tokens[i + 1:i + 4]])
            i += 4
        elif t == "CHANNELS":
            n = int(tokens[i + 1])
            joints[stack[-1]]["channels"] = tokens[i + 2:i + 2 + n]
            i += 2 + n
        else:
            i += 1
    frames = int(tokens[i + 2])
    values = [float(v) for v in tokens[i + 6:]]
    width = sum(len(j["channels"]) for j in joints)
    rows = [values[f * width:(f + 1) * width] for f in range(frames)]
    return joints, rows


def forward_kinematics(joints, row):
    """World points of every joint and End Site, by the BVH rules written out here."""
    world, out, col = [], {}, 0
    for j in joints:
        t = Vector(j["offset"])
        r = Matrix.Identity(3)
        for ch in j["channels"]:
            v = row[col]
            col += 1
            axis = "XYZ".index(ch[0])
            if ch.endswith("position"):
                t[axis] = v
            else:
                r = r @ Matrix.Rotation(math.radians(v), 3, ch[0])
        local = Matrix.Translation(t) @ r.to_4x4()
        m = local if j["parent"] is None else world[j["parent"]] @ local
        world.append(m)
        out[j["name"]] = m.translation.copy()
        if j["end"] is not None:
            out[j["name"] + " end"] = m @ Vector(j["end"])
    return out


original = points_now()
before = sum(len(c.keyframe_points) for c in action.fcurves)
result = bpy.ops.gwo_keys.keep_keys(per_channel=(mode == "per-channel"), interp=interp,
                                    budget="RATIO", ratio=ratio, keep_files=work)
assert result == {"FINISHED"}, result
after = points_now()
stored = sum(len(c.keyframe_points) for c in action.fcurves)
bvh_path = os.path.join(work, "action.bvh")
report_path = os.path.join(work, "action.keys.json")
report = json.load(open(report_path))
rebuilt_path = os.path.join(work, "rebuilt.bvh")
subprocess.run([binary, "reconstruct", bvh_path, "--keys", report_path, "--interp", interp,
                "--raw-angles", "-o", rebuilt_path], check=True)
height = report["height_m"] / report["metres_per_unit"]
joints, rows = read_bvh(bvh_path)
_, rebuilt_rows = read_bvh(rebuilt_path)


def largest(a_frames, b_frames):
    worst = 0.0
    for a, b in zip(a_frames, b_frames):
        for name, p in a.items():
            worst = max(worst, (p - b[name]).length)
    return worst


exported = [forward_kinematics(joints, r) for r in rows]
rebuilt = [forward_kinematics(joints, r) for r in rebuilt_rows]
# The exported BVH is the action: its FK is what Blender played before.
export_gap = largest(original, exported) / height
# What Blender plays now is gwo-keys' rebuild.
rebuild_gap = largest(after, rebuilt) / height
sq = [(p - o[n]).length_squared for a, o in zip(after, original) for n, p in a.items()]
blender_rmse = math.sqrt(sum(sq) / len(sq))
try:
    gltf_import = sorted(bpy.ops.import_scene.gltf(filepath=glb))[0]
except RuntimeError as e:
    gltf_import = last_line(e)
builtins_untouched = builtins.open is builtin_open
bpy.ops.preferences.addon_disable(module="gwo_keys")
import_bvh = sys.modules.get("io_anim_bvh.import_bvh")
left_after_disable = compat.applied()
if numpy is not None and ("bool" in vars(numpy)) != numpy_bool_before:
    left_after_disable.append("numpy.bool")
if import_bvh is not None and ("open" in vars(import_bvh)) != bvh_open_before:
    left_after_disable.append("io_anim_bvh.import_bvh.open")
print("GWO_KEYS_RESULT " + json.dumps({
    "clip": os.path.basename(clip), "mode": mode, "interp": interp, "ratio": ratio,
    "frames": end - start + 1, "points_before": before, "points_after": stored,
    "report_key_points": report["key_points"], "export_gap": export_gap,
    "rebuild_gap": rebuild_gap, "blender_rmse": blender_rmse,
    "report_rmse": report["position_rmse"], "height": height,
    "fixes_needed": needed, "fixes": fixes, "bvh_import_before": bvh_import_before,
    "gltf_import": gltf_import, "builtins_untouched": builtins_untouched,
    "left_after_disable": left_after_disable,
}))
