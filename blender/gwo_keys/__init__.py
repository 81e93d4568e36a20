"""gwo-keys for Blender: keep only the keys gwo-keys chooses on the active
armature's action, drawn with the interpolation they were chosen for.

Install from the zip (Edit > Preferences > Add-ons > Install), set the path
of the gwo-keys binary in the add-on's preferences unless it is on PATH,
select an armature with an action and run Object > Animation > gwo-keys:
Keep Keys (or the button in the 3D view's sidebar, tab Animation).
docs/blender.md has the headless install and a script that runs it.

While enabled, it makes Blender 3.4's own BVH and glTF importers work on
Python 3.11 and numpy 1.24 where they do not (compat.py).
"""

bl_info = {
    "name": "gwo-keys",
    "author": "the gwo-keys authors",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "Object > Animation > gwo-keys: Keep Keys; View3D > Sidebar > Animation",
    "description": "Keyframe extraction for motion capture: keeps the keys gwo-keys chooses",
    "category": "Animation",
}

import os
import tempfile

import bpy

from . import bridge, compat


class GwoKeysPreferences(bpy.types.AddonPreferences):
    bl_idname = __package__

    binary: bpy.props.StringProperty(
        name="gwo-keys binary",
        description="Path of the gwo-keys executable (empty: the one on PATH)",
        subtype="FILE_PATH",
        default="",
    )

    def draw(self, context):
        self.layout.prop(self, "binary")


class GWOKEYS_OT_keep_keys(bpy.types.Operator):
    """Run gwo-keys on the active armature's action and keep only its keys"""

    bl_idname = "gwo_keys.keep_keys"
    bl_label = "gwo-keys: Keep Keys"
    bl_options = {"REGISTER", "UNDO"}

    per_channel: bpy.props.BoolProperty(
        name="Per channel",
        description="Each curve keyed on its own frames under one budget (else whole poses)",
        default=True,
    )
    interp: bpy.props.EnumProperty(
        name="Interpolation",
        items=[("linear", "Linear", "Straight lines between keys"),
               ("cubic", "Cubic", "Catmull-Rom curves, as Bezier keys with their handles set")],
        default="cubic",
    )
    budget: bpy.props.EnumProperty(
        name="Budget",
        items=[("RATIO", "Ratio", "Key points as a share of the action's frames x curves"),
               ("POINTS", "Key points", "Key points stored over all curves")],
        default="RATIO",
    )
    ratio: bpy.props.FloatProperty(name="Ratio", default=0.1, min=0.001, max=1.0)
    points: bpy.props.IntProperty(name="Key points", default=1000, min=2)
    keep_files: bpy.props.StringProperty(
        name="Keep files in",
        description="Folder to keep the written BVH and gwo-keys' report in (empty: discard them)",
        default="",
        subtype="DIR_PATH",
    )

    @classmethod
    def poll(cls, context):
        obj = context.active_object
        return (obj is not None and obj.type == "ARMATURE" and obj.animation_data is not None
                and obj.animation_data.action is not None)

    def execute(self, context):
        obj = context.active_object
        action = obj.animation_data.action
        prefs = context.preferences.addons[__package__].preferences
        try:
            binary = bridge.find_binary(prefs.binary)
            layout = bridge.Layout(obj, action)
            curves = len(layout.curves())
            wanted = (round(self.ratio * layout.frames) * curves if self.budget == "RATIO"
                      else self.points)
            if self.per_channel:
                count = wanted + layout.rest_points()
            else:
                # Whole poses: every curve keyed on each of `count` frames.
                count = max(2, wanted // max(curves, 1))
            folder = bpy.path.abspath(self.keep_files) if self.keep_files else tempfile.mkdtemp()
            bvh_path = os.path.join(folder, "action.bvh")
            report_path = os.path.join(folder, "action.keys.json")
            fps = context.scene.render.fps / context.scene.render.fps_base
            with open(bvh_path, "w") as f:
                f.write(layout.bvh(1.0 / fps))
            report = bridge.run_gwo_keys(binary, bvh_path, report_path, self.per_channel,
                                         self.interp, count=count)
            stored = bridge.apply_keys(layout, report, self.interp)
        except (ValueError, RuntimeError, OSError) as e:
            self.report({"ERROR"}, f"gwo-keys: {e}")
            return {"CANCELLED"}
        obj["gwo_keys_report"] = report_path
        self.report({"INFO"}, f"gwo-keys: {stored} key points kept, joint RMSE "
                              f"{report['position_rmse_cm']:.3f} cm, worst "
                              f"{report['position_max']['distance_cm']:.2f} cm")
        return {"FINISHED"}


class GWOKEYS_PT_panel(bpy.types.Panel):
    bl_label = "gwo-keys"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Animation"

    def draw(self, context):
        self.layout.operator(GWOKEYS_OT_keep_keys.bl_idname)


def menu(self, context):
    self.layout.operator(GWOKEYS_OT_keep_keys.bl_idname)


CLASSES = (GwoKeysPreferences, GWOKEYS_OT_keep_keys, GWOKEYS_PT_panel)


def register():
    # Blender 3.4's BVH and glTF importers on Python 3.11 and numpy 1.24
    # (compat.py); nothing is changed where they already work.
    fixed = compat.apply()
    if fixed:
        print("gwo-keys: fixed for Blender's importers: " + "; ".join(fixed))
    for c in CLASSES:
        bpy.utils.register_class(c)
    bpy.types.VIEW3D_MT_object_animation.append(menu)


def unregister():
    bpy.types.VIEW3D_MT_object_animation.remove(menu)
    for c in reversed(CLASSES):
        bpy.utils.unregister_class(c)
    compat.undo()
