# surena-sim: set-up, demo, tests, benchmarks, lint. Everything runs inside .venv.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
export MUJOCO_GL ?= egl
export PYOPENGL_PLATFORM ?= egl
# test processes (pytest-xdist): one per core by default; PYTEST_WORKERS=0 runs in this process
PYTEST_WORKERS ?= auto
PYTEST_PARALLEL := $(if $(filter 0,$(PYTEST_WORKERS)),,-n $(PYTEST_WORKERS) --dist worksteal)

.PHONY: install demo test test-fast bench lint docs compare clean

install: $(STAMP)

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[dev]"
	touch $(STAMP)

demo: install
	$(BIN)/surena-sim run paper-rock --video --out runs/demo

test: install
	$(BIN)/python -m pytest -q $(PYTEST_PARALLEL)

test-fast: install
	$(BIN)/python -m pytest -q $(PYTEST_PARALLEL) -m "not slow"

bench: install
	$(BIN)/surena-sim bench --json runs/bench.json

lint: install
	$(BIN)/ruff check surena_sim controllers tests examples
	$(BIN)/ruff format --check surena_sim controllers tests examples

docs: install
	$(BIN)/python -m surena_sim.docs_maps

compare: install
	$(BIN)/python -m surena_sim.compare

clean:
	rm -rf $(VENV) build dist *.egg-info runs
