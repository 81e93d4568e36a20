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
on the F-curves must be the budget. Blender's importers are not patched by the
test: the add-on must apply the fixes this Blender needs (found by the test on its
own) and no others, the BVH import must fail before it is enabled when a fix is
needed, a glTF import (`gwo-keys export` of the fixture) must work once it is, and
disabling it must take the fixes back. On a Blender made by hand to need no fix
(numpy.bool set, the BVH importer given an open of its own), enabling and disabling
the add-on must change nothing.

It also runs the stand-in checks of the fixes (tests/blender_compat.py, no Blender
needed) and follows docs/blender.md's headless install and run as written: the
blocks marked `checked by tests/blender_addon.py` are run from a copy of the
project's layout with HOME pointed at a throw-away folder (so the machine's
Blender settings are untouched), once installing from the zip and once by
copying the folder, and what the run prints must be what the page shows.
Skips, saying so, without Blender; with CI=true a missing Blender fails.

Run from the project root after `cargo build --release`:
    python3 tests/blender_addon.py
"""
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BIN = os.path.join(ROOT, "target", "release", "gwo-keys")
DOCS = os.path.join(ROOT, "docs", "blender.md")
RATIO = 0.1
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.dont_write_bytecode = True  # no __pycache__ left in tests/
import blender_compat  # noqa: E402 (the stand-in checks, next to this file)


def blender_env(**extra):
    """The environment for Blender runs. Debian's Blender finds its Python's home
    through the python3.11 first on PATH; under another Python (pyenv, a venv) this
    test has that Python's folder first on PATH, and Blender would run on that
    Python's library without the system's numpy. That folder is left out."""
    here = os.path.dirname(sys.executable)
    path = [p for p in os.environ.get("PATH", "").split(os.pathsep)
            if os.path.abspath(p) != here or os.path.isfile(os.path.join(p, "blender"))]
    return dict(os.environ, PATH=os.pathsep.join(path), **extra)


# Run inside Blender: a Blender that needs no fix, made by hand (numpy.bool set as
# numpy 2 has it, the BVH importer given an open of its own as a mended importer
# would have), then the add-on enabled and disabled.
NOTHING_NEEDED = """
import importlib, json, sys
import bpy, numpy
numpy.bool = numpy.bool_
bvh = importlib.import_module("io_anim_bvh.import_bvh")
def own_open(file, mode="r", *args, **kwargs):
    return open(file, mode.replace("U", ""), *args, **kwargs)
bvh.open = own_open
bpy.ops.preferences.addon_install(filepath=sys.argv[-1], overwrite=True)
bpy.ops.preferences.addon_enable(module="gwo_keys")
from gwo_keys import compat
fixes = compat.applied()
def kept():
    return vars(numpy).get("bool") is numpy.bool_ and vars(bvh).get("open") is own_open
kept_enabled = kept()
bpy.ops.preferences.addon_disable(module="gwo_keys")
print("GWO_KEYS_RESULT " + json.dumps({"fixes": fixes, "kept": kept_enabled,
                                       "kept_after_disable": kept()}))
"""


def check_nothing_needed(work, zip_path, env):
    """On a Blender that needs no fix, enabling and disabling the add-on changes nothing."""
    script = os.path.join(work, "nothing_needed.py")
    with open(script, "w") as f:
        f.write(NOTHING_NEEDED)
    out = subprocess.run(["blender", "-b", "--factory-startup", "-noaudio", "--python", script,
                          "--", zip_path], capture_output=True, text=True, env=env)
    line = next((l for l in out.stdout.splitlines() if l.startswith("GWO_KEYS_RESULT ")), None)
    name = "a Blender that needs no importer fix"
    if line is None:
        print(f"FAILED {name}: no result: {error_line(out.stdout + out.stderr)}")
        return 1
    r = json.loads(line[len("GWO_KEYS_RESULT "):])
    problems = []
    if r["fixes"]:
        problems.append(f"the add-on applied {r['fixes']}")
    if not r["kept"]:
        problems.append("enabling the add-on replaced numpy.bool or the importer's open")
    if not r["kept_after_disable"]:
        problems.append("disabling the add-on took away numpy.bool or the importer's open")
    if problems:
        print(f"FAILED {name}: " + "; ".join(problems))
        return 1
    print(f"ok {name}: the add-on applied nothing and left numpy.bool and the importer's "
          "open as they were, enabled and disabled")
    return 0


def doc_blocks():
    """The fenced blocks of docs/blender.md marked for this test, by name."""
    text = open(DOCS).read()
    found = re.findall(r"<!-- checked by tests/blender_addon\.py: (\S+) -->\n```[a-z]*\n(.*?)```",
                       text, re.S)
    blocks = dict(found)
    missing = {"install-zip", "install-copy", "keep_keys.py", "run", "output"} - set(blocks)
    if missing:
        raise SystemExit(f"FAILED docs/blender.md: no block marked {', '.join(sorted(missing))}")
    return blocks


def blender_version():
    first = subprocess.run(["blender", "--version"], capture_output=True, text=True).stdout
    return re.search(r"Blender (\d+\.\d+)", first).group(1)


def check_docs(work):
    """Runs docs/blender.md's headless install (both ways) and run; returns the failures."""
    blocks = doc_blocks()
    version = blender_version()
    failures = 0
    for route in ("install-zip", "install-copy"):
        # The project's layout: the page's commands run from its root.
        project = os.path.join(work, f"docs-{route}", "project")
        home = os.path.join(work, f"docs-{route}", "home")
        os.makedirs(os.path.join(project, "target", "release"))
        os.makedirs(home)
        for name in ("tools", "blender", "fixtures"):
            os.symlink(os.path.join(ROOT, name), os.path.join(project, name))
        os.symlink(BIN, os.path.join(project, "target", "release", "gwo-keys"))
        with open(os.path.join(project, "keep_keys.py"), "w") as f:
            f.write(blocks["keep_keys.py"])
        env = {k: v for k, v in blender_env(HOME=home).items()
               if not k.startswith("BLENDER_USER_") and k != "XDG_CONFIG_HOME"}
        # The copy names the Blender version (3.4 on the page): this Blender's.
        install = blocks[route].replace("/blender/3.4/", f"/blender/{version}/")
        name = f"docs/blender.md {route}"
        problems = []
        done = subprocess.run(["bash", "-euo", "pipefail", "-c", install], cwd=project, env=env,
                              capture_output=True, text=True)
        addon = os.path.join(home, ".config", "blender", version, "scripts", "addons", "gwo_keys")
        if done.returncode != 0:
            problems.append(f"install exited {done.returncode}: "
                            f"{error_line(done.stdout + done.stderr)}")
        elif not os.path.isdir(addon):
            problems.append(f"the install left no {addon}")
        elif python_files(addon) != python_files(os.path.join(ROOT, "blender", "gwo_keys")):
            problems.append(f"install left {sorted(os.listdir(addon))} in {addon}")
        if not problems:
            done = subprocess.run(["bash", "-euo", "pipefail", "-c", blocks["run"]], cwd=project,
                                  env=env, capture_output=True, text=True)
            kept = os.path.join(project, "kept")
            if done.returncode != 0:
                problems.append(f"run exited {done.returncode}: "
                                f"{error_line(done.stdout + done.stderr)}")
            else:
                problems += check_docs_run(blocks, done.stdout, project, kept)
        if problems:
            failures += 1
            print(f"FAILED {name}: " + "; ".join(problems))
        else:
            print(f"ok {name}: installed into HOME/.config/blender/{version}/scripts/addons, "
                  "the run printed what the page shows")
    return failures


def python_files(folder):
    return sorted(f for f in os.listdir(folder) if f.endswith(".py"))


def error_line(output):
    """The last exception or error line of a failed run (Blender prints a traceback)."""
    lines = [l.strip() for l in output.strip().splitlines() if l.strip()] or ["(no output)"]
    return next((l for l in reversed(lines) if re.match(r"(\w+(Error|Exception)|Error)\b", l)),
                lines[-1])


def check_docs_run(blocks, printed, project, kept):
    """What the documented run printed and left, against the page and the report."""
    problems = []
    script = blocks["keep_keys.py"]
    asked = {k: re.search(rf"\b{k}=([^,)\s]+)", script) for k in ("per_channel", "interp", "ratio")}
    if not all(asked.values()):
        return [f"keep_keys.py passes no {', '.join(k for k, v in asked.items() if not v)}"]
    asked = {k: v.group(1) for k, v in asked.items()}
    for f in ("action.bvh", "action.keys.json", "kept.blend"):
        if not os.path.isfile(os.path.join(kept, f)):
            problems.append(f"no kept/{f}")
    if problems:
        return problems
    report = json.load(open(os.path.join(kept, "action.keys.json")))
    lines = printed.splitlines()
    for line in blocks["output"].strip().splitlines():
        line = line.replace(".../", project + "/")
        if line not in lines:
            problems.append(f"the page shows {line!r}, the run printed none such")
    summary = next((l for l in lines if l.startswith("keep_keys.py: ")), "")
    m = re.match(r"keep_keys\.py: (\d+) of (\d+) key points kept", summary)
    if not m:
        return problems + [f"no summary line from keep_keys.py in {printed[-500:]!r}"]
    after, before = int(m.group(1)), int(m.group(2))
    curves = before // report["frames"]
    budget = round(float(asked["ratio"]) * report["frames"]) * curves
    if asked["per_channel"] != "True":
        budget = max(2, budget // curves) * curves
    if before != curves * report["frames"] or after != budget:
        problems.append(f"{after} of {before} key points kept, budget {budget}")
    if ((report["method"] == "per-channel") != (asked["per_channel"] == "True")
            or report["interp"] != asked["interp"].strip("'\"")):
        problems.append(f"the report is {report['method']} {report['interp']}, keep_keys.py "
                        f"asks per_channel={asked['per_channel']} interp={asked['interp']}")
    info = (f"Info: gwo-keys: {after} key points kept, "
            f"joint RMSE {report['position_rmse_cm']:.3f} cm")
    if not any(l.startswith(info) for l in lines):
        problems.append(f"no line {info!r}")
    return problems


def main():
    failures = blender_compat.main()
    if shutil.which("blender") is None:
        if os.environ.get("CI") == "true":
            print("FAILED: blender is not installed (.ci/install puts it there)")
            return 1
        print("SKIPPED tests/blender_addon.py: blender is not installed")
        return failures
    clips = [os.path.join(ROOT, "fixtures", "wave.bvh")]
    shared = os.path.join(ROOT, "..", "shared", "mocap")
    if os.path.isdir(shared):
        clips += [os.path.join(shared, "cmu_02_01_walk.bvh"),
                  os.path.join(shared, "bandai_walk_normal_001.bvh")]
    else:
        print("SKIPPED the real clips of tests/blender_addon.py: ../shared/mocap is absent")
    if not os.access(BIN, os.X_OK):
        print(f"FAILED tests/blender_addon.py: {BIN} is missing (cargo build --release)")
        return 1
    with tempfile.TemporaryDirectory() as work:
        failures += check_docs(work)
        glb = os.path.join(work, "wave.glb")
        subprocess.run([BIN, "export", clips[0], "--all-frames", "-o", glb], check=True,
                       capture_output=True)
        zip_path = os.path.join(work, "gwo_keys_blender.zip")
        subprocess.run([os.path.join(ROOT, "tools", "blender-addon-zip.sh"), zip_path],
                       check=True, capture_output=True)
        env = blender_env(BLENDER_USER_SCRIPTS=os.path.join(work, "scripts"),
                          BLENDER_USER_CONFIG=os.path.join(work, "config"))
        failures += check_nothing_needed(work, zip_path, env)
        for clip in clips:
            for mode in ("per-channel", "whole"):
                for interp in ("linear", "cubic"):
                    out = subprocess.run(
                        ["blender", "-b", "--factory-startup", "-noaudio", "--python",
                         os.path.join(ROOT, "tests", "blender_addon_inside.py"), "--",
                         zip_path, BIN, clip, work, mode, interp, str(RATIO), glb],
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
                    problems += fix_problems(r)
                    if problems:
                        failures += 1
                        print(f"FAILED {name}: " + "; ".join(problems))
                    else:
                        print(f"ok {name}: {r['points_after']} of {r['points_before']} key points, "
                              f"Blender vs rebuild {r['rebuild_gap']:.1e} of the height, "
                              f"written BVH vs action {r['export_gap']:.1e}, importer fixes "
                              f"{len(r['fixes'])} of {len(r['fixes_needed'])} needed")
    return 1 if failures else 0


def fix_problems(r):
    """The add-on's importer fixes, as the inside run saw them."""
    problems = []
    if r["fixes"] != r["fixes_needed"]:
        problems.append(f"the add-on applied {r['fixes']}, this Blender needs {r['fixes_needed']}")
    bvh_fix = "io_anim_bvh.import_bvh.open without 'U'"
    if bvh_fix in r["fixes_needed"] and "invalid mode: 'rU'" not in r["bvh_import_before"]:
        problems.append(f"before the add-on the BVH import gave {r['bvh_import_before']!r}, "
                        "not the 'rU' error the fix is for")
    if bvh_fix not in r["fixes_needed"] and r["bvh_import_before"] != "FINISHED":
        problems.append(f"the BVH import needs no fix, yet gave {r['bvh_import_before']!r}")
    if r["gltf_import"] != "FINISHED":
        problems.append(f"the glTF import with the add-on gave {r['gltf_import']!r}")
    if not r["builtins_untouched"]:
        problems.append("the builtin open was replaced")
    if r["left_after_disable"]:
        problems.append(f"left after the add-on was disabled: {r['left_after_disable']}")
    return problems


if __name__ == "__main__":
    sys.exit(main())
