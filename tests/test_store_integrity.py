"""The store never serves a wrong number: every partition's columns carry a checksum, checked on
every read; a damaged partition is recomputed, or, read as stored, refused by name."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
import yaml

import aql.runs.engine as engine
from aql.runs.spec import parse_spec
from aql.runs.store import (
    CHECKSUM_FIELD,
    BadPartition,
    StoreError,
    check_partition,
    column_checksum,
    part_path,
    read_partition,
)

TINY_MAP = "..FG\n.F..\nS...\n"
# One task of one seed and three episodes: a partition of about 10 kB, fast to read 10,000 times.
TINY = {"name": "tiny", "maps": ["tiny.txt"], "algorithms": ["ql"], "seeds": "0",
        "episodes": 3, "batch_seeds": 2}


def tiny_spec(folder: Path, data=TINY) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "tiny.txt").write_text(TINY_MAP)
    path = folder / "spec.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


@pytest.fixture()
def tiny_store(tmp_path):
    """(spec file, store, the one partition's path, its key and task, its clean bytes)."""
    spec_file = tiny_spec(tmp_path)
    store = tmp_path / "store"
    sweep = engine.run_sweep(parse_spec(yaml.safe_load(spec_file.read_text()), spec_file), store, jobs=1)
    engine.write_runs(sweep)
    (key, task), = sweep.tasks.items()
    path = part_path(store / "parts", key)
    return spec_file, store, path, key, task, path.read_bytes()


def same_table(a, b) -> bool:
    """The same columns, types and values (NaN equal to NaN, unlike pyarrow's Table.equals)."""
    return a.schema.names == b.schema.names and a.schema.types == b.schema.types and \
        a.to_pandas().equals(b.to_pandas())


def test_flipping_any_byte_of_a_partition_never_reads_as_a_wrong_number(tiny_store, capsys):
    """Flip each byte of the partition in turn (XOR 0xFF): the store either reads the clean
    table or raises BadPartition naming the file (then a rerun recomputes it, and --as-stored
    refuses it by name: tested below); it never returns other numbers."""
    _, store, path, key, task, good = tiny_store
    parts = store / "parts"
    clean = read_partition(parts, key, task.seeds)
    counts = {"tried": 0, "read clean": 0, "detected": 0, "silently wrong": 0}
    wrong = []
    for offset in range(len(good)):
        damaged = bytearray(good)
        damaged[offset] ^= 0xFF
        path.write_bytes(bytes(damaged))
        counts["tried"] += 1
        try:
            check_partition(parts, key, task.seeds)
            table = read_partition(parts, key, task.seeds)
        except BadPartition as bad:
            assert bad.path == path
            counts["detected"] += 1
            continue
        if same_table(table, clean):
            counts["read clean"] += 1
        else:
            counts["silently wrong"] += 1
            wrong.append(offset)
    path.write_bytes(good)
    with capsys.disabled():
        print(f"\nbyte-flip fuzz of one {len(good)}-byte partition: {counts['tried']} flips tried, "
              f"{counts['detected']} detected (recomputed on a rerun, refused by name with "
              f"--as-stored), {counts['read clean']} read as the clean table (harmless bytes: "
              f"statistics, padding), {counts['silently wrong']} silently wrong")
    assert counts["tried"] == len(good) > 5000
    assert counts["detected"] > counts["tried"] // 2  # the check does find damage
    assert wrong == []


def data_page_flip(good: bytes, path: Path, key, task) -> int:
    """An offset whose flip the footer's quick check passes and only a column checksum catches:
    the kind of damage that used to be read as good (a value in a data page)."""
    parts = path.parent.parent
    for offset in range(4, len(good)):
        damaged = bytearray(good)
        damaged[offset] ^= 0xFF
        path.write_bytes(bytes(damaged))
        try:
            check_partition(parts, key, task.seeds)
            read_partition(parts, key, task.seeds)
        except BadPartition as bad:
            if "does not match its checksum" in bad.reason:
                return offset
    raise AssertionError("no flip caught by a checksum alone")


def sweep_command(spec_file, store, *extra):
    return subprocess.run([sys.executable, "-m", "aql", "sweep", str(spec_file), "--out", str(store),
                           "--quiet", *extra], capture_output=True, text=True, timeout=300)


def test_a_flipped_value_is_recomputed_and_refused_by_name_as_stored(tiny_store, tmp_path):
    spec_file, store, path, key, task, good = tiny_store
    clean = pd.read_parquet(store / "runs.parquet")
    offset = data_page_flip(good, path, key, task)
    damaged = path.read_bytes()

    result = sweep_command(spec_file, store, "--as-stored", "--table", str(tmp_path / "t.parquet"))
    assert result.returncode == 2, result.stderr
    assert str(path) in result.stderr and "does not match its checksum" in result.stderr
    assert "nothing is computed" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1, result.stderr
    assert path.read_bytes() == damaged, "--as-stored wrote a partition"
    assert not (tmp_path / "t.parquet").exists()

    result = sweep_command(spec_file, store)
    assert result.returncode == 0, result.stderr
    assert f"{path}: column" in result.stderr and "recomputing" in result.stderr, (offset, result.stderr)
    pd.testing.assert_frame_equal(pd.read_parquet(store / "runs.parquet"), clean, check_exact=True)


def test_a_footer_that_does_not_decode_is_damaged(tiny_store):
    """A flipped byte in a column name of the footer used to give a UnicodeDecodeError on every
    rerun: it is a damaged partition like any other."""
    spec_file, store, path, key, task, good = tiny_store
    clean = pd.read_parquet(store / "runs.parquet")
    import pyarrow.parquet as pq

    offset = good.index(b"goal_episodes") + 1  # in the footer's schema, which comes first
    damaged = bytearray(good)
    damaged[offset] ^= 0xFF  # not UTF-8
    path.write_bytes(bytes(damaged))
    with pytest.raises(UnicodeDecodeError):  # the damage the store used to stumble on
        pq.read_metadata(path)
    with pytest.raises(BadPartition, match="unreadable"):
        check_partition(store / "parts", key, task.seeds)
    result = sweep_command(spec_file, store)
    assert result.returncode == 0, result.stderr
    assert f"{path}: " in result.stderr and "recomputing" in result.stderr
    pd.testing.assert_frame_equal(pd.read_parquet(store / "runs.parquet"), clean, check_exact=True)


def test_a_partition_without_checksums_is_not_trusted(tiny_store):
    _, store, path, key, task, _ = tiny_store
    import pyarrow.parquet as pq

    table = pq.read_table(path)
    metadata = dict(table.schema.metadata)
    del metadata[CHECKSUM_FIELD]
    pq.write_table(table.replace_schema_metadata(metadata), path)
    with pytest.raises(BadPartition, match="carries no checksum"):
        check_partition(store / "parts", key, task.seeds)
    spec = parse_spec(TINY | {"maps": [str(store.parent / "tiny.txt")]})
    with pytest.raises(StoreError, match=f"cannot be read as stored .*{path}: carries no checksum"):
        engine.sweep_as_stored(store, spec)


def test_the_checksum_is_of_the_values_not_of_the_chunks():
    import numpy as np
    import pyarrow as pa

    whole = pa.chunked_array([pa.array([1.0, float("nan"), None, 3.0])])
    split = pa.chunked_array([pa.array([1.0, float("nan")]), pa.array([None, 3.0])])
    assert column_checksum(whole) == column_checksum(split)
    assert column_checksum(pa.array([1.0, 2.0])) != column_checksum(pa.array([1.0, 2.5]))
    assert column_checksum(pa.array([0, None])) != column_checksum(pa.array([0, 0]))
    lists = [np.arange(3), np.arange(2)]
    assert column_checksum(pa.array(lists)) != column_checksum(pa.array([np.arange(2), np.arange(3)]))
    assert column_checksum(pa.array(["goal", "fail"])) != column_checksum(pa.array(["goal", "loop"]))


def test_as_stored_names_what_differs_in_another_specs_manifest(tiny_store):
    spec_file, store, *_ = tiny_store
    base = store.parent
    other = parse_spec(TINY | {"maps": [str(base / "tiny.txt")], "seeds": "0-2"})
    with pytest.raises(StoreError, match="its manifest has 1 tasks for the point .* the spec's 3 "
                                         "seeds in batches of 2 make 2"):
        engine.sweep_as_stored(store, other)
    other = parse_spec(TINY | {"maps": [str(base / "tiny.txt")], "options": {"alpha": 0.5}})
    with pytest.raises(StoreError, match="its manifest is of another spec .*options"):
        engine.sweep_as_stored(store, other)
    (store / "manifest.json").write_text("{not json")
    with pytest.raises(StoreError, match="not a sweep manifest"):
        engine.sweep_as_stored(store, parse_spec(TINY | {"maps": [str(base / "tiny.txt")]}))
