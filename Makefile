# touchdown: `make demo` runs the headline comparison, `make test` the whole suite.
# Both create the virtual environment .venv when it is missing and install into it.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-stamp
DEMO_OUT ?= demo-out
LINT_PATHS := src tests benchmarks examples

.PHONY: demo test test-slow test-browser test-rl lint bench venv clean mutate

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

# The viewer in a real browser (tests/browser): Debian's chromium (installed with apt when
# missing and we are root) driven by Playwright (the `browser` extra; never `playwright
# install`). Without apt, root or the network the tests skip, each with a one-line reason.
test-browser: $(STAMP)
	@if [ -x /usr/bin/chromium ] || command -v chromium >/dev/null 2>&1; then :; \
	elif [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium) \
	    >/dev/null 2>&1 || echo "test-browser: apt-get could not install chromium; browser tests will skip"; \
	else echo "test-browser: no chromium, and no root apt-get to install it; browser tests will skip"; fi
	@$(BIN)/python -m pip install --quiet -e '.[dev,browser]' \
	  || echo "test-browser: could not install the browser extra; browser tests will skip"
	$(BIN)/pytest -q -m browser tests/browser

# The learned baselines' tests with the `rl` extra (tests/test_learn.py; without it they
# skip). PyTorch's CPU build is taken from the machine's wheel folder (WHEELS): asked for
# by range with no torch installed, pip would download a CUDA build of several GB instead, so
# without that file (and no torch already installed) the target says so and skips.
WHEELS ?= /opt/wheels
TORCH ?= 2.13.0
test-rl: $(STAMP)
	@if $(BIN)/python -c 'import torch' >/dev/null 2>&1; then :; \
	elif ls $(WHEELS)/torch-$(TORCH)+cpu-*.whl >/dev/null 2>&1; then \
	  $(BIN)/python -m pip install --quiet --find-links $(WHEELS) 'torch==$(TORCH)'; \
	else echo "test-rl: no torch and no CPU build of torch $(TORCH) in $(WHEELS); the [rl] tests skip"; fi
	@$(BIN)/python -c 'import torch' >/dev/null 2>&1 && $(BIN)/python -m pip install --quiet -e '.[dev,rl]' || true
	$(BIN)/pytest -q tests/test_learn.py

bench: $(STAMP)
	$(BIN)/python benchmarks/step_time.py
	$(BIN)/python benchmarks/mcts_time.py
	$(BIN)/python benchmarks/sweep_time.py
	$(BIN)/python benchmarks/dem_time.py

# Mutation testing (issue 19), outside the default suite: mutmut over the modules and quick tests
# listed in pyproject.toml's [tool.mutmut]; MUTANTS narrows it, e.g.
# `make mutate MUTANTS='touchdown.dem.*'`. Single-threaded and niced by default (MUTATE_CPU).
MUTANTS ?=
MUTATE_CPU ?= 1
mutate: $(STAMP)
	$(BIN)/python -m pip install --quiet -e '.[mutate]'
	taskset -c $(MUTATE_CPU) nice $(BIN)/mutmut run --max-children 1 $(MUTANTS)
	$(BIN)/mutmut results

clean:
	rm -rf $(VENV) $(DEMO_OUT)
