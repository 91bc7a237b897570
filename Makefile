# simlie: the two entry points of the README are `make verify` and `make test`.
# Both create (or reuse) the local virtual environment .venv from pyproject.toml.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: verify test test-thorough lint generate bench docs clean-venv

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

## verify: run every derivation and its checks, regenerate the kernels and
## confirm they are unchanged, print the report.
verify: $(STAMP)
	$(PY) -m derivations

## test: lint, type-check, then the test suite (warnings are errors).
test: $(STAMP) lint
	$(PY) -m pytest -W error

## test-thorough: the same with many more hypothesis examples.
test-thorough: $(STAMP) lint
	SIMLIE_PROFILE=thorough $(PY) -m pytest -W error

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

## docs: build the site into docs/_build/html (warnings are errors, nitpicky, offline).
docs: $(STAMP)
	$(PY) -m sphinx -W -n --keep-going -E -b html -d docs/_build/doctrees docs docs/_build/html

clean-venv:
	rm -rf $(VENV)
