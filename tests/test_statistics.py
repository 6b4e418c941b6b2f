"""The statistics study: written with a sidecar naming its worlds, read back only for those worlds."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from aql.analysis import statistics
from aql.paths import PAPER_MAP

TINY = "..FG\n.F..\nS...\n"


@pytest.fixture
def worlds(tmp_path):
    tiny = tmp_path / "tiny.txt"
    tiny.write_text(TINY)
    return [{"name": "tiny, default", "map": str(tiny), "options": {}, "key": "tiny-default"},
            {"name": "tiny, #4", "map": str(tiny), "options": {"q_normal_on_fail": True},
             "key": "tiny-4"}]


def test_a_study_reads_back_as_it_was_run(tmp_path, worlds):
    table = tmp_path / "statistics.parquet"
    runs = statistics.write_study(table, worlds, 10, 7, tmp_path / "store")
    assert len(runs) == 2 * 2 * 10
    recorded = json.loads(table.with_suffix(".json").read_text())["parameters"]
    assert recorded["worlds"][1] == {"name": "tiny, #4", "map": worlds[1]["map"],
                                     "options": {"q_normal_on_fail": True}}
    back = statistics.read_study(table, worlds, 10, 7)
    pd.testing.assert_frame_equal(back, runs)
    # the same as running the worlds afresh, in another store
    again = statistics.run_worlds(worlds, 10, 7, tmp_path / "other")
    pd.testing.assert_frame_equal(back, again)
    # the two readings really differ, so the worlds are told apart
    assert not back[back.world == "tiny, #4"]["q_normal_on_fail"].eq(False).any()


@pytest.mark.parametrize("change, named", [
    (lambda w, n, r: (w, 20, r), "n_seeds"),
    (lambda w, n, r: (w, n, 8), "root_seed"),
    (lambda w, n, r: (w[:1], n, r), "worlds"),
    (lambda w, n, r: ([w[0], {**w[1], "options": {"q_normal_on_fail": False}}], n, r), "worlds"),
    (lambda w, n, r: ([{**w[0], "map": str(PAPER_MAP)}, w[1]], n, r), "worlds"),
])
def test_a_study_of_other_worlds_is_refused_naming_what_differs(tmp_path, worlds, change, named):
    table = tmp_path / "statistics.parquet"
    statistics.write_study(table, worlds, 10, 7, tmp_path / "store")
    with pytest.raises(statistics.StudyMismatch, match=f"run for {named} = "):
        statistics.read_study(table, *change(worlds, 10, 7))


def test_a_study_missing_runs_or_its_sidecar_is_refused(tmp_path, worlds):
    table = tmp_path / "statistics.parquet"
    runs = statistics.write_study(table, worlds, 10, 7, tmp_path / "store")
    runs.iloc[:-1].to_parquet(table, index=False)
    with pytest.raises(statistics.StudyMismatch, match="tiny, #4, aql: 9 runs, not 10"):
        statistics.read_study(table, worlds, 10, 7)
    table.with_suffix(".json").unlink()
    with pytest.raises(statistics.StudyMismatch, match="make study-statistics"):
        statistics.read_study(table, worlds, 10, 7)
