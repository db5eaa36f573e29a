# cslqr: the two commands a reader needs are `make lab` and `make test`.
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: venv lab app book test test-browser figures bench clean

venv: $(STAMP)

# The environment is (re)built whenever environment.txt or pyproject.toml change.
$(STAMP): environment.txt pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r environment.txt
	$(PY) -m pip install --quiet --no-deps --no-build-isolation -e .
	touch $(STAMP)

# JupyterLab refuses to run as root without --allow-root (containers, CI): pass it when id -u is 0.
# LAB_FLAGS adds options, e.g. make lab LAB_FLAGS="--no-browser --port=8899"
LAB_FLAGS ?=
ALLOW_ROOT := $(if $(filter 0,$(shell id -u)),--allow-root)
lab: venv
	$(VENV)/bin/jupyter lab $(ALLOW_ROOT) $(LAB_FLAGS) notebooks/

# The companion as a static site, _build/book/index.html (docs/build_book.py, Sphinx + myst-nb):
# notebooks executed at paper scale (CSLQR_FAST=1 for fast mode), cached; warnings are errors.
book: venv
	$(PY) docs/build_book.py

# The widget notebooks as a dashboard (Voila, code hidden): http://127.0.0.1:8866/
# At paper scale notebook 04 takes about 2 min to render; `make app CSLQR_FAST=1` for a quick look.
app: venv
	$(VENV)/bin/voila --no-browser --Voila.ip=127.0.0.1 --show_tracebacks=True --VoilaExecutor.timeout=600 notebooks/

# Fast mode (CSLQR_FAST=1) shrinks trial counts and sweep grids; same code paths. Two pytest
# runs go side by side on the two cores: the notebooks once under nbmake, in a copy (--overwrite
# keeps their outputs there), followed by the two test files that read those outputs (the book
# test renders them instead of executing them again; the notebooks' claims); and, at the same
# time, every other test under pytest-xdist (three workers: part of their time is spent waiting,
# on the package index, the browser and subprocesses, which the notebooks' kernels and a third
# worker fill). The notebooks' run is printed when both have ended; the exit status fails if
# either failed (README: the measured times).
NB_RUN    := test-artifacts/notebooks
NB_LOG    := test-artifacts/notebooks.log
AFTER_NB  := tests/browser/test_book.py tests/test_book_claims.py
XDIST     ?= -n 3
NB_XDIST  ?= -n 2
# One BLAS/OpenMP thread per process: the test processes already keep both cores busy, and
# the matrices are small, so a second BLAS thread in each only waits (OpenBLAS spins while it
# waits): about a tenth more CPU time for the same work. Results do not depend on it (the
# suite passes with 1 and with 2 threads, under several OpenBLAS core types). ONE_THREAD= (empty)
# gives the libraries' defaults back.
ONE_THREAD ?= OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1
# Notebook 06 first (it fills the figure cache that the command-line tests then load instead of
# computing the same panels again), then the longest; the rest in order (pytest drops repeats).
NB_FIRST  := 06_ 08_ 02_ 04_
NB_FILES  := $(patsubst notebooks/%,$(NB_RUN)/%,$(foreach p,$(NB_FIRST),$(wildcard notebooks/$(p)*.ipynb)) $(wildcard notebooks/*.ipynb))
test: venv
	rm -rf $(NB_RUN) && mkdir -p $(NB_RUN) && cp notebooks/*.ipynb $(NB_RUN)/
	@export CSLQR_FAST=1 MPLBACKEND=Agg CSLQR_NOTEBOOKS_EXECUTED=$(NB_RUN) $(ONE_THREAD); \
	( $(PY) -m pytest -q $(NB_XDIST) --nbmake --nbmake-timeout=300 --overwrite $(NB_FILES); nb=$$?; \
	  $(PY) -m pytest -q $(AFTER_NB); after=$$?; exit $$(( nb || after )) ) > $(NB_LOG) 2>&1 & \
	notebooks=$$!; \
	$(PY) -m pytest -q -p no:nbmake $(XDIST) --dist loadfile --no-loadscope-reorder \
	    $(addprefix --ignore=,$(AFTER_NB)) tests; tests=$$?; \
	wait $$notebooks; notebooks=$$?; \
	echo "== the notebooks (nbmake) and the tests that read their outputs ($(NB_LOG)):"; \
	cat $(NB_LOG); exit $$(( tests || notebooks ))

# Widget notebooks driven in JupyterLab + headless Chromium (apt-get install chromium); tests/browser/README.md
test-browser: venv
	CSLQR_FAST=1 $(PY) -m pytest -m browser -v tests/browser

figures: venv
	MPLBACKEND=Agg $(PY) -m cslqr_lib figures --out figures

bench: venv
	$(PY) benchmarks/synthesis.py
	$(PY) benchmarks/scaling.py --quick
	$(PY) benchmarks/widgets.py
	$(PY) benchmarks/figures.py
	$(PY) benchmarks/safety.py --fast
	$(PY) benchmarks/bootstrap.py --quick
	$(PY) benchmarks/plants.py --part table --plants double_integrator
	$(PY) benchmarks/sls_mpc.py --points 5 --systems 1 --steps 10

clean:
	rm -rf $(VENV) .pytest_cache _build
