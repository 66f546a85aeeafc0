# Two commands: `make train` and `make test`. Both create .venv when it is missing.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: train test test-fast lint bench mutation clean-venv

$(STAMP): pyproject.toml constraints.txt
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -c constraints.txt -e ".[dev]"
	touch $(STAMP)

train: $(STAMP)
	$(BIN)/python -m sfw_rl.train +experiment=sac_default

# Tests run in TEST_WORKERS processes (pytest-xdist; each test is single-threaded, see tests/conftest.py),
# handed out one at a time so a long test never holds up a queue. TEST_WORKERS=0 runs them in this process.
TEST_WORKERS ?= 2
PYTEST := $(BIN)/python -m pytest -n $(TEST_WORKERS) --dist worksteal

test: $(STAMP)
	$(PYTEST)

test-fast: $(STAMP)  # the unit tests only (no integration marker): a few minutes
	$(PYTEST) -m "not integration"

lint: $(STAMP)
	$(BIN)/ruff check .

bench: $(STAMP)
	$(BIN)/python -m sfw_rl.bench all

# Mutation check of the core modules ([tool.mutmut] in pyproject.toml): mutates sim/sfm, planner/sfw,
# envs/reward, envs/observation, metrics, stats and checkpoint, runs the fast hand-checked tests against each
# mutant and prints the survivors. Not part of `make test` (tens of minutes on 2 cores). One module:
# make mutation MUTANTS='sfw_rl.envs.reward*'   (mutmut show <name> prints a survivor's diff)
MUTATION_JOBS ?= 2
MUTANTS ?=
mutation: $(STAMP)
	$(BIN)/mutmut run --max-children $(MUTATION_JOBS) $(MUTANTS) || true
	@echo "surviving mutants (mutmut show <name> for the diff):"
	$(BIN)/mutmut results

clean-venv:
	rm -rf $(VENV)
