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

# The npm packages package-lock.json pins: the live preview's editor and bundler (`npm run build` writes
# server/web/static/preview/) and axe-core for the browser tests' accessibility scan.
$(NODE_STAMP): package.json package-lock.json $(wildcard web/preview/*)
	@if [ -n "$${SHADERGRADE_NO_BROWSER:-}" ]; then echo "SHADERGRADE_NO_BROWSER: npm packages not installed, live preview not built"; \
	else npm ci --no-audit --no-fund && npm run build && touch $(NODE_STAMP); fi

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
