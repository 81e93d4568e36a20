"""A worked example of the gwo_keys package (docs/python.md); the tests run it.

    python docs/examples/python_example.py [CLIP] [--plot error.png]

1. Load a clip (by default a CMU walk from ../shared/mocap, else the wave
   fixture) and extract its keys with every joint within 2 cm.
2. Plot the per-frame error of the rebuild, if matplotlib is installed.
3. Key an array of joint positions made with numpy: a point on a helix and
   a pendulum, as a network or AMASS would hand them over.
"""

import argparse
import sys
from pathlib import Path

import numpy as np

import gwo_keys

ROOT = Path(__file__).resolve().parents[2]


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("clip", nargs="?")
    parser.add_argument("--plot", help="write the per-frame error as a picture (needs matplotlib)")
    args = parser.parse_args()
    default = ROOT.parent / "shared" / "mocap" / "cmu_02_01_walk.bvh"
    path = Path(args.clip) if args.clip else default if default.exists() else ROOT / "fixtures" / "wave.bvh"

    # 1. A clip from a file, keyed so that no joint is more than 2 cm off.
    clip = gwo_keys.load(path)
    report = gwo_keys.extract(clip, tolerance="2cm")
    print(f"{path.name}: {clip.frames} frames of {len(clip.joints)} joints ({clip.unit})")
    print(f"  {report.count} keys: {report.keyframes.tolist()}")
    print(f"  joint RMSE {report.position_rmse_cm:.2f} cm, worst {report.frame_error_cm.max():.2f} cm")

    # 2. The per-frame error, as a picture.
    if args.plot:
        try:
            import matplotlib

            matplotlib.use("Agg")
            import matplotlib.pyplot as plt
        except ImportError:
            print("  matplotlib is not installed: no plot")
        else:
            fig, ax = plt.subplots(figsize=(8, 2.5))
            ax.plot(report.frame_error_cm, lw=1)
            ax.vlines(report.keyframes, 0, report.frame_error_cm.max(), colors="tab:orange", lw=0.5)
            ax.set_xlabel("frame")
            ax.set_ylabel("largest joint error (cm)")
            fig.tight_layout()
            fig.savefig(args.plot, dpi=120)
            print(f"  wrote {args.plot}")

    # 3. Positions from anywhere: two points, 4 s at 60 fps, in metres.
    t = np.linspace(0.0, 4.0, 240)
    helix = np.stack([np.cos(2 * t), np.sin(2 * t), 0.2 * t], axis=1)
    pendulum = np.stack([0.5 * np.sin(3 * t), -np.cos(0.3 * np.sin(3 * t)), np.zeros_like(t)], axis=1)
    points = np.stack([helix, pendulum], axis=1)  # [frames, joints, 3]
    keyed = gwo_keys.extract_positions(points, fps=60, tolerance="1cm", method="optimal")
    print(f"points: {keyed.count} keys keep both within {keyed.frame_error_cm.max():.2f} cm")
    return 0


if __name__ == "__main__":
    sys.exit(main())
