#!/usr/bin/env bash
# Creates .venv-bpy42 and .venv-bpy45 (the 4.2 and 4.5 LTS bpy wheels) and runs tests/blender in each, so the
# slotted/legacy action code in addon/blender/compat.py is exercised on every Blender line we support.
#
#   tools/compat_env.sh            # create/refresh both venvs, run the tests in each
#   tools/compat_env.sh 45         # only one of them
#   SKIP_INSTALL=1 tools/compat_env.sh   # reuse existing venvs, just run the tests
#
# Exit status: non-zero if any venv failed to install or any test run failed.
set -uo pipefail

cd "$(dirname "$0")/.."
PYTHON="${PYTHON:-python3.11}"

# Wheel line -> pip spec. numpy pins: the 4.2 wheel is built against numpy 1.x (its own requirement says so);
# 4.5 accepts numpy 1.26+, pinned below 2 too so both legacy lines run the numpy the 5.0 venv uses.
declare -A BPY_SPEC=([42]='bpy==4.2.*' [45]='bpy==4.5.*')
declare -A NUMPY_SPEC=([42]='numpy>=1.24,<2' [45]='numpy>=1.24,<2')

lines=("$@")
[ ${#lines[@]} -eq 0 ] && lines=(42 45)

status=0
summary=()
for line in "${lines[@]}"; do
    if [ -z "${BPY_SPEC[$line]:-}" ]; then
        echo "unknown line '$line' (use 42 or 45)" >&2
        exit 2
    fi
    venv=".venv-bpy$line"
    py="$venv/bin/python"
    if [ -z "${SKIP_INSTALL:-}" ]; then
        echo "=== $venv: installing ${BPY_SPEC[$line]} ==="
        test -x "$py" || "$PYTHON" -m venv "$venv" || { status=1; summary+=("$venv: venv failed"); continue; }
        # Keep the venv out of git whatever the repository's .gitignore says (what Python 3.13+ venv does itself).
        echo "*" >"$venv/.gitignore"
        "$py" -m pip install -q --upgrade pip &&
            "$py" -m pip install -q "${BPY_SPEC[$line]}" "${NUMPY_SPEC[$line]}" -e '.[test,plots]' ||
            { status=1; summary+=("$venv: install failed"); continue; }
    fi
    version=$("$py" -c 'import bpy; print(bpy.app.version_string)' 2>/dev/null || echo "?")
    echo "=== $venv: Blender $version, pytest tests/blender ==="
    if "$py" -m pytest -q tests/blender; then
        summary+=("$venv (Blender $version): passed")
    else
        status=1
        summary+=("$venv (Blender $version): FAILED")
    fi
done

echo "=== compat summary ==="
printf '%s\n' "${summary[@]}"
exit $status
