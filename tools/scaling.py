#!/usr/bin/env python3
"""Time and peak memory against clip length, for docs/methods.md.

The clips are CMU 09_12 (../shared/mocap, 1,919 frames of walking forwards,
backwards and sideways) played forwards then backwards until they reach
1,000, 10,000, 100,000 and 1,000,000 frames, written to a temporary folder
(the 1M-frame file is about 750 MB). Each mode runs once under
/usr/bin/time with a time limit; a run past the limit, or killed for memory,
is reported as such rather than left out. The table goes to standard output
as Markdown; per-frame cost is microseconds per frame.

    python3 tools/scaling.py                      # every length, 20-minute limit
    python3 tools/scaling.py --frames 1000,10000 --limit 120

Needs the release binary (cargo build --release, or GWO_KEYS_BIN) and
../shared/mocap. Runs are one at a time; nothing else should be running.
"""

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# GWO_KEYS_BIN: a copy of the binary, so that a rebuild cannot change it mid-run.
BIN = Path(os.environ.get("GWO_KEYS_BIN", ROOT / "target" / "release" / "gwo-keys"))
SOURCE = ROOT.parent / "shared" / "mocap" / "cmu_09_12_navigate_walk_fwd_back_side.bvh"

# The modes of issue 30, each with the flags a user would give it.
MODES = [
    ("default (GWO, joint positions)", []),
    ("--per-channel", ["--per-channel"]),
    ("--tolerance 1cm --max-gap 256", ["--tolerance", "1cm", "--max-gap", "256"]),
    ("--method optimal --max-gap 64", ["--method", "optimal", "--max-gap", "64"]),
]


def write_clip(frames: int, folder: Path) -> Path:
    """The source clip played back and forth to `frames` frames."""
    text = SOURCE.read_text()
    head, motion = text.split("MOTION", 1)
    lines = motion.strip().splitlines()
    frame_time = lines[1]
    # Frame 0 is left out: CMU clips often open on a T-pose.
    rows = lines[3:]
    # Forwards, then backwards without repeating the turning frames.
    cycle = rows + rows[-2:0:-1]
    path = folder / f"walk_{frames}.bvh"
    with path.open("w") as out:
        out.write(head)
        out.write(f"MOTION\nFrames: {frames}\n{frame_time}\n")
        for n in range(frames):
            out.write(cycle[n % len(cycle)])
            out.write("\n")
    return path


def run(args: list, limit: float):
    """(seconds, peak MB, note) of one run."""
    with tempfile.NamedTemporaryFile(suffix=".time") as t:
        cmd = ["/usr/bin/time", "-f", "%e %M", "-o", t.name, str(BIN), *args]
        try:
            proc = subprocess.run(cmd, capture_output=True, timeout=limit)
        except subprocess.TimeoutExpired:
            return None, None, f"over {limit:.0f} s"
        fields = Path(t.name).read_text().split()[-2:]
    if proc.returncode != 0:
        err = proc.stderr.decode(errors="replace").strip().splitlines()
        return None, None, f"exit {proc.returncode}: {err[-1] if err else ''}"
    return float(fields[0]), int(fields[1]) / 1024, ""


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", default="1000,10000,100000,1000000")
    parser.add_argument("--limit", type=float, default=1200, help="seconds per run")
    opts = parser.parse_args()
    if not SOURCE.exists():
        sys.exit(f"scaling: {SOURCE} is absent (../shared/mocap is needed)")
    if not BIN.exists():
        sys.exit(f"scaling: {BIN} is absent (cargo build --release)")
    lengths = [int(f) for f in opts.frames.split(",")]
    print("| mode | frames | time (s) | per frame (µs) | peak memory (MB) |")
    print("|---|---:|---:|---:|---:|")
    with tempfile.TemporaryDirectory() as tmp:
        for frames in lengths:
            clip = write_clip(frames, Path(tmp))
            for name, flags in MODES:
                out = Path(tmp) / "keys.json"
                secs, mb, note = run(["extract", str(clip), *flags, "-q", "-o", str(out)], opts.limit)
                if secs is None:
                    print(f"| {name} | {frames:,} | {note} | | |")
                else:
                    print(f"| {name} | {frames:,} | {secs:.2f} | {secs / frames * 1e6:.0f} | {mb:.0f} |")
                sys.stdout.flush()
            os.remove(clip)


if __name__ == "__main__":
    main()
