# The two commands of the README. Each creates the project's virtual
# environment (.venv, from environment.txt) on first use and reuses it after.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed-stamp
SEEDS ?= 0-999

.PHONY: reproduce test benchmark clean

$(STAMP): environment.txt pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -r environment.txt
	touch $(STAMP)

## The main job: every notebook through papermill (data/, figures/, notebooks/), then the headline table.
reproduce: $(STAMP)
	$(PY) -m aql reproduce
	mkdir -p build
	$(PY) -m aql run --algorithm ql --algorithm aql --seeds $(SEEDS) --out build/headline.csv
	$(PY) -m aql summary build/headline.csv

## The test suite.
test: $(STAMP)
	$(PY) -m pytest

benchmark: $(STAMP)
	$(PY) benchmarks/speed.py

clean:
	rm -rf build
