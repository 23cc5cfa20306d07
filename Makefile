# Two entry points: `make reproduce` (main job) and `make test` (test suite).
# Both create .venv with the package and its dependencies when missing.
PYTHON ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

$(STAMP): pyproject.toml
	@command -v $(PYTHON) >/dev/null 2>&1 || { echo "need $(PYTHON) on PATH (or: make PYTHON=python3)"; exit 1; }
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e ".[test]"
	touch $(STAMP)

.PHONY: install reproduce test bench clean
install: $(STAMP)

reproduce: $(STAMP)
	$(BIN)/rollerbattery reproduce --out results

test: $(STAMP)
	$(BIN)/python -m pytest -q

bench: $(STAMP)
	$(BIN)/python benchmarks/run.py --json

clean:
	rm -rf $(VENV) results .pytest_cache
