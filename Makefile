# Two entry points for a fresh machine (only Python 3.11+, pip and apt needed):
#   make run   - create .venv and start the main job: the studio on a simulated robot
#   make test  - create .venv and run the whole test suite (and ruff)
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: run test lint bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[dev]'
	touch $(STAMP)

run: $(STAMP)
	$(BIN)/quadgait studio

test: $(STAMP)
	bash scripts/system-packages.sh
	$(BIN)/ruff check src tests bench docs
	$(BIN)/python -m pytest

bench: $(STAMP)
	$(BIN)/python bench/bench_core.py

clean:
	rm -rf $(VENV) build *.egg-info src/*.egg-info
