#!/usr/bin/env python3
"""gwo-keys reduce side by side with gltf-transform resample and gltfpack.

Inputs: every frame of each clip in ../shared/mocap exported as .glb by
`gwo-keys export --all-frames`, and the animated files in ../shared/gltf.
Peers: `gltf-transform resample` at its default tolerance (1e-4) and at
1e-3, and `gltfpack` with its defaults. The peers' versions are pinned in
tests/js/package-lock.json.

Every output, the peers' and ours, is measured the same way, by
`gwo-keys reduce ORIGINAL --measure OUTPUT`. That samples both at the
original's frames, matches every joint and end point by name, and gives the
joint RMSE and the worst displacement in cm, with the sampler keys and the
bytes of the key times and values. For each peer output and each animation,
gwo-keys is run twice on that animation alone:
- at equal keys: `--count` set so its sampler keys equal the peer's;
- at equal worst error: `--tolerance` set to the peer's worst error,
  reporting keys and bytes (with 16-bit rotations too, as gltfpack stores
  rotations in 16 bits).

Prints a Markdown table (one row per file and peer; a file's animations
pooled: keys and bytes summed, RMSE pooled over frames, worst the largest).

    tools/gltf_peers.py [--quick] [--shared ../shared] > table.md
"""

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BIN = os.path.join(ROOT, "target", "release", "gwo-keys")
NODE_BIN = os.path.join(ROOT, "tests", "js", "node_modules", ".bin")


class Failed(Exception):
    pass


def run(args):
    done = subprocess.run(args, capture_output=True, text=True)
    if done.returncode != 0:
        raise Failed(f"{' '.join(args)}: {done.stderr.strip()}")
    return done.stdout


def lines(args):
    return [json.loads(l) for l in run(args).splitlines() if l.strip()]


def measure(original, other):
    return lines([BIN, "reduce", original, "--measure", other])


def reduce_one(original, index, out, flags):
    found = lines([BIN, "reduce", original, "-o", out, "--animation", str(index)] + flags)
    return found[index]


def pooled(rows):
    """Keys, bytes, RMSE (pooled over frames) and worst of a file's animations."""
    frames = sum(r["frames"] for r in rows)
    rmse = math.sqrt(sum(r["frames"] * r["rmse_cm"] ** 2 for r in rows) / max(frames, 1))
    return {
        "keys": sum(r["keys_after"] for r in rows),
        "bytes": sum(r["bytes_after"] for r in rows),
        "rmse": rmse,
        "worst": max(r["worst_cm"] for r in rows),
    }


def peers(src, work):
    stem = os.path.splitext(os.path.basename(src))[0]
    out = {}
    for tol in ["0.0001", "0.001"]:
        p = os.path.join(work, f"{stem}.gt{tol}.glb")
        run([os.path.join(NODE_BIN, "gltf-transform"), "resample", src, p, "--tolerance", tol])
        out[f"gltf-transform resample {tol}"] = p
    p = os.path.join(work, f"{stem}.gltfpack.glb")
    run([os.path.join(NODE_BIN, "gltfpack"), "-i", src, "-o", p])
    out["gltfpack"] = p
    return out


def compare(src, work):
    """Rows for one file: per peer, the peer's figures and ours at equal keys and worst."""
    ours_out = os.path.join(work, "ours.glb")
    # Keys gwo-keys keeps outside the tracks it rewrites (a moving scale, two end keys of a
    # constant track), per animation: they do not depend on the target.
    base = lines([BIN, "reduce", src, "-o", ours_out])
    outside = [b["keys_after"] - b["rewritten_keys_after"] for b in base]
    least = [o + 2 * b["tracks_rewritten"] for o, b in zip(outside, base)]
    rows = []
    for name, path in peers(src, work).items():
        row_label = name
        capped = set()
        try:
            theirs = measure(src, path)
        except Failed as e:
            # gltfpack renames and merges nodes that have no name: nothing to match them by.
            rows.append({"peer": name, "failed": str(e).split(": error: ")[-1]})
            continue
        at_keys, at_worst, at_worst16 = [], [], []
        for a, m in enumerate(theirs):
            k = m["keys_after"] - outside[a]
            tracks = base[a]["tracks_rewritten"]
            # A peer that resamples to more frames than the file has keys: ours keeps every frame.
            most = base[a]["frames"] * tracks
            if tracks > 0 and k > most:
                k = most
                capped.add("*")
            # A peer that drops tracks (gltfpack leaves out those at the rest pose): ours keeps
            # every track with at least two keys, so it stores more keys here.
            if tracks > 0 and k < 2 * tracks:
                k = 2 * tracks
                capped.add("+")
            if tracks > 0:
                reduce_one(src, a, ours_out, ["--count", str(k)])
                at_keys.append(measure(src, ours_out)[a])
            else:
                # Nothing gwo-keys would rewrite: the animation as it is.
                at_keys.append(measure(src, src)[a])
            t = f"{max(m['worst_cm'], 1e-6):.6f}cm"
            reduce_one(src, a, ours_out, ["--tolerance", t])
            at_worst.append(measure(src, ours_out)[a])
            reduce_one(src, a, ours_out, ["--tolerance", t, "--rotation-bits", "16"])
            at_worst16.append(measure(src, ours_out)[a])
        row = {"peer": name + "".join(f" {c}" for c in sorted(capped)), "theirs": pooled(theirs)}
        row["keys"] = pooled(at_keys)
        row["worst"] = pooled(at_worst)
        row["worst16"] = pooled(at_worst16)
        rows.append(row)
    return rows


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--shared", default=os.path.join(ROOT, "..", "shared"))
    parser.add_argument("--quick", action="store_true", help="two files only")
    parser.add_argument("--from", dest="start", help="begin at this input (a file name), to finish a run")
    args = parser.parse_args()
    if not os.path.exists(BIN):
        run(["cargo", "build", "--release", "--manifest-path", os.path.join(ROOT, "Cargo.toml")])
    if not os.path.exists(os.path.join(NODE_BIN, "gltfpack")):
        run(["npm", "ci", "--prefix", os.path.join(ROOT, "tests", "js")])
    mocap = os.path.join(args.shared, "mocap")
    gltf = os.path.join(args.shared, "gltf")
    clips = sorted(f for f in os.listdir(mocap) if f.endswith(".bvh"))
    files = sorted(f for f in os.listdir(gltf) if f.endswith(".glb"))
    if args.quick:
        clips, files = clips[4:5], files[2:3]
    versions = {
        "gltf-transform": run([os.path.join(NODE_BIN, "gltf-transform"), "--version"]).strip(),
        "gltfpack": run([os.path.join(NODE_BIN, "gltfpack"), "-v"]).split("\n")[0].strip(),
        "gwo-keys": run([BIN, "--version"]).strip(),
    }
    print(f"<!-- {json.dumps(versions)} -->")
    print("| file | peer | peer keys | RMSE / worst (cm) | gwo-keys at equal keys: RMSE / worst (cm) |"
          " peer bytes | gwo-keys at equal worst: keys, bytes (16-bit rotations) |")
    print("|---|---|---:|---:|---:|---:|---:|")
    wins = {"keys": 0, "worst": 0, "bytes": 0, "rows": 0}
    with tempfile.TemporaryDirectory() as work:
        sources = []
        for c in clips:
            if args.start and args.start in files:
                break
            glb = os.path.join(work, c.replace(".bvh", ".glb"))
            run([BIN, "export", os.path.join(mocap, c), "--all-frames", "-o", glb])
            sources.append((c, glb))
        sources += [(f, os.path.join(gltf, f)) for f in files]
        if args.start:
            names = [label for label, _ in sources]
            sources = sources[names.index(args.start):]
        for label, src in sources:
            for row in compare(src, work):
                if "failed" in row:
                    print(f"| {label} | {row['peer']} | not measured: {row['failed']} | | | | |")
                    continue
                t, k, w, w16 = row["theirs"], row["keys"], row["worst"], row["worst16"]
                wins["rows"] += 1
                if k["rmse"] < t["rmse"] and k["worst"] < t["worst"]:
                    wins["keys"] += 1
                if w["bytes"] < t["bytes"] or w16["bytes"] < t["bytes"]:
                    wins["bytes"] += 1
                keys = f"{k['rmse']:.3f} / {k['worst']:.3f}"
                print(
                    f"| {label} | {row['peer']} | {t['keys']} | {t['rmse']:.3f} / {t['worst']:.3f} | {keys} |"
                    f" {t['bytes']} | {w['keys']}, {w['bytes']} ({w16['bytes']}) |"
                )
                sys.stdout.flush()
    print()
    print(r"\* the peer stores more keys than the file has frames; gwo-keys keeps at most every frame.")
    print()
    print(r"\+ the peer drops tracks that hold the rest pose; gwo-keys keeps every track, so it stores more keys.")
    print()
    print(
        f"At equal keys gwo-keys has the lower RMSE and the lower worst error in {wins['keys']} of"
        f" {wins['rows']} rows; at equal worst error it takes fewer bytes in {wins['bytes']} of {wins['rows']}."
    )


if __name__ == "__main__":
    main()
