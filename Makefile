# pendulum: every target runs inside .venv (created by `make install`).
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python

.PHONY: install derive test lint check demo bench figures clean

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip

install: $(PY)  ## create .venv and install the package with dev extras (editable)
	$(PY) -m pip install --quiet -e ".[dev]"

derive: $(PY)  ## regenerate generated/ from the symbolic model in derive/
	$(PY) -m derive

test: $(PY)  ## run the test suite
	$(PY) -m pytest

lint: $(PY)  ## ruff: lint and formatting
	$(PY) -m ruff check .

check: lint test  ## what to run before each commit

demo: $(PY)  ## the main job: stability of the paper's design, then its two simulated cases
	$(VENV)/bin/pendulum equilibria
	mkdir -p figures
	$(VENV)/bin/pendulum simulate --case 1 --plot figures/fig2.png
	$(VENV)/bin/pendulum simulate --case 2 --plot figures/fig3.png

bench: $(PY)  ## speed benchmarks; writes bench/results.json
	$(PY) -m bench

figures: $(PY)  ## the paper's Figures 2 and 3
	mkdir -p figures
	$(VENV)/bin/pendulum simulate --case 1 --plot figures/fig2.png > /dev/null
	$(VENV)/bin/pendulum simulate --case 2 --plot figures/fig3.png > /dev/null

clean:
	rm -rf build dist *.egg-info .pytest_cache .ruff_cache
