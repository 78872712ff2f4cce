# uwsnake: two commands set everything up on a fresh machine (see README.md).
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
# One stamp per extra installed: `make demo` installs the runtime only; `make test` (and the
# other developer targets) the dev extra, `make docs` the docs extra, whichever ran before.
STAMP := $(VENV)/.installed-dev
RUNTIME_STAMP := $(VENV)/.installed-runtime
DOCS_STAMP := $(VENV)/.installed-docs
DEMO_SCENARIO := paper-case1
.PHONY: demo test test-fast bench lint format docs docs-inventories clean

$(VENV)/bin/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(RUNTIME_STAMP): pyproject.toml | $(VENV)/bin/python
	$(BIN)/python -m pip install --quiet -e .
	$(BIN)/python -m compileall -q src/uwsnake  # as pip does for an installed copy
	touch $(RUNTIME_STAMP)

$(STAMP): pyproject.toml | $(VENV)/bin/python
	$(BIN)/python -m pip install --quiet -e ".[dev]"
	$(BIN)/python -m compileall -q src/uwsnake  # as pip does for an installed copy
	touch $(STAMP) $(RUNTIME_STAMP)

$(DOCS_STAMP): pyproject.toml | $(VENV)/bin/python
	$(BIN)/python -m pip install --quiet -e ".[docs]"
	touch $(DOCS_STAMP) $(RUNTIME_STAMP)

demo: $(RUNTIME_STAMP)
	@echo "make demo: uwsnake run $(DEMO_SCENARIO) (the paper's Case 1, Figs. 3-4) -> results/$(DEMO_SCENARIO)/"
	MPLBACKEND=Agg $(BIN)/uwsnake run $(DEMO_SCENARIO)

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

# The site (docs/conf.py): warnings are errors, every cross-reference must resolve; the
# gallery and the tutorial run their scripts. Output: docs/_build/html/index.html.
docs: $(DOCS_STAMP)
	MPLBACKEND=Agg $(BIN)/python -m sphinx -b html -W --keep-going -n -q docs docs/_build/html

# Optional: local copies of the intersphinx inventories (docs/_inventories/, not committed),
# for offline builds that link to numpy, scipy, python-control, ... (docs/conf.py).
docs-inventories: $(DOCS_STAMP)
	$(BIN)/python docs/_ext/inventories.py docs/_inventories

clean:
	rm -rf $(VENV) results .pytest_cache .numba-cache build src/*.egg-info docs/_build docs/api docs/gallery docs/tutorial
