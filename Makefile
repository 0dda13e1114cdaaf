# Two commands on a fresh machine (Debian with python3 and make):
#   make bench   set up .venv if needed, then run the main job (FIC vs IC)
#   make test    set up .venv if needed, then run the tests
# and make test-fast (the tests but the slow ones), make check (ruff, mypy), make docs (the site).
# The set-up installs the CPU build of torch first (plain "torch" would pull a multi-GB
# CUDA build), then the suite with every extra. It reruns only when setup.cfg or
# pyproject.toml changed (a stamp file in the venv). ARGS passes options through, e.g.
#   make bench ARGS=--quick      make test ARGS="-k drilling"   (--quick: into results/quick/ only)
# VENV=.venv-ci picks another environment (CI uses one of its own).

PYTHON ?= python3
VENV ?= .venv
ARGS ?=
TEST_WORKERS ?= auto
BIN := $(VENV)/bin
STAMP := $(VENV)/.telecoop-installed
TORCH := torch==2.13.0
EXTRAS := bench,train,test,dev,docs,ray,video,render,datasets,teleop

.PHONY: setup bench test test-fast check docs

setup: $(STAMP)

$(STAMP): setup.cfg pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV) || \
		{ echo "could not create $(VENV): on Debian, apt-get install python3-venv"; exit 1; }
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet $(TORCH)
	$(BIN)/python -m pip install --quiet -e ".[$(EXTRAS)]"
	@touch $(STAMP)

bench: $(STAMP)
	$(BIN)/python -m benchmarks.fic_vs_ic $(ARGS)
	$(if $(findstring --quick,$(ARGS)),,$(BIN)/python -m benchmarks.report)

# Every test: one pytest-xdist worker per core (TEST_WORKERS=0: in this process), then the
# tests that pace themselves by the wall clock (viewer, network) alone, on an idle machine
# (pytest's exit code 5, no test selected by ARGS, is not a failure)
test: $(STAMP)
	$(BIN)/python -m pytest -q -n $(TEST_WORKERS) --dist loadgroup -m "not viewer and not network" $(ARGS) || [ $$? -eq 5 ]
	$(BIN)/python -m pytest -q -m "viewer or network" $(ARGS) || [ $$? -eq 5 ]

# The edit-run loop: every test but those marked slow, viewer, training or network
# (tests/conftest.py), a few minutes on 2 cores; make test and CI still run them all.
test-fast: $(STAMP)
	$(BIN)/python -m pytest -q -n $(TEST_WORKERS) --dist loadgroup -m "not slow and not viewer and not training and not network" $(ARGS)

check: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy

# The docs site (mkdocs.yml) into site/, strictly: a broken link or reference fails it.
docs: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict --quiet
