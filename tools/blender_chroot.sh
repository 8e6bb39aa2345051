#!/usr/bin/env bash
# A real blender *binary* (Debian's current package, 5.x) for the tests that run the scripts the way a pipeline does,
# `blender --background --python blender_scripts/X.py -- ARGS`. This machine's apt has only Blender 3.4, so it lives
# in a minimal Debian chroot; paths are the same inside and out (this repository and /tmp are bound at their own
# paths), so a test passes its usual paths.
#
#   tools/blender_chroot.sh setup             build the chroot once (about 2 minutes, 1.5 GB; needs root)
#   tools/blender_chroot.sh [BLENDER ARGS]    run blender in it, in the current folder
#   tools/blender_chroot.sh --available       exit 0 when it is set up and can run here (root), else 1
#
# ROOT: $CANIM_BLENDER_ROOT, else the folder ../shared/tools/real-blender builds (~/.cache/real-blender), which
# holds the same package. The mirror is the one this machine's apt uses.
set -euo pipefail
ROOT=${CANIM_BLENDER_ROOT:-$HOME/.cache/real-blender}
REPO=$(cd "$(dirname "$0")/.." && pwd)
APT="apt-get -o Acquire::Check-Valid-Until=false -y -qq"

mirror() {
  local m
  m=$(awk '/^URIs:/ {print $2; exit}' /etc/apt/sources.list.d/*.sources 2>/dev/null || true)
  [ -n "$m" ] || m=$(awk '$1 == "deb" {print $2; exit}' /etc/apt/sources.list 2>/dev/null || true)
  echo "${m:-http://deb.debian.org/debian}"
}

case "${1:-}" in
  setup)
    if [ -x "$ROOT/usr/bin/blender" ]; then
      chroot "$ROOT" blender --version 2>/dev/null | head -1
      exit 0
    fi
    command -v debootstrap >/dev/null || { apt-get update -qq && apt-get install -y -qq debootstrap >/dev/null; }
    mkdir -p "$ROOT"
    [ -e "$ROOT/etc/debian_version" ] || debootstrap --variant=minbase sid "$ROOT" "$(mirror)" >/dev/null
    cp /etc/resolv.conf "$ROOT/etc/resolv.conf" 2>/dev/null || true
    unshare --mount --propagation private bash -c '
      mount -t proc proc "$1/proc" && mount --bind /dev "$1/dev"
      chroot "$1" bash -c "$2 update && DEBIAN_FRONTEND=noninteractive $2 install --no-install-recommends \
        blender python3-numpy >/dev/null"' setup "$ROOT" "$APT"
    chroot "$ROOT" blender --version 2>/dev/null | head -1
    ;;
  --available)
    [ "$(id -u)" -eq 0 ] && [ -x "$ROOT/usr/bin/blender" ]
    ;;
  *)
    # A private mount namespace: the binds vanish with the process, whatever way it ends.
    exec unshare --mount --propagation private bash -c '
      root=$1 repo=$2 here=$3; shift 3
      mount -t proc proc "$root/proc" && mount --bind /dev "$root/dev"
      mkdir -p "$root$repo" "$root/tmp" && mount --bind "$repo" "$root$repo" && mount --bind /tmp "$root/tmp"
      exec chroot "$root" bash -c "cd \"\$1\" && shift && exec blender \"\$@\"" blender "$here" "$@"' \
      blender "$ROOT" "$REPO" "$PWD" "$@"
    ;;
esac
