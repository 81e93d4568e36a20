#!/usr/bin/env python3
"""Whether two builds give the same keys: for speed work that must not move a result.

Runs `extract` of both binaries on every clip of ../shared/mocap in the
modes below and compares what each report says of the keys: `keyframes`,
`channel_keys`, `error` and `error_bound`, exactly (timings are ignored).
Prints one line per difference and a count; exits 1 when anything differs.

    git worktree add /tmp/before <rev> && (cd /tmp/before && cargo build --release)
    python3 tools/same_keys.py /tmp/before/target/release/gwo-keys target/release/gwo-keys
    python3 tools/same_keys.py OLD NEW --modes pc,pcs    # a subset
"""

import argparse
import json
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

MOCAP = Path(__file__).resolve().parents[2] / "shared" / "mocap"

MODES = {
    "default": [],
    "pc": ["--per-channel", "--ratio", "0.1"],
    "pcs": ["--per-channel", "--ratio", "0.1", "--interp", "slerp"],
    "pcf": ["--per-channel"],
    "pcc05": ["--per-channel", "--ratio", "0.05", "--metric", "channels"],
    "pcc20": ["--per-channel", "--ratio", "0.2", "--metric", "channels"],
    "tol": ["--tolerance", "1cm"],
    "opt": ["--method", "optimal"],
    "optc": ["--method", "optimal", "--metric", "channels"],
    "sal": ["--method", "salient", "--count", "10", "--metric", "channels"],
}
FIELDS = ["keyframes", "channel_keys", "error", "error_bound"]


def report(binary: str, clip: Path, flags: list, out: Path) -> dict:
    subprocess.run([binary, "extract", str(clip), *flags, "-q", "-o", str(out)], check=True)
    return json.loads(out.read_text())


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("old")
    parser.add_argument("new")
    parser.add_argument("--modes", default=",".join(MODES), help="comma-separated, of: " + ", ".join(MODES))
    opts = parser.parse_args()
    clips = sorted(MOCAP.glob("*.bvh"))
    if not clips:
        sys.exit(f"same_keys: no clips in {MOCAP}")
    modes = opts.modes.split(",")
    differ = runs = 0
    with tempfile.TemporaryDirectory() as tmp:
        for mode in modes:
            for clip in clips:
                outs = [Path(tmp) / f"{side}.json" for side in ("old", "new")]
                # The two sides side by side, one core each.
                with ThreadPoolExecutor(2) as pool:
                    a, b = pool.map(report, [opts.old, opts.new], [clip, clip], [MODES[mode]] * 2, outs)
                runs += 1
                moved = [f for f in FIELDS if a.get(f) != b.get(f)]
                if moved:
                    differ += 1
                    print(f"{mode} {clip.name}: {', '.join(moved)} differ (error {a.get('error')} -> {b.get('error')})")
    print(f"{runs} runs, {differ} differ")
    sys.exit(1 if differ else 0)


if __name__ == "__main__":
    main()
