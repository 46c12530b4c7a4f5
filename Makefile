# touchdown: `make demo` runs the headline comparison, `make test` the whole suite.
# Both create the virtual environment .venv when it is missing and install into it.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-stamp
DEMO_OUT ?= demo-out
LINT_PATHS := src tests benchmarks examples

.PHONY: demo test test-slow lint bench venv clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

venv: $(STAMP)

demo: $(STAMP)
	$(BIN)/touchdown reproduce --preset quick --out $(DEMO_OUT) --resume

lint: $(STAMP)
	$(BIN)/ruff check $(LINT_PATHS)
	$(BIN)/ruff format --check $(LINT_PATHS)
	$(BIN)/mypy

test: lint
	$(BIN)/pytest -q -n 2

test-slow: $(STAMP)
	$(BIN)/pytest -q -m slow

bench: $(STAMP)
	$(BIN)/python benchmarks/step_time.py
	$(BIN)/python benchmarks/mcts_time.py
	$(BIN)/python benchmarks/sweep_time.py
	$(BIN)/python benchmarks/dem_time.py

clean:
	rm -rf $(VENV) $(DEMO_OUT)
