# Every target sets itself up: a fresh clone needs nothing but python3 (>= 3.11).
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
export MUJOCO_GL ?= egl

.PHONY: install test lint bench demo clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[dev]"
	touch $(STAMP)

install: $(STAMP)

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/lint-imports
	$(BIN)/mypy

test: $(STAMP) lint
	$(BIN)/python -m pytest -n 2 -q

bench: $(STAMP)
	$(BIN)/python benchmarks/gp_online.py
	$(BIN)/python benchmarks/gp_stream.py
	$(BIN)/python benchmarks/gp_locality.py
	$(BIN)/python benchmarks/sim_step.py
	$(BIN)/python benchmarks/arm_step.py
	$(BIN)/python benchmarks/planner_decision.py
	$(BIN)/python benchmarks/planner_scaling.py
	$(BIN)/python benchmarks/fs_episode.py

demo: $(STAMP)
	$(BIN)/ocgp demo

clean:
	rm -rf $(VENV) build *.egg-info src/*.egg-info .pytest_cache .ruff_cache
