#!/usr/bin/env bash
# Packs the Blender add-on (blender/gwo_keys) as the zip Blender installs from:
#   tools/blender-addon-zip.sh [OUT.zip]     (default target/gwo_keys_blender.zip)
set -euo pipefail
cd "$(dirname "$0")/.."
out=$(realpath -m "${1:-target/gwo_keys_blender.zip}")
mkdir -p "$(dirname "$out")"
rm -f "$out"
# Python's zipfile, so no zip binary is needed; no __pycache__ inside.
python3 - "$out" <<'PY'
import os, sys, zipfile
with zipfile.ZipFile(sys.argv[1], "w", zipfile.ZIP_DEFLATED) as z:
    for name in sorted(os.listdir("blender/gwo_keys")):
        if name.endswith(".py"):
            z.write(os.path.join("blender/gwo_keys", name), f"gwo_keys/{name}")
PY
echo "$out"
