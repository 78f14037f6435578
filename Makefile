# Two commands do all set-up on a fresh machine: `make run` and `make test`.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
BASE := $(VENV)/.installed-base
OUT ?= runs/circle30

.PHONY: run test check venv bench rows clean

$(BIN)/python:
	$(PY) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip

# `make run` needs driftlab alone; the tests need every extra (the full install counts for both)
$(BASE): $(BIN)/python pyproject.toml
	$(BIN)/pip install -q -e .
	touch $(BASE)

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/pip install -q -e '.[test,compare,dask,anim,gym,fmu,ros]'
	touch $(STAMP) $(BASE)

venv: $(STAMP)

run: $(BASE)
	$(BIN)/driftlab run circle30 --plant double-track --out $(OUT) --overwrite

# the fast suite: unit and physics tests (the inner loop of every change)
test: $(STAMP)
	$(BIN)/python -m pytest

# what `make test` leaves out: full-length closed loops and the check that every generated number is current
check: $(STAMP)
	$(BIN)/python -m pytest -m slow

# the per-run rows of every Monte Carlo summary, into the untracked benchmarks/rows/ (hours on two cores)
rows: $(STAMP)
	$(BIN)/python benchmarks/regenerate_rows.py

bench: $(STAMP)
	$(BIN)/driftlab bench --out bench/controller --overwrite
	$(BIN)/python benchmarks/bench_run.py --out bench/runs.json

clean:
	rm -rf $(VENV) runs build *.egg-info
