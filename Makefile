# make demo   set up, then run the main job on the synthetic default and write a leaderboard
# make test   set up, then lint (ruff), type-check (mypy) and run the tests (pytest)
# make bench  set up, then run every benchmark in benchmarks/ (each prints figures, targets and ratios)
# make lock   refresh requirements.txt to today's newest versions (pip-compile, hashes)
# make test-latest  resolve today's newest versions into a throwaway venv and run the whole suite there

VENV ?= .venv
PY := $(VENV)/bin/python
DEMO ?= demo

.PHONY: setup test lint demo bench clean docs lock test-latest

setup:
	@bash scripts/setup.sh

lint: setup
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	$(VENV)/bin/mypy rliac_data rliac_eval converters annotations tools

test: lint
	$(VENV)/bin/pytest -q -n 2 --durations=15

demo: setup
	@bash scripts/demo.sh $(DEMO)

bench: setup
	@missed=""; for b in benchmarks/[!_]*.py; do echo "== $$b"; $(PY) $$b || missed="$$missed $$b"; done; \
	if [ -n "$$missed" ]; then echo "benchmarks that missed a target (exit 1) or failed to run:$$missed"; exit 1; fi

# torch==2.13.0 (the cnn extra) resolves to the CPU file 2.13.0+cpu on this machine's disk, locked
# with that file's hash; index and find-links addresses are not written into the lock
lock: setup
	$(VENV)/bin/pip-compile -q --upgrade --extra dev --extra dist --extra web --extra cnn \
	  --generate-hashes --allow-unsafe --strip-extras --no-emit-index-url --no-emit-find-links \
	  -o requirements.txt pyproject.toml
	$(PY) tools/lock.py pyproject

test-latest:
	@bash scripts/test_latest.sh

docs: setup
	$(PY) tools/docs.py

clean:
	rm -rf $(DEMO) build dist *.egg-info .pytest_cache .mypy_cache .ruff_cache
