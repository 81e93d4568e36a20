#!/usr/bin/env python3
"""Checks the Blender add-on (blender/gwo_keys) in Blender 3.4, headless.

Packs the add-on as a zip, installs it in a throw-away Blender user folder, and
for a fixture and (when ../shared/mocap is there) a CMU walk and a Bandai walk
(position channels on every joint) runs its operator per channel and on whole
poses, linear and cubic, at 10% of the frames. After the operator, every bone
head and leaf tail Blender plays at every frame must match the forward
kinematics of `gwo-keys reconstruct` of the add-on's BVH with the report's keys
to 1e-4 of the skeleton's height (tests/blender_addon_inside.py), the BVH the
add-on writes must be the action to 1e-5 of the height, and the key points left
on the F-curves must be the budget. Skips, saying so, without Blender; with
CI=true a missing Blender fails.

Run from the project root after `cargo build --release`:
    python3 tests/blender_addon.py
"""
import json
import os
import shutil
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BIN = os.path.join(ROOT, "target", "release", "gwo-keys")
RATIO = 0.1


def main():
    if shutil.which("blender") is None:
        if os.environ.get("CI") == "true":
            print("FAILED: blender is not installed (.ci/install puts it there)")
            return 1
        print("SKIPPED tests/blender_addon.py: blender is not installed")
        return 0
    clips = [os.path.join(ROOT, "fixtures", "wave.bvh")]
    shared = os.path.join(ROOT, "..", "shared", "mocap")
    if os.path.isdir(shared):
        clips += [os.path.join(shared, "cmu_02_01_walk.bvh"),
                  os.path.join(shared, "bandai_walk_normal_001.bvh")]
    else:
        print("SKIPPED the real clips of tests/blender_addon.py: ../shared/mocap is absent")
    failures = 0
    with tempfile.TemporaryDirectory() as work:
        zip_path = os.path.join(work, "gwo_keys_blender.zip")
        subprocess.run([os.path.join(ROOT, "tools", "blender-addon-zip.sh"), zip_path],
                       check=True, capture_output=True)
        env = dict(os.environ, BLENDER_USER_SCRIPTS=os.path.join(work, "scripts"),
                   BLENDER_USER_CONFIG=os.path.join(work, "config"))
        for clip in clips:
            for mode in ("per-channel", "whole"):
                for interp in ("linear", "cubic"):
                    out = subprocess.run(
                        ["blender", "-b", "--factory-startup", "-noaudio", "--python",
                         os.path.join(ROOT, "tests", "blender_addon_inside.py"), "--",
                         zip_path, BIN, clip, work, mode, interp, str(RATIO)],
                        capture_output=True, text=True, env=env)
                    line = next((l for l in out.stdout.splitlines()
                                 if l.startswith("GWO_KEYS_RESULT ")), None)
                    name = f"{os.path.basename(clip)} {mode} {interp}"
                    if line is None:
                        print(f"FAILED {name}: no result\n{out.stdout[-2000:]}\n{out.stderr[-2000:]}")
                        failures += 1
                        continue
                    r = json.loads(line[len("GWO_KEYS_RESULT "):])
                    curves = r["points_before"] // r["frames"]
                    if mode == "per-channel":
                        budget = round(RATIO * r["frames"]) * curves
                    else:
                        budget = max(2, round(RATIO * r["frames"]) * curves // curves) * curves
                    problems = []
                    if r["export_gap"] > 1e-5:
                        problems.append(f"the written BVH is off the action by {r['export_gap']:.1e} of the height")
                    if r["rebuild_gap"] > 1e-4:
                        problems.append(f"Blender plays {r['rebuild_gap']:.1e} of the height off gwo-keys' rebuild")
                    if r["points_after"] != budget:
                        problems.append(f"{r['points_after']} key points left, budget {budget}")
                    if abs(r["blender_rmse"] - r["report_rmse"]) > 1e-3 * r["report_rmse"] + 1e-4 * r["height"]:
                        problems.append(f"joint RMSE in Blender {r['blender_rmse']}, reported {r['report_rmse']}")
                    if problems:
                        failures += 1
                        print(f"FAILED {name}: " + "; ".join(problems))
                    else:
                        print(f"ok {name}: {r['points_after']} of {r['points_before']} key points, "
                              f"Blender vs rebuild {r['rebuild_gap']:.1e} of the height, "
                              f"written BVH vs action {r['export_gap']:.1e}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
