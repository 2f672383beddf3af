# make run: set everything up, then start the grading service (http://127.0.0.1:8000).  make test: set everything up, then run the suite.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed-stamp
NODE_STAMP := node_modules/.installed-stamp

.PHONY: run test setup system-deps lint bench bench-batch clean

setup: system-deps $(STAMP) $(NODE_STAMP)

system-deps:
	@bash scripts/system-deps.sh

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[dev,server]'
	touch $(STAMP)

# axe-core for the browser tests' accessibility scan, at the version package-lock.json pins.
$(NODE_STAMP): package.json package-lock.json
	@if [ -n "$${SHADERGRADE_NO_BROWSER:-}" ]; then echo "SHADERGRADE_NO_BROWSER: axe-core not installed"; \
	else npm ci --no-audit --no-fund && touch $(NODE_STAMP); fi

run: setup
	SHADERGRADE_DEV=1 $(VENV)/bin/shadergrade serve

lint: setup
	$(PY) -m ruff check .
	$(PY) -m mypy

test: lint
	$(PY) -m pytest

bench: setup
	$(PY) benchmarks/floor.py

bench-batch: setup
	$(PY) benchmarks/batch_throughput.py

clean:
	rm -rf $(VENV) .pytest_cache .mypy_cache .ruff_cache node_modules
