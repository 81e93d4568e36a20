"""What the add-on does, apart from Blender's UI: an armature's action
written as BVH whose channels are the action's own F-curves, gwo-keys run on
it, and its keys put back on the F-curves.

Why a BVH of its own, and not Blender's BVH exporter: a Blender bone turns
in its own rest frame, so its F-curves (location, rotation_euler) are not
the channels of the BVH the clip came from, and keys chosen for those
channels would not be the curves Blender draws. Here every bone is one BVH
joint with
- position channels, when the bone's location is animated: the rest offset
  plus the rest rotation times the location (an affine map of the three
  location curves, so straight lines and Catmull-Rom curves through keys
  map to the same on both sides, as long as the three share keys, which
  gwo-keys' per-channel groups do);
- three constant rotation channels holding the bone's rest rotation
  relative to its parent (Zrotation Yrotation Xrotation);
- the bone's rotation_euler curves, in degrees, in the order that composes
  as Blender does (mode 'XYZ' is Rz Ry Rx, so Zrotation Yrotation
  Xrotation).
Forward kinematics of that file is the armature-space pose, so the error
gwo-keys reports is the error of what Blender plays after the keys are set.
The constant rest channels take two key points each (gwo-keys keys a
constant curve at its ends); they have no F-curve, and `rest_points` says
how many to add to a budget of Blender key points.
"""

import json
import math
import os
import subprocess

EULER_MODES = {"XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"}


def ordered_bones(armature):
    """Bones with every parent before its children, roots in file order."""
    out = []

    def visit(bone):
        out.append(bone)
        for child in bone.children:
            visit(child)

    for bone in armature.bones:
        if bone.parent is None:
            visit(bone)
    return out


def path_of(bone_name, prop):
    escaped = bone_name.replace("\\", "\\\\").replace('"', '\\"')
    return f'pose.bones["{escaped}"].{prop}'


class Layout:
    """The BVH written for an armature's action, and where each F-curve sits in it."""

    def __init__(self, obj, action):
        self.obj = obj
        self.action = action
        start, end = action.frame_range
        self.start = int(round(start))
        self.frames = int(round(end)) - self.start + 1
        self.bones = ordered_bones(obj.data)
        # One entry per BVH column: (bone name, "loc" | "rest" | "rot", axis index).
        self.columns = []
        # (bone name, prop, index) -> BVH column, for every animated F-curve.
        self.curve_column = {}
        self.rest_channels = 0
        for bone in self.bones:
            pose_bone = obj.pose.bones[bone.name]
            mode = pose_bone.rotation_mode
            if mode not in EULER_MODES:
                raise ValueError(
                    f"bone {bone.name!r} rotates in {mode} mode; gwo-keys keys Euler curves "
                    "(set its rotation mode to an Euler order first)")
            if not bone.use_inherit_rotation or bone.inherit_scale != "FULL":
                raise ValueError(f"bone {bone.name!r} does not inherit its parent's rotation and scale")
            loc = [action.fcurves.find(path_of(bone.name, "location"), index=i) for i in range(3)]
            if any(loc):
                for i in range(3):
                    self.columns.append((bone.name, "loc", i))
            for i in (2, 1, 0):
                self.columns.append((bone.name, "rest", i))
                self.rest_channels += 1
            # Mode 'ABC' composes as R_C R_B R_A: channels C, B, A.
            for axis in reversed(mode):
                self.columns.append((bone.name, "rot", "XYZ".index(axis)))
        for c, (name, kind, i) in enumerate(self.columns):
            prop = {"loc": "location", "rot": "rotation_euler"}.get(kind)
            if prop and self.action.fcurves.find(path_of(name, prop), index=i):
                self.curve_column[(name, prop, i)] = c

    def rest_points(self):
        """Key points gwo-keys spends on the constant rest channels (two each)."""
        return 2 * self.rest_channels

    def curves(self):
        """Every F-curve that has a BVH column: (fcurve, column)."""
        out = []
        for (name, prop, i), c in self.curve_column.items():
            out.append((self.action.fcurves.find(path_of(name, prop), index=i), c))
        return out

    def bvh(self, frame_time):
        """The BVH text of the action (see the module comment)."""
        from mathutils import Vector

        lines = ["HIERARCHY"]
        rest = {}
        for bone in self.bones:
            rel = bone.matrix_local if bone.parent is None else (
                bone.parent.matrix_local.inverted() @ bone.matrix_local)
            rest[bone.name] = rel

        def channel_names(name):
            out = []
            for n, kind, i in self.columns:
                if n == name:
                    out.append("XYZ"[i] + ("position" if kind == "loc" else "rotation"))
            return out

        def write(bone, depth):
            pad = "\t" * depth
            rel = rest[bone.name]
            head = "ROOT" if bone.parent is None else "JOINT"
            t = rel.translation
            lines.append(f"{pad}{head} {bone.name}")
            lines.append(f"{pad}{{")
            lines.append(f"{pad}\tOFFSET {num(t.x)} {num(t.y)} {num(t.z)}")
            names = channel_names(bone.name)
            lines.append(f"{pad}\tCHANNELS {len(names)} {' '.join(names)}")
            if bone.children:
                for child in bone.children:
                    write(child, depth + 1)
            else:
                lines.append(f"{pad}\tEnd Site")
                lines.append(f"{pad}\t{{")
                lines.append(f"{pad}\t\tOFFSET 0 {num(bone.length)} 0")
                lines.append(f"{pad}\t}}")
            lines.append(f"{pad}}}")

        for bone in self.bones:
            if bone.parent is None:
                write(bone, 0)
        lines.append("MOTION")
        lines.append(f"Frames: {self.frames}")
        lines.append(f"Frame Time: {num(frame_time)}")
        curves = {}
        for name, kind, i in self.columns:
            prop = {"loc": "location", "rot": "rotation_euler"}.get(kind)
            if prop:
                curves[(name, prop, i)] = self.action.fcurves.find(path_of(name, prop), index=i)
        rest_euler = {n: m.to_3x3().to_euler("XYZ") for n, m in rest.items()}
        for f in range(self.frames):
            frame = self.start + f
            row = []
            locs = {}
            for name, kind, i in self.columns:
                pose_bone = self.obj.pose.bones[name]
                if kind == "loc":
                    if name not in locs:
                        loc = Vector([value_at(curves.get((name, "location", k)),
                                               pose_bone.location[k], frame) for k in range(3)])
                        locs[name] = rest[name].translation + rest[name].to_3x3() @ loc
                    row.append(num(locs[name][i]))
                elif kind == "rest":
                    row.append(num(math.degrees(rest_euler[name][i])))
                else:
                    v = value_at(curves.get((name, "rotation_euler", i)),
                                 pose_bone.rotation_euler[i], frame)
                    row.append(num(math.degrees(v)))
            lines.append(" ".join(row))
        return "\n".join(lines) + "\n"


def value_at(curve, default, frame):
    return default if curve is None else curve.evaluate(frame)


def num(v):
    """Shortest text that reads back as the same float."""
    text = repr(float(v))
    return "0" if text in ("0.0", "-0.0") else text


def run_gwo_keys(binary, bvh_path, report_path, per_channel, interp, count=None, ratio=None,
                 extra=()):
    """Runs `gwo-keys extract` on the written BVH; returns the report."""
    args = [binary, "extract", bvh_path, "--raw-angles", "--keep-tpose",
            "--interp", interp, "--stable", "-o", report_path]
    if per_channel:
        args.append("--per-channel")
    if count is not None:
        args += ["--count", str(count)]
    elif ratio is not None:
        args += ["--ratio", str(ratio)]
    args += list(extra)
    done = subprocess.run(args, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(done.stderr.strip().splitlines()[-1] if done.stderr.strip()
                           else f"gwo-keys exited with {done.returncode}")
    with open(report_path) as f:
        return json.load(f)


def keys_per_column(layout, report):
    """Key frames (0-based) for every BVH column, from a whole-pose or per-channel report."""
    whole = report["keyframes"]
    out = {c: whole for c in range(len(layout.columns))}
    for group in (report.get("channel_keys") or {}).get("groups", []):
        for c in group["columns"]:
            out[c] = group["keys"]
    return out


def apply_keys(layout, report, interp):
    """Keeps only the chosen keys on every F-curve, drawn as gwo-keys rebuilt them:
    straight lines (LINEAR), or the Catmull-Rom curve as Bezier keys whose
    handles sit a third of the way to each neighbouring key with the slope of
    the neighbours' chord (one-sided at the ends), which is that cubic exactly.
    Returns the key points now stored."""
    per_column = keys_per_column(layout, report)
    stored = 0
    for curve, c in layout.curves():
        keys = per_column[c]
        frames = [layout.start + k for k in keys]
        values = [curve.evaluate(f) for f in frames]
        points = curve.keyframe_points
        points.clear()
        points.add(len(frames))
        for p, f, v in zip(points, frames, values):
            p.co = (f, v)
            p.interpolation = "LINEAR" if interp == "linear" else "BEZIER"
        if interp == "cubic" and len(frames) >= 2:
            n = len(frames)
            for k, p in enumerate(points):
                lo, hi = max(k - 1, 0), min(k + 1, n - 1)
                slope = (values[hi] - values[lo]) / (frames[hi] - frames[lo])
                p.handle_left_type = "FREE"
                p.handle_right_type = "FREE"
                left = (frames[k] - frames[k - 1]) / 3.0 if k > 0 else 1.0
                right = (frames[k + 1] - frames[k]) / 3.0 if k + 1 < n else 1.0
                p.handle_left = (frames[k] - left, values[k] - slope * left)
                p.handle_right = (frames[k] + right, values[k] + slope * right)
        curve.update()
        stored += len(frames)
    return stored


def played_points(obj, start, end):
    """What Blender plays: every bone head and leaf tail (`<bone> end`) in
    armature space, frame by frame from `start` to `end` (the scene is set
    to each frame in turn)."""
    import bpy

    scene = bpy.context.scene
    out = []
    for f in range(start, end + 1):
        scene.frame_set(f)
        frame = {}
        for pose_bone in obj.pose.bones:
            frame[pose_bone.name] = pose_bone.head.copy()
            if not pose_bone.bone.children:
                frame[pose_bone.name + " end"] = pose_bone.tail.copy()
        out.append(frame)
    return out


def stored_points(action):
    """Key points an action stores: keyframe points over all its F-curves."""
    return sum(len(c.keyframe_points) for c in action.fcurves)


def find_binary(preferred):
    """The gwo-keys binary: the add-on preference if set, else the one on PATH."""
    import shutil

    if preferred:
        path = os.path.abspath(os.path.expanduser(preferred))
        if not os.access(path, os.X_OK):
            raise RuntimeError(f"{path}: not an executable gwo-keys binary")
        return path
    found = shutil.which("gwo-keys")
    if not found:
        raise RuntimeError("gwo-keys is not on PATH; set its path in the add-on's preferences")
    return found
