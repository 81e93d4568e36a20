#!/usr/bin/env bash
# Runs every cargo-fuzz target in fuzz/ for a short fixed time (default 15 s
# each, FUZZ_SECONDS to change it) on a seed corpus made from fixtures/, and
# fails on the first crash (libFuzzer saves it in fuzz/artifacts/TARGET/),
# or on an input that runs over 2 minutes (a hang, saved as timeout-*).
# Called from .ci/run; needs cargo-fuzz (installed by .ci/install) and the
# release binary (for the seed reports). The machine's toolchain is stable,
# so RUSTC_BOOTSTRAP=1 lets cargo-fuzz pass its sanitizer flags.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${FUZZ_SECONDS:-15}
targets=(load extract keys merge records formats reduce)
bin=${CARGO_TARGET_DIR:-target}/release/gwo-keys
[[ -x $bin ]] || cargo build --release --locked --quiet

seeds=$(mktemp -d)
trap 'rm -rf "$seeds"' EXIT
for t in "${targets[@]}"; do mkdir -p "$seeds/$t"; done
# BVH for the loader and extract: every fixture, good and malformed.
cp fixtures/*.bvh fixtures/bad/*.bvh "$seeds/load/"
cp fixtures/*.bvh fixtures/bad/*.bvh "$seeds/extract/"
# Keys files: reports (whole-pose, per-channel, cubic, ranged) and bare
# arrays for the clips the keys target reads them against.
for clip in single_frame two_frames six_channels repeated_axes; do
  f=fixtures/$clip.bvh
  "$bin" extract "$f" --stable -o "$seeds/keys/$clip.json" 2>/dev/null
  "$bin" extract "$f" --stable --per-channel --ratio 0.3 -o "$seeds/keys/$clip.pc.json" 2>/dev/null || true
  "$bin" extract "$f" --stable --interp cubic -o "$seeds/keys/$clip.cubic.json" 2>/dev/null
done
"$bin" extract fixtures/six_channels.bvh --stable --range 10:40 -o "$seeds/keys/six_channels.range.json" 2>/dev/null
echo '[0, 1]' >"$seeds/keys/array.json"
# JSON Lines of a batch with failures: merge parts and --resume records.
"$bin" extract fixtures/*.bvh fixtures/bad/empty.bvh fixtures/bad/nan_value.bvh --stable \
  -o "$seeds/records/batch.jsonl" 2>/dev/null || true
head -c 300 "$seeds/records/batch.jsonl" >"$seeds/records/cut.jsonl"
cp "$seeds/records/"*.jsonl "$seeds/merge/"
{ head -n 3 "$seeds/records/batch.jsonl"; printf '\xff'; tail -n +4 "$seeds/records/batch.jsonl"; } >"$seeds/merge/two_parts.jsonl"

# ASF/AMC and glTF: a glTF of every kind this project writes, and, beside
# ../shared, the shared pairs and files cut to a few kilobytes.
for f in two_frames six_channels; do
  "$bin" extract "fixtures/$f.bvh" --stable --gltf "$seeds/$f.glb" -o "$seeds/$f.json" 2>/dev/null || true
  if [[ -f $seeds/$f.glb ]]; then
    { printf '\0'; cat "$seeds/$f.glb"; } >"$seeds/formats/$f.glb"
    cp "$seeds/$f.glb" "$seeds/reduce/$f.glb"
  fi
done
if [[ -d ../shared/asfamc ]]; then
  for a in ../shared/asfamc/*.asf; do
    { printf '\1'; cat "$a"; printf '\0'; head -c 3000 "${a%.asf}.amc"; } >"$seeds/formats/$(basename "$a").seed"
  done
fi
if [[ -d ../shared/gltf ]]; then
  { printf '\0'; cat ../shared/gltf/khronos_box_animated.glb; } >"$seeds/formats/box.seed"
  cp ../shared/gltf/khronos_box_animated.glb "$seeds/reduce/box.glb"
fi

log=$seeds/log
start=$SECONDS
for t in "${targets[@]}"; do
  echo "fuzz-smoke: $t for ${seconds} s on $(ls "$seeds/$t" | wc -l) seeds"
  status=0
  RUSTC_BOOTSTRAP=1 cargo fuzz run --release "$t" "$seeds/$t" -- \
    -max_total_time="$seconds" -timeout=120 -rss_limit_mb=2048 -print_final_stats=1 >"$log" 2>&1 || status=$?
  grep -E '^(Done |stat::number_of_executed_units|SUMMARY|==[0-9]+== ?ERROR)|panicked|Test unit written' "$log" || true
  if ((status != 0)); then
    { grep -m1 -A12 'panicked' "$log" || tail -n 30 "$log"; } >&2
    echo "fuzz-smoke: $t failed (exit $status); a crash is saved in fuzz/artifacts/$t/" >&2
    exit 1
  fi
done
echo "fuzz-smoke: ${#targets[@]} targets, no crash, $((SECONDS - start)) s"
