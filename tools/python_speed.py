#!/usr/bin/env python3
"""The speed of the Python package, side by side (docs/python.md).

Needs the package and bvhio installed (pip install ./crates/gwo-keys-py
bvhio==1.5.4), the release binary, and ../shared/mocap. It prints three
measurements:
1. `gwo_keys.load` of every shared clip, against `bvhio.readAsHierarchy`.
   bvhio is the pure-Python loader installed here, and the faster of the two
   tried (bvhtoolbox needs a separate pass per joint). Best of 3 for
   gwo-keys, one run for bvhio.
2. `gwo_keys.extract(path)` on the dance clip, against the command on the
   same clip: 15 runs of each, interleaved, compared by their medians. The
   command's time includes its process start, as a script's call would.
3. `gwo_keys.extract_many` over ../shared/mocap, against the command's
   batch over the same folder, in frames per second.

    python tools/python_speed.py
"""

import statistics
import subprocess
import sys
import time
from pathlib import Path

import gwo_keys

ROOT = Path(__file__).resolve().parents[1]
BIN = ROOT / "target" / "release" / "gwo-keys"
MOCAP = ROOT.parent / "shared" / "mocap"


def best(fn, runs):
    times = []
    for _ in range(runs):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def main():
    import bvhio

    clips = sorted(MOCAP.glob("*.bvh"))
    print("| clip | frames | gwo_keys.load (ms) | bvhio (ms) | times faster |")
    print("|---|---:|---:|---:|---:|")
    ratios = []
    for clip in clips:
        ours = best(lambda: gwo_keys.load(clip), 3)
        theirs = best(lambda: bvhio.readAsHierarchy(str(clip)), 1)
        frames = gwo_keys.load(clip).frames
        ratios.append(theirs / ours)
        print(f"| {clip.name} | {frames} | {ours * 1e3:.1f} | {theirs * 1e3:.0f} | {theirs / ours:.0f} |")
    print(f"\nload: at least {min(ratios):.0f} times faster than bvhio (median {sorted(ratios)[len(ratios) // 2]:.0f})")

    # Interleaved, medians of 15: this machine's two cores are shared, and a
    # best-of-N of each side apart drifts by tens of percent.
    dance = MOCAP / "cmu_05_02_dance_pirouette.bvh"
    py_times, cli_times = [], []
    for _ in range(15):
        py_times.append(best(lambda: gwo_keys.extract(str(dance)), 1))
        cli_times.append(
            best(lambda: subprocess.run([str(BIN), "extract", str(dance), "--stable"], capture_output=True, check=True), 1)
        )
    py, cli = statistics.median(py_times), statistics.median(cli_times)
    print(f"extract, dance clip (medians of 15): Python {py * 1e3:.0f} ms, the command {cli * 1e3:.0f} ms ({(py / cli - 1) * 100:+.1f}%)")

    frames = sum(gwo_keys.load(c).frames for c in clips)
    many = best(lambda: gwo_keys.extract_many(clips), 3)
    out = Path("/tmp/gwo_keys_speed.jsonl")
    batch = best(
        lambda: subprocess.run([str(BIN), "extract", str(MOCAP), "-r", "-o", str(out), "--stable"], capture_output=True, check=True),
        3,
    )
    out.unlink(missing_ok=True)
    print(
        f"extract_many over {len(clips)} clips ({frames} frames): {frames / many:.0f} frames/s;"
        f" the command's batch: {frames / batch:.0f} frames/s"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
