#!/usr/bin/env bash
# Re-vendors three.js into assets/vendor/three from tests/js/node_modules.
#
# After bumping "three" in tests/js/package.json:
#     (cd tests/js && npm install)     # updates package-lock.json too
#     tools/update-three.sh            # rewrites assets/vendor/three
#     git add tests/js/package.json tests/js/package-lock.json assets/vendor/three
# `tools/update-three.sh --check` rebuilds into a temporary folder and fails if
# the committed files differ (they must come from the locked versions).
#
# three stopped shipping minified builds in r186, so each file is minified here
# with the terser pinned in tests/js/package.json, as three's own build did
# (rollup + terser). A release that still ships build/*.min.js is copied as is.
# In the minified module, the import of './three.core.js' is renamed to
# './three.core.min.js' so the two files also work side by side from a folder.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
pkg=$root/tests/js/node_modules/three
terser=$root/tests/js/node_modules/.bin/terser
dest=$root/assets/vendor/three

check=0
case ${1-} in
  --check) check=1 ;;
  "") ;;
  *) echo "usage: $0 [--check]" >&2; exit 2 ;;
esac

[[ -f $pkg/package.json && -x $terser ]] ||
  { echo "update-three: run (cd tests/js && npm ci) first" >&2; exit 1; }
version=$(node -p "require('$pkg/package.json').version")
pinned=$(node -p "require('$root/tests/js/package.json').devDependencies.three")
[[ $version == "$pinned" ]] ||
  { echo "update-three: node_modules has three $version, package.json pins $pinned; run npm ci" >&2; exit 1; }

out=$dest
if ((check)); then
  out=$(mktemp -d)
  trap 'rm -rf "$out"' EXIT
fi
mkdir -p "$out"

# minify SOURCE (relative to the package) TARGET (file name in $out)
minify() {
  local src=$pkg/$1 target=$out/$2 shipped=$pkg/${1%.js}.min.js
  if [[ -f $shipped ]]; then
    cp "$shipped" "$target"
  else
    "$terser" "$src" --module --ecma 2020 --compress --mangle \
      --comments '/@license/' --output "$target"
  fi
}

minify build/three.core.js three.core.min.js
minify build/three.module.js three.module.min.js
sed -i 's#"\./three\.core\.js"#"./three.core.min.js"#g' "$out/three.module.min.js"
minify examples/jsm/controls/OrbitControls.js OrbitControls.min.js
cp "$pkg/LICENSE" "$out/LICENSE"
terser_version=$(node -p "require('$root/tests/js/node_modules/terser/package.json').version")
printf 'three %s\nterser %s\n' "$version" "$terser_version" >"$out/VERSION"

# Every cross-file import the page must resolve; anything new fails loudly.
imports=$(grep -ho 'from"[^"]*"' "$out"/*.min.js | sort -u | tr '\n' ' ')
[[ $imports == 'from"./three.core.min.js" from"three" ' ]] ||
  { echo "update-three: unexpected imports: $imports" >&2; exit 1; }
# Text that would end or confuse an inline <script> element.
if grep -lE '</script|<!--' "$out"/*.min.js; then
  echo "update-three: a file above cannot be inlined in <script> as is" >&2; exit 1
fi

if ((check)); then
  for f in three.core.min.js three.module.min.js OrbitControls.min.js LICENSE VERSION; do
    cmp -s "$out/$f" "$dest/$f" ||
      { echo "update-three: assets/vendor/three/$f differs from three $version (run tools/update-three.sh)" >&2; exit 1; }
  done
  echo "update-three: assets/vendor/three matches three $version"
else
  ls -l "$dest"
fi
