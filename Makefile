# Set-up and the two everyday jobs. `make eval` and `make test` create .venv on first use.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
# torch is pinned to the CPU wheel that lies on the project's machines (see README).
EXTRAS := train,eval,dev

.PHONY: eval test lint bench install extras

$(BIN)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet "torch==2.13.0" -e ".[$(EXTRAS)]"
	touch $@

install: $(BIN)/.installed

# the MARL libraries of examples/ (TorchRL, SuperSuit in .venv; RLlib, BenchMARL in .venvs/)
extras: $(BIN)/.installed
	PYTHON=$(BIN)/python BASE_PYTHON=$(PYTHON) bash examples/install_extras.sh

eval: $(BIN)/.installed
	$(BIN)/python -m eval

test: extras
	$(BIN)/python -m pytest

lint: $(BIN)/.installed
	$(BIN)/ruff check . && $(BIN)/ruff format --check .

bench: $(BIN)/.installed
	$(BIN)/python tools/bench_env.py
	$(BIN)/python tools/bench_vector.py
