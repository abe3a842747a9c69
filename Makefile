# Two set-up commands for a fresh machine (see README.md):
#   make paper   installs drake_ff's runtime dependencies into .venv (created when
#                missing) and reproduces the paper
#   make test    installs drake_ff with its test extra into .venv and runs the tests
#   make docs    builds the manual (docs/_build/html), warnings as errors
#   make measurements  reruns the manual's measured tables (docs/measured/*.md;
#                ONLY=NAME for one job or fragment, WORKERS=N)
PYTHON ?= python3
VENV ?= .venv
OUT ?= results/paper
# One stamp per install, so that `make paper` never pulls in the test extra and
# `make test` adds it on top of the runtime install.
RUNTIME_STAMP := $(VENV)/.drake_ff-runtime
TEST_STAMP := $(VENV)/.drake_ff-test

.PHONY: paper test test-all bench lint docs measurements

$(RUNTIME_STAMP): pyproject.toml
	test -x $(VENV)/bin/python || $(PYTHON) -m venv $(VENV)
	$(VENV)/bin/python -m pip install --upgrade pip
	$(VENV)/bin/python -m pip install -e .
	touch $(RUNTIME_STAMP)

$(TEST_STAMP): $(RUNTIME_STAMP)
	$(VENV)/bin/python -m pip install -e '.[test]'
	touch $(TEST_STAMP)

paper: $(RUNTIME_STAMP)
	$(VENV)/bin/drake-ff paper --out $(OUT)

bench: $(RUNTIME_STAMP)
	$(VENV)/bin/drake-ff bench

test: $(TEST_STAMP)
	$(VENV)/bin/python -m pytest -q

test-all: $(TEST_STAMP)
	$(VENV)/bin/python -m pytest -q -m ''

docs: $(TEST_STAMP)
	$(VENV)/bin/python -m sphinx -W -b html docs docs/_build/html

WORKERS ?= 1
measurements: $(RUNTIME_STAMP)
	$(VENV)/bin/python docs/measure.py --workers $(WORKERS) $(if $(ONLY),--only $(ONLY))

lint: $(TEST_STAMP)
	$(VENV)/bin/ruff check . && $(VENV)/bin/ruff format --check .
