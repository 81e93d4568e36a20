#!/usr/bin/env bash
# Blender's F-curve decimate against gwo-keys at equal stored key points, every
# side played and sampled by Blender (tools/blender_peer.py), over a folder:
#   tools/blender-peer.sh [FOLDER] [RATIOS]   (default ../shared/mocap, 0.05,0.1,0.2)
# Needs Blender 3.4, Xvfb and jq, and a release build (or GWO_KEYS_BIN=path). Writes target/peer/peer.jsonl
# and prints the table, then how often gwo-keys' best mode beats decimate.
set -euo pipefail
cd "$(dirname "$0")/.."
folder=${1:-../shared/mocap}
ratios=${2:-0.05,0.1,0.2}
work=target/peer
mkdir -p "$work"
bin=$(realpath "${GWO_KEYS_BIN:-target/release/gwo-keys}")
zip=$(tools/blender-addon-zip.sh "$work/gwo_keys_blender.zip")
out=$work/peer.jsonl
: >"$out"
export BLENDER_USER_SCRIPTS=$PWD/$work/scripts BLENDER_USER_CONFIG=$PWD/$work/config
for clip in "$folder"/*.bvh; do
  xvfb-run -a blender --factory-startup -noaudio --python tools/blender_peer.py -- \
    "$zip" "$bin" "$(realpath "$clip")" "$PWD/$work" "$ratios" 2>&1 |
    sed -n 's/^GWO_KEYS_PEER //p' >>"$out"
done
jq -rs '
  group_by([.clip, .ratio])[] |
  (map(select(.side == "blender-decimate"))[0]) as $d |
  (map(select(.side != "blender-decimate" and .rmse_cm != null)) | min_by(.rmse_cm)) as $b |
  [$d.clip, $d.ratio, $d.points,
   ($d.rmse_cm * 1000 | round / 1000), ($d.worst_cm * 100 | round / 100), ($d.seconds * 100 | round / 100),
   (map(select(.side != "blender-decimate")) | map(.rmse_cm * 1000 | round / 1000 | tostring) | join(" / ")),
   ($b.side | sub("gwo-keys "; "")), ($b.rmse_cm * 1000 | round / 1000), ($b.worst_cm * 100 | round / 100),
   (if $b.rmse_cm < $d.rmse_cm then "yes" else "no" end),
   (if $b.worst_cm < $d.worst_cm then "yes" else "no" end)] | @tsv' "$out" |
  awk -F'\t' 'BEGIN {
      print "| clip | ratio | key points | decimate RMSE cm | worst cm | s | gwo-keys RMSE cm: whole linear / whole cubic / per-channel linear / per-channel cubic | best | RMSE cm | worst cm | lower RMSE | lower worst |"
      print "|---|---:|---:|---:|---:|---:|---|---|---:|---:|---|---|" }
    { printf "| %s |", $1; for (i = 2; i <= NF; i++) printf " %s |", $i; print ""
      n++; if ($11 == "yes") r++; if ($12 == "yes") w++ }
    END { printf "\ngwo-keys best mode: lower RMSE in %d of %d cases, lower worst in %d of %d\n", r, n, w, n }'
