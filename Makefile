# Canned Animations — the two commands are `make demo` and `make test`; each sets up what it needs.
PYTHON ?= python3.11
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
BPY_SCRIPTS := $(VENV)/lib/python3.11/site-packages/bpy/5.0/scripts
EXT_TOOL := $(BPY_SCRIPTS)/addons_core/bl_pkg/cli/blender_ext.py

.PHONY: demo test test-core test-blender test-compat lint format bench extension clean

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[test,blender,plots,dev]'
	touch $(STAMP)

demo: $(STAMP)
	$(PY) blender_scripts/demo.py --out-dir out

test: $(STAMP)
	$(PY) -m ruff check .
	$(PY) -m ruff format --check .
	$(PY) -m pytest -q

test-core: $(STAMP)
	$(PY) -m pytest -q tests/core

lint: $(STAMP)
	$(PY) -m ruff check .
	$(PY) -m ruff format --check .

format: $(STAMP)
	$(PY) -m ruff format .
	$(PY) -m ruff check --fix .

bench: $(STAMP)
	$(PY) benchmarks/bench_curves.py
	$(PY) benchmarks/bench_rotations.py

clean:
	rm -rf out dist build *.egg-info
