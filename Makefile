# cg4render: every target installs what it needs into .venv (made from pyproject.toml).
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp
BENCH_STAMP := $(VENV)/.bench-stamp
PYTEST_ARGS ?=
.DEFAULT_GOAL := help

.PHONY: help venv demo test quick lint golden bench clean stress stress-huge constraints

PIP := $(BIN)/python -m pip install --quiet -c constraints.txt

## help: list the targets (this text comes from the `## target:` comments)
help:
	@sed -n 's/^## \([a-z-]*\): /\1\t/p' $(MAKEFILE_LIST) | expand -t 14

# setup.py compiles cg4render/kernels/*.pyx at install: a changed kernel reinstalls.
# compileall writes the package's bytecode, which an editable install leaves to the
# first import (and PYTHONDONTWRITEBYTECODE, set on some machines, to every command:
# 50 ms each)
$(STAMP): pyproject.toml constraints.txt setup.py \
    $(wildcard cg4render/kernels/*.pyx cg4render/kernels/*.pxd cg4render/kernels/*.pxi)
	$(PYTHON) -m venv $(VENV)
	$(PIP) --upgrade pip
	$(PIP) -e '.[test]'
	$(BIN)/python -m compileall -q cg4render
	touch $(STAMP)

## venv: make .venv and install the package with its test extra (exact versions)
venv: $(STAMP)

## demo: install, then render the bundled default scene to out/default.png
demo: $(STAMP)
	@mkdir -p out
	$(BIN)/cg4render scenes/default.yaml -o out/default.png --stats

## test: install, then run the whole suite (slow cases included)
test: $(STAMP)
	$(BIN)/python -m pytest $(PYTEST_ARGS)

## quick: the suite without the cases marked slow
quick: $(STAMP)
	$(BIN)/python -m pytest -m "not slow" $(PYTEST_ARGS)

## golden: re-render and accept every golden reference image
golden: $(STAMP)
	$(BIN)/python -m pytest -m golden --update-golden $(PYTEST_ARGS)

## lint: ruff over the package, tests, benchmarks and scenes (rules in pyproject.toml)
lint: $(STAMP)
	$(BIN)/ruff check .

$(BENCH_STAMP): $(STAMP)
	$(PIP) -e '.[test,bench]'
	touch $(BENCH_STAMP)

## bench: benchmark tables (never assertions); BENCH_ARGS=--quick for a short run
# bytecode compiled first: start-up is timed as an installed package has it, also where
# PYTHONDONTWRITEBYTECODE keeps an editable install from caching it (50 ms a process)
bench: $(BENCH_STAMP)
	$(BIN)/python -m compileall -q cg4render benchmarks
	$(BIN)/python benchmarks/run.py $(BENCH_ARGS)

## stress: the stress table (scenes/stress, every HSR x shading x precision); exit 1 on NaN/crack
STRESS_SCENES = $(filter-out scenes/stress/huge_image.yaml,$(wildcard scenes/stress/*.yaml))
stress: $(STAMP)
	$(BIN)/python scenes/stress/generate.py
	$(BIN)/cg4render check $(STRESS_SCENES) $(STRESS_ARGS)

## stress-huge: the 16384 x 16384 stress scene (z-buffer, flat, both precisions; minutes, ~5 GB)
stress-huge: $(STAMP)
	$(BIN)/cg4render check scenes/stress/huge_image.yaml --hsr zbuffer --shade flat $(STRESS_ARGS)

## constraints: rewrite constraints.txt from a fresh venv of the newest releases (commit it on its own)
constraints:
	rm -rf .venv-constraints && $(PYTHON) -m venv .venv-constraints
	.venv-constraints/bin/python -m pip install --quiet --upgrade pip
	.venv-constraints/bin/python -m pip install --quiet -e '.[test,bench]'
	{ head -n 2 constraints.txt; .venv-constraints/bin/python -m pip freeze --all --exclude-editable \
	  | grep -v -e '^cg4render' -e '^setuptools=' -e '^wheel='; } > constraints.new && mv constraints.new constraints.txt
	rm -rf .venv-constraints

## clean: remove the venv and every output folder
clean:
	rm -rf $(VENV) out report golden-results bench-results
