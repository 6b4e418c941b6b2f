# The two commands of the README. Each creates the project's virtual
# environment (.venv, from environment.txt) on first use and reuses it after.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed-stamp
SEEDS ?= 0-999
STORE ?= build/sweeps

.PHONY: help reproduce test benchmark lock clean studies study-inference study-map-ensemble study-factorial-reconstruction study-factorial-ensemble study-stochastic study-statistics

.DEFAULT_GOAL := help

## This list: every target with the comment above it (a bare `make` shows it and builds nothing).
help:
	@echo "make TARGET, where TARGET is one of:"
	@awk '/^## /{doc = doc (doc ? " " : "") substr($$0, 4); next} \
	     /^[a-z][a-z0-9-]*:/ {name = $$0; sub(/:.*/, "", name); printf "  %-32s %s\n", name, doc; doc = ""; next} \
	     {doc = ""}' $(MAKEFILE_LIST)

$(STAMP): environment.txt requirements.lock pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -r environment.txt -c requirements.lock
	touch $(STAMP)

## The main job: every notebook through papermill (data/, figures/, notebooks/), then the headline table.
reproduce: $(STAMP)
	$(PY) -m aql reproduce
	$(PY) -m aql.notebook.readme
	mkdir -p build
	$(PY) -m aql run --algorithm ql --algorithm aql --seeds $(SEEDS) --out build/headline.csv
	$(PY) -m aql summary build/headline.csv

## The test suite.
test: $(STAMP)
	$(PY) -m pytest

## The benchmarks, timings of this machine (never part of reproduce): benchmarks/speed.py writes data/benchmark.csv,
## the README's speed table; benchmarks/cost.py writes data/cost.csv, a training step with and without the
## fail-value bookkeeping on the same trajectories (the claims ledger's cost claim).
benchmark: $(STAMP)
	$(PY) benchmarks/speed.py
	$(PY) benchmarks/cost.py

## The studies too large for make reproduce. Each runs its spec (data/sweeps/NAME.yaml) into a
## resumable store ($(STORE)/NAME) and writes the per-run table the notebooks read,
## data/sweeps/NAME.parquet. Interrupted, the same command goes on where it stopped.
studies: study-map-ensemble study-factorial-reconstruction study-factorial-ensemble study-inference study-stochastic study-statistics

study-map-ensemble: $(STAMP)
	$(PY) -m aql sweep data/sweeps/map_ensemble.yaml --out $(STORE)/map_ensemble --table data/sweeps/map_ensemble.parquet

study-factorial-reconstruction: $(STAMP)
	$(PY) -m aql sweep data/sweeps/factorial_reconstruction.yaml --out $(STORE)/factorial_reconstruction --table data/sweeps/factorial_reconstruction.parquet

## The map ensemble's candidate maps, which the factorial below is run on (the readings notebook
## reads it): those where some Q-learning reading matches all of Q-learning's observations read as
## aql.analysis.inference.ENSEMBLE_CANDIDATES (3 of the 4 pairs never visited, literally).
study-factorial-ensemble: $(STAMP)
	$(PY) -m aql.analysis.inference candidates data/sweeps/map_ensemble.parquet data/sweeps/map_ensemble.yaml data/sweeps/candidate_maps
	$(PY) -m aql sweep data/sweeps/factorial_ensemble.yaml --out $(STORE)/factorial_ensemble --table data/sweeps/factorial_ensemble.parquet

## The inference (notebooks/inference.ipynb), in three sweeps that each resume where they stopped.
## Stage one: Q-learning on 1,000 generated maps under its four readings (#3, #9). Stage two: the
## accelerated algorithm under #4 x #10 on every (map, #3, #9) cell stage one passes under any
## observation set. The screen: the full factorial of #4-#8 and #10 on 8 of those maps, whose
## effects and design check the notebook reads. The specs of the last two are written from stage
## one's table (deterministically).
study-inference: $(STAMP)
	$(PY) -m aql sweep data/sweeps/inference_stage_one.yaml --out $(STORE)/inference_stage_one --table data/sweeps/inference_stage_one.parquet
	$(PY) -m aql.analysis.inference stage-two data/sweeps/inference_stage_one.parquet data/sweeps/inference_stage_two.yaml
	$(PY) -m aql sweep data/sweeps/inference_stage_two.yaml --out $(STORE)/inference_stage_two --table data/sweeps/inference_stage_two.parquet
	$(PY) -m aql.analysis.inference screen data/sweeps/inference_stage_one.parquet data/sweeps/inference_screen.yaml
	$(PY) -m aql sweep data/sweeps/inference_screen.yaml --out $(STORE)/inference_screen --table data/sweeps/inference_screen.parquet
	$(PY) -m aql.analysis.inference effects data/sweeps/inference_stage_one.parquet data/sweeps/inference_screen.parquet data/sweeps/inference_screen_effects.csv

## The nondeterministic world (notebooks/stochastic.ipynb): the main study on five maps, then the reading
## the inference favours (#4 and #10) on those maps and in the paper's most probable world, the same slips.
study-stochastic: $(STAMP)
	$(PY) -m aql sweep data/sweeps/stochastic.yaml --out $(STORE)/stochastic --table data/sweeps/stochastic.parquet
	$(PY) -m aql.analysis.stochastic curves $(STORE)/stochastic data/sweeps/stochastic_curves.parquet
	$(PY) -m aql.analysis.stochastic measures $(STORE)/stochastic data/sweeps/stochastic_measures.parquet
	$(PY) -m aql.analysis.stochastic examples $(STORE)/stochastic data/sweeps/stochastic_examples.parquet --map fig3_reconstruction
	$(PY) -m aql sweep data/sweeps/stochastic_favoured.yaml --out $(STORE)/stochastic_favoured --table data/sweeps/stochastic_favoured.parquet
	$(PY) -m aql.analysis.stochastic curves $(STORE)/stochastic_favoured data/sweeps/stochastic_favoured_curves.parquet
	$(PY) -m aql.analysis.stochastic measures $(STORE)/stochastic_favoured data/sweeps/stochastic_favoured_measures.parquet

## The statistics notebook's worlds, 1,000 seeds each (data/sweeps/statistics.parquet): they follow the
## readings notebook's factorial and the inference's most consistent cells, so run this after those.
study-statistics: $(STAMP)
	$(PY) -m aql.analysis.statistics study --table data/sweeps/statistics.parquet --store $(STORE)

## Regenerate requirements.lock: environment.txt into a fresh venv (build/lock-venv), then pip freeze.
lock:
	$(PYTHON) -m venv --clear build/lock-venv
	build/lock-venv/bin/python -m pip install --quiet --disable-pip-version-check -r environment.txt
	{ sed '/^[^#]/,$$d' requirements.lock; build/lock-venv/bin/python -m pip freeze --exclude-editable; } > build/requirements.lock
	mv build/requirements.lock requirements.lock

## Remove build/: sweep stores, reruns, notebooks that failed.
clean:
	rm -rf build
