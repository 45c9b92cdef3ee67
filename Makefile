# Two commands on a fresh machine: `make run` and `make test`. Both create .venv on first use.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: run test lint typecheck unit clean

NATIVE_SRC := native/pyproject.toml native/CMakeLists.txt $(wildcard native/src/*.cpp)

# The compiled kernels (native/, model/native.py) are built against the Pinocchio just
# installed, hence without build isolation (their build tools come with the dev extra).
$(STAMP): pyproject.toml $(NATIVE_SRC)
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[dev]"
	$(BIN)/python -m pip install --quiet --no-build-isolation ./native
	touch $(STAMP)

run: $(STAMP)
	$(BIN)/quadarm reproduce --out runs/latest

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks examples
	$(BIN)/ruff format --check src tests benchmarks examples

typecheck: $(STAMP)
	$(BIN)/mypy

unit: $(STAMP)
	QUADARM_REQUIRE_NATIVE=1 MUJOCO_GL=egl $(BIN)/pytest -q

test: lint typecheck unit

clean:
	rm -rf $(VENV) .pytest_cache .mypy_cache .ruff_cache
