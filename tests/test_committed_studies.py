"""The committed studies' tables (data/sweeps/NAME.parquet, from ``make studies``) are what this code
computes: for each, runs drawn by a fixed seed are computed again here and compared with their
rows, every column of the run's row. The tables are
hours of runs that ``make reproduce`` does not recompute; this is what says they still hold."""

from __future__ import annotations

import math
import random

import pyarrow.parquet as pq
import pytest

from aql.config import Config
from aql.paths import SWEEPS_DIR
from aql.runs.records import run_row
from aql.runs.spec import load_spec

STUDIES = sorted(p.stem for p in SWEEPS_DIR.glob("*.parquet") if p.with_suffix(".yaml").exists())
DRAWS = 3  # runs per study


def test_the_studies_are_found():
    assert {"map_ensemble", "inference_stage_one", "stochastic", "factorial_reconstruction"} <= set(STUDIES)


def same(computed, stored) -> bool:
    def missing(v):
        return v is None or (isinstance(v, float) and math.isnan(v))

    return (missing(computed) and missing(stored)) or computed == stored


@pytest.mark.parametrize("name", STUDIES)
def test_drawn_runs_of_a_committed_study_are_computed_again_the_same(name):
    spec = load_spec(SWEEPS_DIR / f"{name}.yaml")
    points = spec.points()
    draw = random.Random(f"{name}-2008")
    for point in draw.sample(points, DRAWS):
        task = spec.tasks_of(point)[0]
        seed = draw.choice(task.seeds)
        record = point.source.runner(task.algorithm, task.config, task.root_seed, task.tracked_pairs)(seed)
        filters = [("map_sha", "=", point.source.sha), ("reading", "=", point.reading),
                   ("algorithm", "=", point.algorithm), ("seed", "=", seed)]
        rows = pq.read_table(SWEEPS_DIR / f"{name}.parquet", filters=filters).to_pandas()
        for field in Config.names():
            if field in rows:
                rows = rows[rows[field] == getattr(point.config, field)]
        where = f"{name}: {point.source.name}, {point.reading}, {point.algorithm}, seed {seed}"
        assert len(rows) == 1, f"{where}: {len(rows)} rows in the table"
        stored = rows.iloc[0]
        differ = [column for column, value in run_row(record).items() if not same(value, stored[column])]
        assert differ == [], f"{where}: {', '.join(differ)} differ from the committed table"
