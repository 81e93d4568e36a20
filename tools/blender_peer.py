"""Blender's own F-curve decimate against gwo-keys, inside Blender, at equal stored key points.

Runs in Blender with a window (the Graph Editor's decimate needs one; under Xvfb):
  xvfb-run -a blender --factory-startup -noaudio --python tools/blender_peer.py -- \
      ADDON_ZIP BINARY CLIP WORKDIR RATIO[,RATIO...]
tools/blender-peer.sh runs it over a folder and prints the table.

For each ratio r: decimate (ratio mode, removing 1 - r of every curve's keys) gives
P stored key points; then the gwo-keys add-on keeps P key points (per channel) or
P / curves whole poses, linear and cubic. Every side is played by Blender and every
bone head (and leaf tail) compared with the original at every frame. One line
'GWO_KEYS_PEER {json}' per side and ratio.
"""
import builtins
import json
import math
import os
import sys
import time

import bpy

_open = builtins.open
builtins.open = lambda file, mode="r", *a, **k: _open(file, mode.replace("U", ""), *a, **k)

zip_path, binary, clip, work, ratios = sys.argv[sys.argv.index("--") + 1:]
ratios = [float(r) for r in ratios.split(",")]
bpy.ops.preferences.addon_install(filepath=zip_path, overwrite=True)
bpy.ops.preferences.addon_enable(module="gwo_keys")
bpy.context.preferences.addons["gwo_keys"].preferences.binary = binary
from gwo_keys import bridge  # noqa: E402 (importable once the add-on is installed)
bpy.ops.import_anim.bvh(filepath=clip, axis_forward="Y", axis_up="Z", global_scale=1.0,
                        frame_start=1, update_scene_fps=True, update_scene_duration=True,
                        rotate_mode="NATIVE")
arm = next(o for o in bpy.context.scene.objects if o.type == "ARMATURE")
bpy.context.view_layer.objects.active = arm
scene = bpy.context.scene
source = arm.animation_data.action
source.use_fake_user = True
start, end = (int(round(v)) for v in source.frame_range)


def points_now():
    return bridge.played_points(arm, start, end)


original = points_now()


def errors(now):
    sq, worst = [], 0.0
    for a, o in zip(now, original):
        for n, p in a.items():
            d = (p - o[n]).length
            sq.append(d * d)
            worst = max(worst, d)
    return math.sqrt(sum(sq) / len(sq)), worst


def fresh():
    copy = source.copy()
    arm.animation_data.action = copy
    return copy


def decimate(r):
    action = fresh()
    win = bpy.context.window_manager.windows[0]
    area = win.screen.areas[0]
    area.type = "GRAPH_EDITOR"
    area.spaces.active.dopesheet.show_only_selected = False
    region = next(g for g in area.regions if g.type == "WINDOW")
    for c in action.fcurves:
        c.select, c.hide = True, False
    t = time.perf_counter()
    with bpy.context.temp_override(window=win, area=area, region=region):
        bpy.ops.graph.select_all(action="SELECT")
        bpy.ops.graph.decimate(mode="RATIO", factor=1.0 - r)
    return action, time.perf_counter() - t


metres_per_unit = None
for r in ratios:
    action, seconds = decimate(r)
    points = sum(len(c.keyframe_points) for c in action.fcurves)
    curves = len(action.fcurves)
    rmse, worst = errors(points_now())
    sides = [("blender-decimate", rmse, worst, points, seconds)]
    for mode, interp in [("whole", "linear"), ("whole", "cubic"),
                         ("per-channel", "linear"), ("per-channel", "cubic")]:
        action = fresh()
        t = time.perf_counter()
        result = bpy.ops.gwo_keys.keep_keys(per_channel=(mode == "per-channel"), interp=interp,
                                            budget="POINTS", points=points, keep_files=work)
        seconds = time.perf_counter() - t
        if result != {"FINISHED"}:
            sides.append((f"gwo-keys {mode} {interp}", None, None, None, seconds))
            continue
        report = json.load(open(os.path.join(work, "action.keys.json")))
        metres_per_unit = report["metres_per_unit"]
        height = report["height_m"] / metres_per_unit
        stored = sum(len(c.keyframe_points) for c in action.fcurves)
        rmse, worst = errors(points_now())
        sides.append((f"gwo-keys {mode} {interp}", rmse, worst, stored, seconds))
    for name, rmse, worst, stored, seconds in sides:
        print("GWO_KEYS_PEER " + json.dumps({
            "clip": os.path.splitext(os.path.basename(clip))[0], "ratio": r, "side": name,
            "points": stored, "curves": curves, "frames": end - start + 1,
            "rmse_cm": None if rmse is None else rmse * metres_per_unit * 100,
            "worst_cm": None if worst is None else worst * metres_per_unit * 100,
            "rmse_of_height": None if rmse is None else rmse / height,
            "seconds": seconds}), flush=True)
bpy.ops.wm.quit_blender()
