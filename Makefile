# uwsnake: two commands set everything up on a fresh machine (see README.md).
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
.PHONY: demo test test-fast bench lint format clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[dev]"
	$(BIN)/python -m compileall -q src/uwsnake  # as pip does for an installed copy
	touch $(STAMP)

demo: $(STAMP)
	MPLBACKEND=Agg $(BIN)/uwsnake run paper-orientation

test: $(STAMP)
	MPLBACKEND=Agg $(BIN)/python -m pytest -q

# the quick subset (under 2 minutes): everything but the tests marked slow
test-fast: $(STAMP)
	MPLBACKEND=Agg $(BIN)/python -m pytest -q -m "not slow"

bench: $(STAMP)
	MPLBACKEND=Agg $(BIN)/python benchmarks/run.py

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/lint-imports
	$(BIN)/mypy

format: $(STAMP)
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

clean:
	rm -rf $(VENV) results .pytest_cache .numba-cache build src/*.egg-info
