# The two commands of the README: `make demo` (the main job) and `make test` (the test suite).
# Both create .venv when missing and install what they need; a second run installs nothing.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.armgym-installed

.PHONY: setup test fuzz demo lint clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip

# torch first, pinned to the CPU build that lies on this machine's disk, then armgym with all extras
$(STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install -q torch==2.13.0
	$(BIN)/python -m pip install -q -e '.[all,dev]'
	touch $(STAMP)

setup: $(STAMP)

# the kernels are compiled first, on every core at once (python -m armgym.dynamics.warmup), then
# the tests run in two processes (pytest-xdist); every Ray test in one of them, one after another
test: setup
	$(BIN)/python -m ruff check .
	$(BIN)/python -m armgym.dynamics.warmup
	$(BIN)/python -m pytest -q -n 2 --dist loadgroup

# exploratory fuzzing: random seeds and 1000 examples per property (make test runs a fixed sequence)
fuzz: setup
	HYPOTHESIS_PROFILE=fuzz $(BIN)/python -m pytest -q tests/reliability tests/envs/test_env_inputs.py

demo: setup
	$(BIN)/armgym demo

lint: setup
	$(BIN)/python -m ruff check .

clean:
	rm -rf $(VENV) build dist *.egg-info
