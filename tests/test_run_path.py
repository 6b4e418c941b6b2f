"""The run path: aql.runs.arrow builds the Arrow arrays pa.array would, without importing pandas;
aql run loads no pandas, no scipy.linalg and no Gymnasium; a small sweep stays in the process."""

from __future__ import annotations

import io
import json
import subprocess
import sys
import textwrap

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from aql.runs import arrow
from aql.runs.engine import compute_task, explode_episodes, run_sweep
from aql.learners.record import EPISODE_ARRAYS
from aql.runs.spec import make_spec, result_code_fingerprint
from aql.runs.store import read_partition
from aql.world.grid import parse_map

TINY = parse_map("S..\n.F.\n..G\n", "<3x3>")


def parquet_bytes(table: pa.Table) -> bytes:
    """The table as Parquet: the same bytes for the same types and values (NaN included)."""
    sink = io.BytesIO()
    pq.write_table(table, sink, compression="zstd")
    return sink.getvalue()


def same_array(ours: pa.Array, theirs: pa.Array) -> bool:
    return ours.type == theirs.type and parquet_bytes(pa.table({"x": ours})) == \
        parquet_bytes(pa.table({"x": theirs}))


SCALAR_LISTS = {
    "ints": [3, 0, -7, 2**62],
    "ints and nulls": [1, None, 5],
    "ints and floats": [1, 2.5, 3],
    "floats, NaN and nulls": [1.0, float("nan"), None, -0.0],
    "numpy float64 scalars": [np.float64(1.5), 2.0],
    "numpy int64 scalars": [np.int64(4), 7],
    "bools and nulls": [True, False, None, True, True, False, False, True, True],
    "strings and nulls": ["goal", "", None, "fail é"],
    "only nulls": [None, None],
    "empty": [],
    # handed on to pa.array: the types it infers for these are its own
    "numpy int32 scalars": [np.int32(1), np.int32(2)],
    "floats and bools": [1.5, True],
}


@pytest.mark.parametrize("name", SCALAR_LISTS)
def test_scalars_as_pa_array_types_and_stores_them(name):
    values = SCALAR_LISTS[name]
    assert same_array(arrow.array(values), pa.array(values))


@pytest.mark.parametrize("dtype", [np.int8, np.int32, np.int64, np.uint16, np.float32, np.float64,
                                   np.bool_])
def test_numpy_arrays_and_lists_of_them_as_pa_array(dtype):
    rng = np.random.default_rng(0)
    pieces = [(rng.random(n) * 50).astype(dtype) for n in (3, 0, 17, 1)]
    assert same_array(arrow.array(pieces[2]), pa.array(pieces[2]))
    assert same_array(arrow.array(pieces), pa.array(pieces))


def test_object_arrays_of_strings_and_mixed_list_dtypes():
    names = np.array(["goal", "fail", "goal"], dtype=object)
    assert same_array(arrow.array(names), pa.array(names))
    mixed = [np.array([1, 2]), np.array([0.5])]  # pa.array's promotion, not ours
    assert same_array(arrow.array(mixed), pa.array(mixed))


def test_strings_of_codes_and_back_to_numpy():
    codes = np.array([2, 0, 1, 1, 3, 0], dtype=np.int8)
    names = ("goal", "fail", "", "a longer name")
    expected = pa.array(np.array(names, dtype=object)[codes])
    assert same_array(arrow.strings_of_codes(codes, names), expected)
    column = pa.chunked_array([pa.array([1.5, 2.5]), pa.array([3.5])])
    assert arrow.to_numpy(column).tolist() == [1.5, 2.5, 3.5]
    sliced = pa.array([True, False, True, True, False, True, False, False, True]).slice(3, 5)
    assert arrow.to_numpy(sliced).tolist() == [True, False, True, False, False]
    assert arrow.to_numpy(pa.array(np.arange(10, dtype=np.int16)).slice(4, 3)).tolist() == [4, 5, 6]


def test_list_values_and_offsets_of_a_slice():
    lists = pa.array([[1, 2], [3], [], [4, 5, 6]]).slice(1, 3)
    assert arrow.list_offsets(lists).tolist() == [2, 3, 3, 6]
    assert arrow.list_values(lists).to_pylist() == [3, 4, 5, 6]


def test_a_task_partition_is_what_pa_array_made_of_it(tmp_path):
    spec = make_spec([TINY], ["aql"], range(4), record_episodes=tuple(EPISODE_ARRAYS),
                     batch_seeds=4)
    sweep = run_sweep(spec, tmp_path / "store", jobs=1)
    key = sweep.keys[0][0]
    task = sweep.tasks[key]
    ours = read_partition(sweep.parts, key, task.seeds)
    with pytest.MonkeyPatch.context() as patch:  # the same task through pa.array
        patch.setattr(arrow, "array", pa.array)
        compute_task(task, key, str(tmp_path / "theirs"), result_code_fingerprint())
    theirs = read_partition(tmp_path / "theirs", key, task.seeds)
    assert ours.schema == theirs.schema
    assert parquet_bytes(ours) == parquet_bytes(theirs)
    tidy = explode_episodes(next(sweep.task_tables())[1])
    assert tidy.column("outcome").type == pa.string()
    assert tidy.num_rows == 4 * task.config.episodes


def test_aql_run_loads_no_pandas_scipy_linalg_or_gymnasium(tmp_path):
    code = textwrap.dedent(f"""
        import json, sys
        from aql.cli import main
        for workers in ("1", "2"):
            assert main(["run", "--algorithm", "ql", "--seeds", "0-3", "--episodes", "3",
                         "--batch-seeds", "1", "--workers", workers,
                         "--out", {str(tmp_path)!r} + "/t.parquet", "--quiet"]) == 0
        print(json.dumps(sorted(sys.modules)))
    """)
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    loaded = set(json.loads(result.stdout))
    assert {"numba", "pyarrow.parquet"} <= loaded  # it did run and write
    assert not loaded & {"pandas", "scipy.linalg", "cffi", "gymnasium", "pyarrow.dataset"}


class PoolStarted(Exception):
    """Raised in place of starting worker processes."""


def no_pool(*args, **kwargs):
    raise PoolStarted()


def test_a_sweep_below_the_measured_size_runs_in_this_process(tmp_path, monkeypatch):
    import concurrent.futures

    from aql.runs import engine

    monkeypatch.setattr(concurrent.futures, "ProcessPoolExecutor", no_pool)
    from aql.config import Config

    small = make_spec([TINY], ["ql", "aql"], range(6), Config(episodes=2), batch_seeds=1)  # 12 tasks
    assert engine.work_of(engine.plan(small)[2].items()) < engine.IN_PROCESS_BELOW
    run_sweep(small, tmp_path / "in-process", jobs=2)  # no pool: it would have raised
    monkeypatch.setattr(engine, "IN_PROCESS_BELOW", 0)
    with pytest.raises(PoolStarted):
        run_sweep(small, tmp_path / "workers", jobs=2)


def test_the_table_is_written_in_order_whatever_order_the_tasks_are_stored_in(tmp_path):
    from aql.cli.run import TableWriter, write_table

    spec = make_spec([TINY], ["ql", "aql"], range(6), record_episodes=tuple(EPISODE_ARRAYS),
                     batch_seeds=2)
    sweep = run_sweep(spec, tmp_path / "store", jobs=1)
    write_table(sweep, tmp_path / "after.csv")
    streamed = TableWriter(sweep, tmp_path / "streamed.csv")
    keys = [key for keys in sweep.keys for key in keys]
    written = []
    for key in reversed(keys):  # the last task first: nothing can be written until the first
        streamed.stored(key)
        written.append(streamed.written)
    assert written == [0] * (len(keys) - 1) + [len(keys)]
    assert streamed.finish() == 2 * 6 * spec.points()[0].config.episodes
    assert (tmp_path / "streamed.csv").read_bytes() == (tmp_path / "after.csv").read_bytes()
    assert not list(tmp_path.glob(".streamed.csv.tmp-*"))
