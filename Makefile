# Two entry points: `make demo` (install + main job on the embedded default) and
# `make test` (install the test tools + the whole suite). Both install into .venv.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
export HF_HUB_OFFLINE := 1

.PHONY: install install-test install-browser install-blender demo test lint bench check-fresh check-wheel clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip

# torch==2.13.0 is pinned: these machines hold its CPU build locally. constraints.txt pins
# every other package (the lint and type-check tools included) to the versions CI was
# checked with, so a new machine does not pick up a newer ruff or mypy with new rules.
$(VENV)/.installed: pyproject.toml constraints.txt | $(BIN)/python
	$(BIN)/pip install -q -c constraints.txt -e '.[all]'
	touch $@

$(VENV)/.installed-test: $(VENV)/.installed
	$(BIN)/pip install -q -c constraints.txt -e '.[dev]'
	touch $@

# Headless Chromium for the viewer's browser test: Debian's package, installed as root or
# with passwordless sudo when apt-get is there (the test skips, saying so, without it).
install-browser:
	@command -v chromium >/dev/null 2>&1 || { \
	  if [ "$$(id -u)" = 0 ]; then SUDO=; elif sudo -n true 2>/dev/null; then SUDO="sudo -n"; \
	  else SUDO=none; fi; \
	  if [ "$$SUDO" != none ] && command -v apt-get >/dev/null 2>&1; then \
	    export DEBIAN_FRONTEND=noninteractive; \
	    $$SUDO apt-get install -y -q chromium || \
	      { $$SUDO apt-get update -q && $$SUDO apt-get install -y -q chromium; }; \
	  fi; \
	  command -v chromium >/dev/null 2>&1 || \
	    echo "chromium not installed: the viewer's browser test will be skipped"; }

# Real Blender for the export test: bpy from PyPI (5.0.1, Python 3.11 only, about 370 MB) in
# its own venv, never a dependency of humanise; the test skips, saying so, without it.
install-blender:
	@test -x .venv-blender/bin/python && .venv-blender/bin/python -c "import bpy" 2>/dev/null || { \
	  rm -rf .venv-blender && $(PYTHON) -m venv .venv-blender && \
	  .venv-blender/bin/pip install -q -c constraints-blender.txt bpy==5.0.1 || { \
	    rm -rf .venv-blender; echo "bpy not installed: the Blender export test will be skipped"; }; }

install: $(VENV)/.installed
install-test: $(VENV)/.installed-test install-browser install-blender

# The quick demo (about a minute on 2 cores): the shipped model generates, renders and is
# evaluated on a small test set, all into out/demo; `make demo DEMO_ARGS=--full` runs the
# whole pipeline instead (synthesis to evaluation, about 25 minutes; a re-run resumes).
DEMO_ARGS ?=
demo: install
	$(BIN)/humanise demo --out out/demo $(DEMO_ARGS)

lint: install-test
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/mypy

test: lint
	$(BIN)/pytest

bench: install
	$(BIN)/python benchmarks/body_forward.py
	$(BIN)/python benchmarks/scene_io.py
	$(BIN)/python benchmarks/motion_sources.py
	$(BIN)/python benchmarks/synthesis.py
	$(BIN)/python benchmarks/training.py
	$(BIN)/python benchmarks/eval_metrics.py

# What CI sees: a new virtual environment installed without pip's cache, lint and type
# checks without their caches, then the whole suite (about 20 minutes on 2 cores).
FRESH := .venv-fresh
check-fresh:
	rm -rf $(FRESH) /tmp/humanise-fresh-mypy
	PIP_NO_CACHE_DIR=1 RUFF_NO_CACHE=true MYPY_CACHE_DIR=/tmp/humanise-fresh-mypy \
	  $(MAKE) test VENV=$(FRESH) PYTEST_ADDOPTS="-p no:cacheprovider"

# A plain (non-editable) core install, as a user gets it: the wheel into a new venv without
# extras, `humanise generate` from another folder (the shipped checkpoint is package data),
# and `humanise view` refusing in one line that names its extra. CI runs it after the suite.
WHEEL_VENV := .venv-wheel
check-wheel: install
	rm -rf $(WHEEL_VENV) build/wheel
	$(BIN)/pip wheel -q --no-deps --no-build-isolation -w build/wheel .
	$(PYTHON) -m venv $(WHEEL_VENV)
	$(WHEEL_VENV)/bin/pip install -q -c constraints.txt build/wheel/humanise-*.whl
	$(PYTHON) .ci/check_wheel.py $(WHEEL_VENV)/bin/humanise

clean:
	rm -rf $(VENV) .venv-fresh .venv-blender .venv-wheel build .pytest_cache .ruff_cache .mypy_cache
