# Every target creates or reuses the virtual environment in $(VENV) and installs what it needs.
VENV ?= .venv
PYTHON ?= python3
# The CPU build of torch; override with e.g. `make test TORCH=torch` for any build your platform offers.
TORCH ?= torch==2.13.0
BIN := $(VENV)/bin
SUITE ?= quick
JOBS ?= 2
# pytest-xdist workers for the tests: one per CPU (each test uses one torch thread). Each worker takes one test at a
# time, the longest first (tests/conftest.py), so that the workers finish together
TEST_JOBS ?= auto
XDIST := -n $(TEST_JOBS) --dist load --maxschedchunk 1

.PHONY: test test-all lint format type bench docs dist clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip

$(VENV)/.installed: pyproject.toml | $(BIN)/python
	$(BIN)/pip install -q "$(TORCH)"
	$(BIN)/pip install -q -e ".[dev,bench]"
	touch $@

test: $(VENV)/.installed
	$(BIN)/python -m pytest -m "not slow" -q --durations=15 $(XDIST)

test-all: $(VENV)/.installed
	$(BIN)/python -m pytest -q $(XDIST)

lint: $(VENV)/.installed
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

format: $(VENV)/.installed
	$(BIN)/ruff check --fix .
	$(BIN)/ruff format .

type: $(VENV)/.installed
	$(BIN)/mypy

bench: $(VENV)/.installed
	$(BIN)/python -m benchmarks.suite --suite $(SUITE) --jobs $(JOBS)

# The docs extra on top of the dev and bench installation (autodoc imports the package and the environments)
$(VENV)/.docs-installed: pyproject.toml | $(VENV)/.installed
	$(BIN)/pip install -q -e ".[docs]"
	touch $@

docs: $(VENV)/.docs-installed
	$(BIN)/sphinx-build -W --keep-going -b html docs docs/_build/html

# The wheel and the sdist in dist/, and the wheel installed into a fresh venv, where both packages must import
dist: $(VENV)/.installed
	rm -rf dist
	$(BIN)/python -m build --no-isolation --outdir dist .
	VENV=$(VENV) bash .ci/check-wheel

clean:
	rm -rf $(VENV) build dist *.egg-info .pytest_cache .ruff_cache .mypy_cache
