# Canned Animations. The two commands are `make demo` (bake every preset to .blend/.fbx/.glb/.csv, plots, previews)
# and `make test`; each creates .venv and installs what it needs.
PYTHON ?= python3.11
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
TOOLS_STAMP := $(VENV)/.tools-installed

.PHONY: demo test test-core test-blender test-compat tools lint format bench extension presets clean

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[test,blender,plots,dev]'
	touch $(STAMP)

# assimp (Debian assimp-utils) and Khronos gltf-validator (npm): the independent readers of our exports.
$(TOOLS_STAMP): .ci/install_tools.sh | $(STAMP)
	.ci/install_tools.sh
	touch $(TOOLS_STAMP)

tools: $(TOOLS_STAMP)

demo: $(STAMP)
	$(PY) blender_scripts/demo.py --out-dir out

test: $(STAMP) $(TOOLS_STAMP)
	$(PY) -m ruff check .
	$(PY) -m ruff format --check .
	$(PY) -m pytest -q

test-core: $(STAMP)
	$(PY) -m pytest -q tests/core

test-blender: $(STAMP) $(TOOLS_STAMP)
	$(PY) -m pytest -q tests/blender

# The Blender-side tests again under the 4.2 LTS and 4.5 LTS bpy wheels (their own venvs).
test-compat: $(STAMP)
	tools/compat_env.sh

lint: $(STAMP)
	$(PY) -m ruff check .
	$(PY) -m ruff format --check .

format: $(STAMP)
	$(PY) -m ruff format .
	$(PY) -m ruff check --fix .

bench: $(STAMP)
	$(PY) benchmarks/bench_curves.py
	$(PY) benchmarks/bench_rotations.py
	$(PY) benchmarks/bench_bake.py
	$(PY) benchmarks/bench_export.py
	$(PY) benchmarks/bench_apply.py
	$(PY) benchmarks/bench_library_live.py
	$(PY) benchmarks/bench_library.py
	$(PY) benchmarks/bench_live.py
	$(PY) benchmarks/bench_path.py
	$(PY) benchmarks/bench_tangents.py
	$(PY) benchmarks/bench_fcurves.py
	$(PY) benchmarks/bench_from_action.py
	$(PY) benchmarks/bench_timeline.py

# dist/canned_animations-<version>.zip, built and validated by Blender's own extension tool.
extension: $(STAMP)
	tools/build_extension.sh dist

presets: $(STAMP)
	$(PY) blender_scripts/make_presets.py
	$(PY) blender_scripts/make_library_docs.py

clean:
	rm -rf out dist build *.egg-info
