#!/usr/bin/env bash
# Builds the Blender extension zip with Blender's own extension tool (the one `blender --command extension` runs):
# stages a copy of addon/ plus the shipped presets/*.json in <staging>/presets/ (where shipped_presets_dir() looks
# inside an installed extension), validates the manifest and writes dist/canned_animations-VERSION.zip.
#
#   tools/build_extension.sh [OUTPUT_DIR]     (default: dist)
#   PY=/path/to/python tools/build_extension.sh
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
OUT=${1:-dist}
# Blender's extension CLI ships inside the bpy wheel; found without importing bpy (slow, and it prints).
EXT_TOOL=${EXT_TOOL:-$("$PY" -c 'import glob, importlib.util, os
spec = importlib.util.find_spec("bpy")
found = spec and glob.glob(os.path.join(os.path.dirname(spec.origin), "*/scripts/addons_core/bl_pkg/cli/blender_ext.py"))
print(sorted(found)[-1] if found else "")')}
[ -f "$EXT_TOOL" ] || { echo "Blender's extension tool not found (pip install bpy, or set EXT_TOOL)" >&2; exit 2; }

staging=$(mktemp -d)
trap 'rm -rf "$staging"' EXIT
# The package itself, without caches (the manifest's exclude patterns drop them too; this keeps staging small).
tar -C addon --exclude=__pycache__ --exclude='*.pyc' -cf - . | tar -C "$staging" -xf -
mkdir -p "$staging/presets"
shopt -s nullglob
for preset in presets/*.json; do
    [ "$(basename "$preset")" = schema.json ] && continue
    cp "$preset" "$staging/presets/"
done
mkdir -p "$OUT"
"$PY" "$EXT_TOOL" validate "$staging"
"$PY" "$EXT_TOOL" build --source-dir "$staging" --output-dir "$OUT"
