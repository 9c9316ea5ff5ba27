# pendulum: every target runs inside .venv, and first makes sure the package is installed there
# (a stamp file records the install; it is redone when pyproject.toml changes).
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed-dev
BENCH_STAMP := $(VENV)/.installed-bench
DOCS_STAMP  := $(VENV)/.installed-docs

.PHONY: install derive test lint format check demo bench figures docs docs-install clean

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip

# The distribution was called "pendulum" (the name of PyPI's datetime library) before 0.1.0 became
# pendulum-swingup: an older .venv has that one too, which would claim the same import package.
$(STAMP): pyproject.toml | $(PY)
	@$(PY) -m pip show pendulum 2>/dev/null | grep -q "^Editable project location: $(CURDIR)$$" && \
	  $(PY) -m pip uninstall --quiet -y pendulum || true
	$(PY) -m pip install --quiet -e ".[dev]"
	touch $@

# numbalsoda builds from source and needs a Fortran compiler: installed with apt-get where we can.
$(BENCH_STAMP): pyproject.toml $(STAMP)
	@command -v gfortran >/dev/null || { [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null && \
	  (apt-get update -qq && apt-get install -y -qq --no-install-recommends gfortran >/dev/null); } || \
	  echo "make: no gfortran; numbalsoda will not build and bench skips it"
	$(PY) -m pip install --quiet -e ".[dev,bench]" || \
	  { echo "make: some benchmark peers did not install; bench runs the others"; \
	    $(PY) -m pip install --quiet numba jax diffrax || true; }
	touch $@

# The docs extra; and Chromium, with which tests/test_docs.py looks at the built pages (apt-get where we can).
$(DOCS_STAMP): pyproject.toml $(STAMP)
	@command -v chromium >/dev/null || { [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null && \
	  (apt-get update -qq && apt-get install -y -qq --no-install-recommends chromium >/dev/null); } || \
	  echo "make: no chromium; tests/test_docs.py skips its browser checks"
	$(PY) -m pip install --quiet -e ".[dev,docs]"
	@if command -v chromium >/dev/null; then touch $@; else \
	  echo "make: the docs extra is installed, Chromium is not: tests/test_docs.py will skip its browser checks;" \
	       "make docs-install tries again next time"; fi

install:  ## create .venv and install the package with dev extras (editable)
	rm -f $(STAMP)
	$(MAKE) --no-print-directory $(STAMP)

derive: $(STAMP)  ## regenerate generated/ from the symbolic model in derive/
	$(PY) -m derive

# One pytest worker per core, each test file on one worker (the docs tests share one build of the site).
# OMP_WAIT_POLICY=PASSIVE: the compiled batches' OpenMP threads sleep instead of spinning while they wait,
# which on a machine shared by two workers burned half the CPU (5m02 with -n 2 and spinning threads).
test: $(STAMP)  ## run the test suite
	OMP_WAIT_POLICY=PASSIVE $(PY) -m pytest -n auto --dist loadfile

lint: $(STAMP)  ## ruff: lint rules, and that every file is formatted (ruff format --check)
	$(PY) -m ruff check .
	$(PY) -m ruff format --check .

format: $(STAMP)  ## apply ruff's formatting
	$(PY) -m ruff format .

check: lint test  ## what to run before each commit

demo: $(STAMP)  ## the main job: stability of the paper's design, then its two simulated cases
	$(VENV)/bin/pendulum equilibria
	mkdir -p figures
	$(VENV)/bin/pendulum simulate --case 1 --plot figures/fig2.png
	$(VENV)/bin/pendulum simulate --case 2 --plot figures/fig3.png

bench: $(BENCH_STAMP)  ## speed benchmarks against the peers; writes bench/results.json; fails below a floor
	$(PY) -m bench

figures: $(STAMP)  ## the paper's Figures 2 and 3
	mkdir -p figures
	$(VENV)/bin/pendulum simulate --case 1 --plot figures/fig2.png > /dev/null
	$(VENV)/bin/pendulum simulate --case 2 --plot figures/fig3.png > /dev/null

docs-install: $(DOCS_STAMP)  ## the docs extra and Chromium, so that the suite builds and looks at the docs

docs: $(DOCS_STAMP)  ## the documentation site, offline, into docs/_build/html (warnings are errors)
	$(PY) -m sphinx -b html -W --keep-going -q docs docs/_build/html
	@echo "docs: open docs/_build/html/index.html"

clean:
	rm -rf build dist *.egg-info .pytest_cache .ruff_cache
