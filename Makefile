# Every target sets itself up: a fresh clone needs nothing but python3 (>= 3.11).
# The environment comes from the lock (requirements/dev.txt, with hashes; docs/install.md):
# `make lock` regenerates it from pyproject.toml, `make test-latest` tries the newest
# versions pyproject.toml allows in a separate venv.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
LOCK := requirements/dev.txt
UV := $(BIN)/uv
STAMP := $(VENV)/.installed
LATEST := .venv-latest
LOCK_FLAGS ?=
export MUJOCO_GL ?= egl
export UV_PYTHON_DOWNLOADS := never

.PHONY: install lock test-latest test lint bench demo docs clean external lock-external test-external

# uv itself comes from the lock, checked against its hashes.
$(UV):
	$(PYTHON) -m venv $(VENV)
	awk '/^uv==/{p=1} p{print} p&&!/\\$$/{exit}' $(LOCK) > $(VENV)/uv-requirement.txt
	$(BIN)/python -m pip install --quiet --require-hashes -r $(VENV)/uv-requirement.txt

# Exactly the lock (removes what it does not list), then ocgp itself, editable.
$(STAMP): $(UV) $(LOCK) pyproject.toml
	$(UV) pip sync --quiet --python $(BIN)/python --require-hashes $(LOCK)
	$(UV) pip install --quiet --python $(BIN)/python --no-deps --no-build-isolation -e .
	touch $(STAMP)

install: $(STAMP)

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/lint-imports
	$(BIN)/mypy

# The suite in .venv, then the external worlds' tests in .venv-external (docs/external.md).
test: $(STAMP) lint
	$(BIN)/python -m pytest -n 2 -q
	$(MAKE) --no-print-directory test-external

bench: $(STAMP)
	$(BIN)/python benchmarks/gp_online.py
	$(BIN)/python benchmarks/gp_stream.py
	$(BIN)/python benchmarks/gp_locality.py
	$(BIN)/python benchmarks/multi_output.py
	$(BIN)/python benchmarks/sim_step.py
	$(BIN)/python benchmarks/arm_step.py
	$(BIN)/python benchmarks/planner_decision.py
	$(BIN)/python benchmarks/planner_scaling.py
	$(BIN)/python benchmarks/push_decision.py
	$(BIN)/python benchmarks/fs_episode.py
	$(BIN)/python benchmarks/fit_speed.py
	$(BIN)/python benchmarks/camera_fit.py

lock: $(UV)
	$(UV) pip compile --quiet pyproject.toml --extra dev --universal --python-version 3.11 \
		--generate-hashes -c requirements/constraints.txt $(LOCK_FLAGS) -o $(LOCK)

# The external environment (docs/external.md): Meta-World and gymnasium-robotics under the
# MuJoCo they pin (3.3.0), beside ocgp's light core, in .venv-external from its own lock.
EXT_VENV := .venv-external
EXT_BIN := $(EXT_VENV)/bin
EXT_LOCK := requirements/external.txt
EXT_UV := $(EXT_BIN)/uv
EXT_STAMP := $(EXT_VENV)/.installed

$(EXT_UV):
	$(PYTHON) -m venv $(EXT_VENV)
	awk '/^uv==/{p=1} p{print} p&&!/\\$$/{exit}' $(EXT_LOCK) > $(EXT_VENV)/uv-requirement.txt
	$(EXT_BIN)/python -m pip install --quiet --require-hashes -r $(EXT_VENV)/uv-requirement.txt

$(EXT_STAMP): $(EXT_UV) $(EXT_LOCK) pyproject.toml
	$(EXT_UV) pip sync --quiet --python $(EXT_BIN)/python --require-hashes $(EXT_LOCK)
	$(EXT_UV) pip install --quiet --python $(EXT_BIN)/python --no-deps --no-build-isolation -e .
	touch $(EXT_STAMP)

external: $(EXT_STAMP)

# Regenerates requirements/external.txt from pyproject.toml's core and requirements/external.in.
lock-external: $(UV)
	$(UV) pip compile --quiet pyproject.toml requirements/external.in --universal \
		--python-version 3.11 --generate-hashes $(LOCK_FLAGS) -o $(EXT_LOCK)

# The adapters' tests (tests/external) in the external environment, one process.
test-external: $(EXT_STAMP)
	OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 $(EXT_BIN)/python -m pytest -q -p no:cacheprovider tests/external

# The newest versions pyproject.toml allows, in their own venv: drift seen before users meet it.
test-latest:
	rm -rf $(LATEST)
	$(PYTHON) -m venv $(LATEST)
	$(LATEST)/bin/python -m pip install --quiet uv
	$(LATEST)/bin/uv pip install --quiet --python $(LATEST)/bin/python --upgrade -e ".[dev]"
	$(LATEST)/bin/uv pip list --python $(LATEST)/bin/python | grep -i -E '^(numpy|scipy|mujoco|mypy) '
	$(LATEST)/bin/ruff check src tests benchmarks
	$(LATEST)/bin/lint-imports
	$(LATEST)/bin/mypy
	$(LATEST)/bin/python -m pytest -n 2 -q

demo: $(STAMP)
	$(BIN)/ocgp demo

# The docs site into site/ (open site/index.html from disk): the API reference from the
# docstrings, the tutorials executed; any warning, broken link or failing tutorial fails it.
docs: $(STAMP)
	MPLBACKEND=Agg NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict

clean:
	rm -rf $(VENV) $(LATEST) $(EXT_VENV) site build dist *.egg-info src/*.egg-info .pytest_cache .ruff_cache
