# The two commands of the README. Each creates the project's virtual
# environment (.venv, from environment.txt) on first use and reuses it after.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed-stamp
SEEDS ?= 0-999

.PHONY: reproduce test benchmark lock clean

$(STAMP): environment.txt requirements.lock pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -r environment.txt -c requirements.lock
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

## Regenerate requirements.lock: environment.txt into a fresh venv (build/lock-venv), then pip freeze.
lock:
	$(PYTHON) -m venv --clear build/lock-venv
	build/lock-venv/bin/python -m pip install --quiet --disable-pip-version-check -r environment.txt
	{ sed '/^[^#]/,$$d' requirements.lock; build/lock-venv/bin/python -m pip freeze --exclude-editable; } > build/requirements.lock
	mv build/requirements.lock requirements.lock

clean:
	rm -rf build
