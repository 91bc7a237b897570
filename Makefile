# simlie: the two entry points of the README are `make verify` and `make test`.
# Both create (or reuse) the local virtual environment .venv from pyproject.toml.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: verify verify-fresh clean-cache test test-thorough test-stacks lint generate bench bench-peers results docs docs-overflow clean-venv

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

## verify: run every derivation and its checks, regenerate the kernels and
## confirm they are unchanged, print the report.  Results for the current sources and
## pinned versions are read from .cache/derivations (written by the first of verify, docs
## or test to need them); `make verify-fresh` computes everything anew.
verify: $(STAMP)
	$(PY) -m derivations

verify-fresh: $(STAMP)
	$(PY) -m derivations --fresh

## test: lint, type-check, then the test suite (warnings are errors), one worker per
## core, each test file on one worker (module fixtures such as the docs build run once)
## unless an xdist_group mark joins files (tests/conftest.py: the derivations' real run,
## then the docs build that reads its results from .cache/derivations), long groups first.
PYTEST := $(PY) -m pytest -W error -n auto --dist loadgroup --no-loadscope-reorder

test: $(STAMP) lint
	$(PYTEST)

## test-thorough: the same with many more hypothesis examples.
test-thorough: $(STAMP) lint
	SIMLIE_PROFILE=thorough $(PYTEST)

lint: $(STAMP)
	$(PY) -m ruff check .
	$(PY) -m ruff format --check .
	$(PY) -m mypy

## generate: rewrite src/simlie/_generated from the derivations.
generate: $(STAMP)
	$(PY) -m derivations.generate

bench: $(STAMP)
	$(PY) benchmarks/bench_sim3.py
	$(PY) benchmarks/bench_simn.py
	$(PY) benchmarks/bench_interpolate.py

## results: rerun the measurements behind the README's headline (benchmarks/results/*.json)
## and rewrite it.  Take them on an idle machine: the load average is recorded beside them.
results: $(STAMP)
	$(PY) docs/accuracy.py --out benchmarks/results
	$(PY) benchmarks/bench_sim3.py --save
	$(PY) benchmarks/bench_interpolate.py --save
	$(PY) benchmarks/headline.py

## bench-peers: simlie beside scipy, GTSAM and pypose (accuracy per regime, time), in its
## own venv .venv-bench with the `bench` extra; torch 2.13.0 (CPU) goes in first so that
## pypose cannot pull another torch.  Writes docs/peers_report.rst.inc.
BENCH_VENV := .venv-bench
BENCH_PY := $(BENCH_VENV)/bin/python
BENCH_STAMP := $(BENCH_VENV)/.installed

$(BENCH_STAMP): pyproject.toml
	test -x $(BENCH_PY) || $(PYTHON) -m venv $(BENCH_VENV)
	$(BENCH_PY) -m pip install --quiet torch==2.13.0
	$(BENCH_PY) -m pip install --quiet -e '.[bench]' torch==2.13.0
	touch $(BENCH_STAMP)

bench-peers: $(BENCH_STAMP)
	$(BENCH_PY) benchmarks/bench_peers.py

## test-stacks: the tests of the PyTorch, JAX and Dask targets and of the peer converters
## (tests/test_stack_*.py), in their own venv .venv-stacks with the `stacks` extra; torch
## 2.13.0 (CPU) first, as for bench-peers.  SIMLIE_REQUIRE_STACKS=1 turns a missing import
## into a failure: in this job nothing may skip for want of a package.  A failed pip
## install fails the target and leaves no stamp, so the next run installs again.
## STACKS_WORKERS: pytest-xdist workers; 0 (in-process) while the stack tests are a few
## files, where two workers cost twice the CPU for no gain in wall time
## (benchmarks/results/ci_times.md); `make test-stacks STACKS_WORKERS=auto` to compare.
STACKS_VENV := .venv-stacks
STACKS_PY := $(STACKS_VENV)/bin/python
STACKS_STAMP := $(STACKS_VENV)/.installed
STACKS_WORKERS ?= 0

$(STACKS_STAMP): pyproject.toml
	test -x $(STACKS_PY) || $(PYTHON) -m venv $(STACKS_VENV)
	$(STACKS_PY) -m pip install --quiet torch==2.13.0
	$(STACKS_PY) -m pip install --quiet -e '.[stacks]' torch==2.13.0
	touch $(STACKS_STAMP)

test-stacks: $(STACKS_STAMP)
	SIMLIE_REQUIRE_STACKS=1 $(STACKS_PY) -m pytest -W error -n $(STACKS_WORKERS) tests/test_stack_*.py

## docs: build the site into docs/_build/html (warnings are errors, nitpicky, offline).
docs: $(STAMP)
	$(PY) -m sphinx -W -n --keep-going -E -b html -d docs/_build/doctrees docs docs/_build/html

## docs-overflow: measure the built site in headless Chromium (Debian's chromium and
## chromium-driver) at 1300 and 900 px: every box wider than the text column, listed.
docs-overflow: $(STAMP)
	$(PY) docs/overflow.py docs/_build/html

clean-venv:
	rm -rf $(VENV)

## clean-cache: forget the stored derivation results (they are recomputed when needed).
clean-cache:
	rm -rf .cache/derivations
