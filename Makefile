# cslqr: the two commands a reader needs are `make lab` and `make test`.
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: venv lab app test test-browser figures bench clean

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

# The widget notebooks as a dashboard (Voila, code hidden): http://127.0.0.1:8866/
# At paper scale notebook 04 takes about 2 min to render; `make app CSLQR_FAST=1` for a quick look.
app: venv
	$(VENV)/bin/voila --no-browser --Voila.ip=127.0.0.1 --show_tracebacks=True --VoilaExecutor.timeout=600 notebooks/

# Fast mode (CSLQR_FAST=1) shrinks trial counts and sweep grids; same code paths.
test: venv
	CSLQR_FAST=1 MPLBACKEND=Agg $(PY) -m pytest -q tests
	CSLQR_FAST=1 MPLBACKEND=Agg $(PY) -m pytest -q --nbmake --nbmake-timeout=300 notebooks

# Widget notebooks driven in JupyterLab + headless Chromium (apt-get install chromium); tests/browser/README.md
test-browser: venv
	CSLQR_FAST=1 $(PY) -m pytest -m browser -v tests/browser

figures: venv
	MPLBACKEND=Agg $(PY) -m cslqr_lib figures --out figures

bench: venv
	$(PY) benchmarks/synthesis.py
	$(PY) benchmarks/widgets.py
	$(PY) benchmarks/figures.py

clean:
	rm -rf $(VENV) .pytest_cache
