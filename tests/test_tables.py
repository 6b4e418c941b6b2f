"""The committed Parquet tables read alike in every tool: "none" is a null, never a float NaN.

pandas skips NaN and null alike. SQL engines and Arrow do not: DuckDB and polars sort a NaN above
every number and count it in a median, and Arrow's mean of a column with a NaN is NaN. So each
numeric column's median and mean are taken here with pyarrow as those engines take them (nulls
dropped, NaN kept as a value) and with pandas, and must agree.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq
import pytest

import aql.runs.engine as engine
from aql.runs.spec import parse_spec

ROOT = Path(__file__).resolve().parents[1]
TABLES = sorted((ROOT / "data" / "sweeps").glob("*.parquet"))


def sql_median(column: pa.ChunkedArray) -> float:
    """The median as DuckDB's ``median`` and polars' ``median`` take it: nulls dropped, a NaN a value
    above every number."""
    values = pc.drop_null(column).to_numpy(zero_copy_only=False).astype(float)
    if not len(values):
        return math.nan
    values = np.sort(values)  # numpy, like DuckDB, sorts NaN last
    middle = len(values) // 2
    return float(values[middle]) if len(values) % 2 else float((values[middle - 1] + values[middle]) / 2)


def same(a: float, b: float, rel: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or a == pytest.approx(b, rel=rel, abs=rel)


def test_there_are_committed_tables():
    assert {p.name for p in TABLES} >= {"map_ensemble.parquet", "stochastic.parquet",
                                        "factorial_reconstruction.parquet", "statistics.parquet"}


@pytest.mark.parametrize("path", TABLES, ids=lambda p: p.name)
def test_medians_and_means_agree_between_arrow_and_pandas(path):
    table = pq.read_table(path)
    frame = pd.read_parquet(path)
    checked, differ = 0, []
    for name, column in zip(table.column_names, table.columns):
        if not (pa.types.is_floating(column.type) or pa.types.is_integer(column.type)):
            continue
        checked += 1
        rel = 1e-5 if column.type == pa.float32() else 1e-12  # pandas sums float32 in float32
        median_pandas = float(frame[name].median())
        mean_arrow = pc.mean(column).as_py()
        mean_arrow = math.nan if mean_arrow is None else mean_arrow
        if not (same(sql_median(column), median_pandas, rel)
                and same(mean_arrow, float(frame[name].mean()), rel)):
            differ.append(f"{name} (median {sql_median(column)} vs {median_pandas}, mean {mean_arrow})")
    assert checked, f"{path.name}: no numeric column"
    assert not differ, f"{path.name}: Arrow and pandas disagree on {differ}"


@pytest.mark.parametrize("path", TABLES, ids=lambda p: p.name)
def test_no_float_column_holds_nan(path):
    table = pq.read_table(path)
    nan = [n for n, c in zip(table.column_names, table.columns)
           if pa.types.is_floating(c.type) and pc.any(pc.is_nan(c)).as_py()]
    assert not nan, f"{path.name}: NaN where a null belongs in {nan}"


def test_the_engine_writes_a_run_that_never_converges_as_null(tmp_path):
    spec = parse_spec({"name": "never", "maps": ["fig3_reconstruction"], "algorithms": ["aql"],
                       "seeds": "0-1", "episodes": 20})
    sweep = engine.run_sweep(spec, tmp_path / "store", jobs=1)
    path, rows = engine.write_runs(sweep)
    column = pq.read_table(path, columns=["convergence_stable"]).column(0)
    assert rows == 2 and column.null_count == 2  # 20 episodes are far too few on the reconstruction
    assert pd.read_parquet(path)["convergence_stable"].isna().all()


def test_nan_to_null_leaves_numbers_and_other_columns_alone():
    table = pa.table({"x": [1.5, math.nan, None], "n": [1, 2, 3], "s": ["a", "b", "c"]})
    out = engine.nan_to_null(table)
    assert out.column("x").to_pylist() == [1.5, None, None]
    assert out.column("n").to_pylist() == [1, 2, 3] and out.column("s").to_pylist() == ["a", "b", "c"]
    assert out.schema == table.schema


# --- the codebook, data/README.md -------------------------------------------------------------

def test_the_codebook_is_rendered_from_the_code():
    from aql.report import codebook

    assert codebook.CODEBOOK.read_text(encoding="utf-8") == codebook.render(), \
        "data/README.md is out of date: run python -m aql.report.codebook"


@pytest.mark.parametrize("path", TABLES, ids=lambda p: p.name)
def test_every_column_of_a_committed_table_is_in_the_codebook(path):
    from aql.report import codebook

    names = codebook.documented(path.name)
    text = codebook.CODEBOOK.read_text(encoding="utf-8")
    missing = [c for c in pq.read_schema(path).names if not codebook.matches(c, names)]
    assert not missing, f"{path.name}: columns not in data/README.md: {missing}"
    for name in names:
        assert f"| `{name}` |" in text, name


def test_the_codebook_matches_pair_columns_and_nothing_else():
    from aql.report.codebook import matches

    assert matches("updates_394_1", ["updates_<s>_<a>"])
    assert matches("q_67_1_sd", ["q_<s>_<a>_sd"])
    assert not matches("q_67_1_sd", ["q_<s>_<a>"]) and not matches("updates_x_1", ["updates_<s>_<a>"])
