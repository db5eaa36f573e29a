# cslqr: the two commands a reader needs are `make lab` and `make test`.
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: venv lab test test-lib test-notebooks figures bench clean

venv: $(STAMP)

# The environment is (re)built whenever environment.txt or pyproject.toml change.
$(STAMP): environment.txt pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r environment.txt
	$(PY) -m pip install --quiet --no-deps --no-build-isolation -e .
	touch $(STAMP)

lab: venv
	$(VENV)/bin/jupyter lab notebooks/

# Fast mode (CSLQR_FAST=1) shrinks trial counts and sweep grids; same code paths.
test: venv
	CSLQR_FAST=1 MPLBACKEND=Agg $(PY) -m pytest -q tests
	CSLQR_FAST=1 MPLBACKEND=Agg $(PY) -m pytest -q --nbmake --nbmake-timeout=300 notebooks

figures: venv
	MPLBACKEND=Agg $(PY) -m cslqr_lib figures --out figures

bench: venv
	$(PY) benchmarks/synthesis.py

clean:
	rm -rf $(VENV) .pytest_cache
