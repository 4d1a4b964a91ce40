# Two entry points for a fresh machine with Python 3.11: `make reproduce` and `make test`.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
# pytest worker processes of `make test` (pytest-xdist; test files are kept whole on one worker)
TEST_WORKERS ?= auto
PYTEST := $(BIN)/python -m pytest -n $(TEST_WORKERS) --dist loadfile

.PHONY: reproduce test test-fast test-slow lint bench ros-msgs study-mini clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev,ray]'
	touch $(STAMP)

## The main job: the paper's experiment (3 conditions x 10 seeds x 750 trials, one worker per core; times in docs/benchmarks.md), ending with Fig. 4.
reproduce: $(STAMP)
	$(BIN)/emdb reproduce --out runs/reproduction

## The whole test suite: lint, types, import layers, the fast and the slow physics tests (in one pytest run over
## TEST_WORKERS worker processes, one per core by default), then the mini study on both backends.
test: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/mypy
	$(BIN)/lint-imports --no-cache
	$(PYTEST)
	$(MAKE) study-mini

## CI's study check: the 2-seed, 200-trial `mini` study on both executor backends, with identical trials.csv files
## (about 2 minutes on 2 cores; the full `ablations` study is not run in CI).
study-mini: $(STAMP)
	rm -rf runs/ci/mini-local runs/ci/mini-ray
	$(BIN)/emdb study mini --out runs/ci/mini-local --jobs 2
	$(BIN)/emdb study mini --out runs/ci/mini-ray --jobs 2 --ray
	for run in runs/ci/mini-local/runs/*; do cmp "$$run/trials.csv" "runs/ci/mini-ray/runs/$$(basename $$run)/trials.csv"; done
	@echo "mini study: both backends wrote identical trials.csv files"

test-fast: $(STAMP)
	$(PYTEST) -m "not slow"

test-slow: $(STAMP)
	$(PYTEST) -m slow

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/mypy
	$(BIN)/lint-imports --no-cache

bench: $(STAMP)
	$(BIN)/emdb bench

## Refresh the ROS 2 interface package's .msg files from logs/msg (their one source).
ros-msgs:
	cp logs/msg/*.msg ros/emdb_msgs/msg/

clean:
	rm -rf $(VENV) .pytest_cache .mypy_cache .ruff_cache
