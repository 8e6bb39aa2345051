#!/usr/bin/env bash
# Installs the independent readers the export read-back tests use: assimp (Debian assimp-utils) and Khronos
# gltf-validator (npm, into a local folder, not global). Idempotent: does nothing when both are already there.
#   CANIM_TOOLS_DIR  where the npm package goes (default: .venv/tools, already git- and ruff-ignored)
set -euo pipefail
cd "$(dirname "$0")/.."
TOOLS_DIR=${CANIM_TOOLS_DIR:-.venv/tools}
GLTF_VALIDATOR_VERSION=${GLTF_VALIDATOR_VERSION:-2.0.0-dev.3.10}

if command -v assimp >/dev/null 2>&1; then
  echo "install_tools: assimp present ($(command -v assimp))"
else
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  echo "install_tools: installing assimp-utils (apt-get)"
  # try the package lists as they are first; on a fresh machine they are absent or stale, so update and retry
  install() { DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends assimp-utils >/dev/null; }
  install 2>/dev/null || { $SUDO apt-get update -qq && install; }
  command -v assimp >/dev/null
fi

if [ -f "$TOOLS_DIR/node_modules/gltf-validator/package.json" ]; then
  echo "install_tools: gltf-validator present ($TOOLS_DIR)"
else
  command -v npm >/dev/null || { echo "install_tools: npm not found (needs Node.js)" >&2; exit 1; }
  echo "install_tools: installing gltf-validator@$GLTF_VALIDATOR_VERSION (npm, $TOOLS_DIR)"
  mkdir -p "$TOOLS_DIR"
  npm install --prefix "$TOOLS_DIR" --no-save --no-audit --no-fund --loglevel=error \
    "gltf-validator@$GLTF_VALIDATOR_VERSION" >/dev/null
  node -e "require(process.argv[1])" "$(cd "$TOOLS_DIR" && pwd)/node_modules/gltf-validator"
fi

# A real blender binary (Debian's 5.x in a chroot: this apt has 3.4) for the tests of
# `blender --background --python blender_scripts/X.py -- ARGS`; needs root (chroot, mount).
if [ "$(id -u)" -eq 0 ]; then
  echo "install_tools: blender binary: $(tools/blender_chroot.sh setup)"
else
  echo "install_tools: not root: no blender binary chroot (tests/blender/test_blender_binary.py will skip)"
fi
