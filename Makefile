# armopt: every target creates or refreshes .venv first (fast when nothing changed).
PYTHON ?= $(shell command -v python3.12 2>/dev/null || command -v python3)
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: venv test test-fast study claim3 lint format bench bench-memory clean

venv: $(STAMP)

$(STAMP): pyproject.toml
	@$(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info >= (3, 12) else "armopt needs Python >= 3.12 (drake wheels); found " + sys.version.split()[0])'
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	@touch $(STAMP)

# The suite on every core (pytest-xdist; a module's tests stay on one worker, so its
# module-scoped fixtures are built once).
XDIST := -n auto --dist loadscope
# Bytecode caching on for the suite, whatever the shell says: with PYTHONDONTWRITEBYTECODE
# set, every xdist worker re-parses and re-rewrites (pytest's asserts) each test module, and
# every worker process and CLI subprocess recompiles our sources, on every run.
PYTEST := env -u PYTHONDONTWRITEBYTECODE $(BIN)/python -m pytest

test: $(STAMP)
	$(PYTEST) $(XDIST)

# Everything but the slow tests: each that costs 1 CPU-second or more, or uses a fixture that
# does (whole studies and analyses, Drake closed loops over full cycles, fuzzing, cold
# compiles, worker pools, the browser), by the measured weights in tests/helpers/scheduling.py
# (conftest.py marks them), and those marked slow in their files.
test-fast: $(STAMP)
	$(PYTEST) $(XDIST) -m "not slow"

study: $(STAMP)
	$(BIN)/armopt run studies/trallfa_counterweight.yaml --workers 2 --resume

# Claim 3 (the decoupled waist) again, then docs/findings.md from every claim's findings; the
# numbers its docs/findings/decoupled_waist/FINDINGS.md quotes are then checked by hand.
claim3: $(STAMP)
	$(BIN)/armopt run studies/paper/decoupled_waist.yaml
	$(BIN)/python scripts/build_findings.py

lint: $(STAMP)
	$(BIN)/ruff check armopt design models optimisation tests benchmarks
	$(BIN)/ruff format --check armopt design models optimisation tests benchmarks

format: $(STAMP)
	$(BIN)/ruff format armopt design models optimisation tests benchmarks
	$(BIN)/ruff check --fix armopt design models optimisation tests benchmarks

bench: $(STAMP)
	$(BIN)/python -m benchmarks.run

# Peak memory of a closed-loop sweep at 1,000 and 10,000 designs (several minutes).
bench-memory: $(STAMP)
	$(BIN)/python -m benchmarks.memory

clean:
	rm -rf $(VENV) build *.egg-info
