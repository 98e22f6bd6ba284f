# Two entry points: `make demo` (install + main job on the embedded default) and
# `make test` (install the test tools + the whole suite). Both install into .venv.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
export HF_HUB_OFFLINE := 1

.PHONY: install install-test demo test lint bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip

# torch==2.13.0 is pinned: these machines hold its CPU build locally
$(VENV)/.installed: pyproject.toml | $(BIN)/python
	$(BIN)/pip install -q -e .
	touch $@

$(VENV)/.installed-test: $(VENV)/.installed
	$(BIN)/pip install -q -e '.[dev]'
	touch $@

install: $(VENV)/.installed
install-test: $(VENV)/.installed-test

demo: install
	$(BIN)/humanise body info
	$(BIN)/humanise scene make --seed 0 --out out/demo/scene.npz
	$(BIN)/humanise scene info out/demo/scene.npz

lint: install-test
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/mypy

test: lint
	$(BIN)/pytest

bench: install
	$(BIN)/python benchmarks/body_forward.py
	$(BIN)/python benchmarks/scene_io.py

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache .mypy_cache
