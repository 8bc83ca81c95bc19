PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
# Every tool and library `make test` and `make demo` install, pinned (pip-compile from the
# ranges in pyproject.toml); `make lock` refreshes it, `make test-latest` tries the newest.
LOCK := requirements-dev.lock
PIP_VERSION := 26.3.1
COMPILE := pip-compile --quiet --strip-extras --allow-unsafe --no-emit-index-url \
	--no-emit-find-links --extra test --extra ros --output-file $(LOCK) pyproject.toml

.PHONY: demo test test-slow test-latest lint typecheck kernels pytest bench lock clean

$(BIN)/python:
	$(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet pip==$(PIP_VERSION)

# The venv holds exactly the lock: the package itself is installed without dependencies and
# built with the lock's setuptools (no build isolation, so no unpinned build tools either).
$(STAMP): $(BIN)/python pyproject.toml $(LOCK)
	$(BIN)/python -m pip install --quiet -r $(LOCK)
	$(BIN)/python -m pip install --quiet --no-deps --no-build-isolation -e .
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/terratrac reproduce --out results/

lint: $(STAMP)
	$(BIN)/ruff check src tests bench
	$(BIN)/ruff format --check src tests bench
	$(BIN)/lint-imports

typecheck: $(STAMP)
	$(BIN)/mypy --strict src

# numba's kernels compiled into their disk cache (40-50 s on one core the first time).
kernels: $(STAMP)
	$(BIN)/terratrac compile-kernels

# `make test` skips the tests marked slow (under 5 minutes on 2 cores); CI runs them too.
# Both run on two pytest-xdist workers (the machines here have 2 cores); a module's tests
# stay on one worker (--dist loadscope), so its module-scoped fixtures are built once.
# `make pytest XDIST=` runs them in one process.
XDIST ?= -n 2 --dist loadscope
pytest: $(STAMP)
	$(BIN)/pytest -m "not slow" $(XDIST)

test-slow: $(STAMP)
	$(BIN)/pytest -m slow $(XDIST)

# The kernels compile on one core while the linters run on the other, so the tests load them
# from the cache instead of compiling them one by one.
test: $(STAMP)
	$(MAKE) --no-print-directory -j2 --output-sync=target kernels lint typecheck
	$(MAKE) --no-print-directory pytest

bench: $(STAMP)
	$(BIN)/python bench/run.py

# Refresh the pins to the newest releases the ranges in pyproject.toml allow; review the
# diff and run `make test` before committing it.
lock: $(STAMP)
	$(BIN)/$(COMPILE) --upgrade

# The suite on the newest releases, in a venv of its own (not in CI): an upgrade is a
# decision taken on its result, not a surprise in a fresh clone.
test-latest:
	rm -rf .venv-latest
	$(PY) -m venv .venv-latest
	.venv-latest/bin/python -m pip install --quiet --upgrade pip
	.venv-latest/bin/python -m pip install --quiet --upgrade -e '.[test,ros]'
	.venv-latest/bin/ruff check src tests bench
	.venv-latest/bin/ruff format --check src tests bench
	.venv-latest/bin/lint-imports
	.venv-latest/bin/mypy --strict src
	.venv-latest/bin/pytest -m "not slow"

clean:
	rm -rf $(VENV) .venv-latest results .pytest_cache .mypy_cache .ruff_cache
