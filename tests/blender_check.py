#!/usr/bin/env python3
"""Checks that BVH written by gwo-keys opens in Blender with the same motion.

For a fixture and (when ../shared/mocap is there) two real clips: extract keys,
rebuild the clip with `gwo-keys reconstruct` (linear and slerp), import the
result into Blender in background mode, and compare the frame count and the
world position of every joint at three frames with `gwo-keys info --frame`.
Skips, saying so, when Blender is not installed; with CI=true (as .ci/run is
run) a missing Blender fails instead, since .ci/install must have put it there.

Run from the project root after `cargo build --release`:
    python3 tests/blender_check.py
"""
import json
import os
import shutil
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BIN = os.path.join(ROOT, "target", "release", "gwo-keys")


def run(*args):
    return subprocess.run(args, check=True, capture_output=True, text=True).stdout


def blender_positions(path, frames):
    out = run("blender", "-b", "--factory-startup", "--python",
              os.path.join(ROOT, "tests", "blender_import.py"), "--", path, *map(str, frames))
    line = next(l for l in out.splitlines() if l.startswith("GWO_KEYS_RESULT "))
    return json.loads(line[len("GWO_KEYS_RESULT "):])


def check(source, interp, work):
    keys = os.path.join(work, "keys.json")
    recon = os.path.join(work, f"recon_{interp}.bvh")
    run(BIN, "extract", source, "-o", keys)
    run(BIN, "reconstruct", source, "--keys", keys, "--interp", interp, "-o", recon)
    info = json.loads(run(BIN, "info", "--json", recon))
    n = info["frames"]
    frames = [0, n // 2, n - 1]
    theirs = blender_positions(recon, frames)
    if theirs["frames"] != n:
        return f"{source} ({interp}): Blender has {theirs['frames']} frames, gwo-keys {n}"
    worst = 0.0
    for f in frames:
        ours = json.loads(run(BIN, "info", "--json", "--frame", str(f), recon))["positions"]
        scale = 1.0 + max(abs(c) for p in ours.values() for c in p)
        for name, p in theirs["positions"][str(f)].items():
            q = ours[name]
            d = sum((a - b) ** 2 for a, b in zip(p, q)) ** 0.5
            worst = max(worst, d / scale)
            if d > 1e-4 * scale:
                return f"{source} ({interp}) frame {f} joint {name}: Blender {p}, gwo-keys {q}"
    print(f"ok {os.path.basename(source)} ({interp}): {n} frames, worst relative joint offset {worst:.1e}")
    return None


def main():
    if shutil.which("blender") is None:
        if os.environ.get("CI", "").lower() in ("true", "1"):
            print("FAILED blender_check: Blender is not installed and CI=true (.ci/install installs it)")
            return 1
        print("SKIPPED blender_check: Blender is not installed (apt-get install blender)")
        return 0
    if not os.path.exists(BIN):
        print(f"blender_check: build first (cargo build --release); {BIN} is missing")
        return 1
    sources = [os.path.join(ROOT, "fixtures", "wave.bvh")]
    shared = os.path.join(ROOT, "..", "shared", "mocap")
    for clip in ["cmu_131_01_mj_walk_3dsmax.bvh", "bandai_walk_normal_001.bvh"]:
        if os.path.exists(os.path.join(shared, clip)):
            sources.append(os.path.join(shared, clip))
    failures = []
    with tempfile.TemporaryDirectory() as work:
        for source in sources:
            for interp in ["linear", "slerp"]:
                problem = check(source, interp, work)
                if problem:
                    failures.append(problem)
    for f in failures:
        print("FAILED " + f)
    print(f"{2 * len(sources) - len(failures)} passed, {len(failures)} failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
