# rfsea-gen: `make generate` and `make test` are all a new user needs.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: all generate test check bench dist clean

all: generate

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test,plot]'
	touch $(STAMP)

generate: $(STAMP)
	$(BIN)/rfsea-gen generate derive/*.toml

check: $(STAMP)
	$(BIN)/rfsea-gen generate --check derive/*.toml

# on every core (pytest-xdist); a single test file runs as plain pytest
test: $(STAMP)
	$(BIN)/python -m pytest -n auto

# dist/: the sdist, and the wheel built from it (both without build isolation)
dist: $(STAMP)
	rm -rf dist
	$(BIN)/python -c "from setuptools import build_meta as b; b.build_sdist('dist')"
	$(BIN)/python -m pip wheel --quiet --no-deps --no-build-isolation --no-index -w dist dist/*.tar.gz

bench: $(STAMP)
	for b in bench/*.py; do echo "== $$b"; $(BIN)/python $$b || exit 1; done

clean:
	rm -rf $(VENV) build dist *.egg-info .pytest_cache .hypothesis
