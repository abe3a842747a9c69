# Two set-up commands for a fresh machine (see README.md):
#   make paper   installs into .venv (created when missing) and reproduces the paper
#   make test    installs into .venv (created when missing) and runs the test suite
PYTHON ?= python3
VENV ?= .venv
OUT ?= results/paper
STAMP := $(VENV)/.drake_ff-installed

.PHONY: paper test test-all bench lint

$(STAMP): pyproject.toml
	test -x $(VENV)/bin/python || $(PYTHON) -m venv $(VENV)
	$(VENV)/bin/python -m pip install --upgrade pip
	$(VENV)/bin/python -m pip install -e '.[test]'
	touch $(STAMP)

paper: $(STAMP)
	$(VENV)/bin/drake-ff paper --out $(OUT)

test: $(STAMP)
	$(VENV)/bin/python -m pytest -q

test-all: $(STAMP)
	$(VENV)/bin/python -m pytest -q -m ''

bench: $(STAMP)
	$(VENV)/bin/drake-ff bench

lint: $(STAMP)
	$(VENV)/bin/ruff check . && $(VENV)/bin/ruff format --check .
