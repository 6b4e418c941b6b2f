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


def flipped(good: bytes, offset: int) -> bytes:
    damaged = bytearray(good)
    damaged[offset] ^= 0xFF
    return bytes(damaged)


def test_flipping_any_byte_of_a_partition_never_reads_as_a_wrong_number(tiny_store, capsys):
    """Flip each byte of the partition in turn (XOR 0xFF): the store either reads the clean
    table or raises BadPartition naming the file; it never returns other numbers. Then, through
    the engine, every 50th flip: a rerun gives the clean table (recomputing a damaged partition)
    and --as-stored either gives the clean table or refuses, naming the file."""
    spec_file, store, path, key, task, good = tiny_store
    parts = store / "parts"
    clean = read_partition(parts, key, task.seeds)
    clean_frame = clean.to_pandas()
    store_counts = {"tried": 0, "detected": 0, "read clean": 0, "silently wrong": 0}
    wrong = []
    for offset in range(len(good)):
        path.write_bytes(flipped(good, offset))
        store_counts["tried"] += 1
        try:
            check_partition(parts, key, task.seeds)
            table = read_partition(parts, key, task.seeds)
        except BadPartition as bad:
            assert bad.path == path
            store_counts["detected"] += 1
            continue
        if table.schema == clean.schema and table.to_pandas().equals(clean_frame):
            store_counts["read clean"] += 1
        else:
            store_counts["silently wrong"] += 1
            wrong.append(offset)

    spec = parse_spec(yaml.safe_load(spec_file.read_text()), spec_file)
    path.write_bytes(good)
    clean_table = engine.run_sweep(spec, store, jobs=1).table()
    engine_counts = {"tried": 0, "recomputed": 0, "refused": 0, "clean": 0, "silently wrong": 0}
    for offset in range(0, len(good), 50):
        engine_counts["tried"] += 1
        path.write_bytes(flipped(good, offset))
        try:
            as_stored = engine.sweep_as_stored(store, spec).table()
        except StoreError as refused:
            assert str(path) in str(refused)
            engine_counts["refused"] += 1
        else:
            engine_counts["clean" if as_stored.equals(clean_table) else "silently wrong"] += 1
        assert path.read_bytes() == flipped(good, offset), "--as-stored wrote a partition"
        capsys.readouterr()
        rerun = engine.run_sweep(spec, store, jobs=1).table()
        if "recomputing" in capsys.readouterr().err:
            engine_counts["recomputed"] += 1
        if not rerun.equals(clean_table):
            engine_counts["silently wrong"] += 1
            wrong.append(offset)
    path.write_bytes(good)
    with capsys.disabled():
        print(f"\nbyte-flip fuzz of one {len(good)}-byte partition: at the store, "
              f"{store_counts['tried']} flips tried, {store_counts['detected']} detected as damaged, "
              f"{store_counts['read clean']} read as the clean table (bytes that change no value: "
              f"statistics, magic, padding), {store_counts['silently wrong']} silently wrong; "
              f"through the engine, every 50th flip ({engine_counts['tried']}): "
              f"{engine_counts['recomputed']} recomputed by a rerun, {engine_counts['refused']} "
              f"refused by name with --as-stored, {engine_counts['clean']} clean as stored, "
              f"{engine_counts['silently wrong']} silently wrong")
    assert store_counts["tried"] == len(good) > 5000
    assert store_counts["detected"] > store_counts["tried"] // 2  # the check does find damage
    assert engine_counts["refused"] > 0 and engine_counts["recomputed"] > 0
    assert engine_counts["refused"] + engine_counts["clean"] == engine_counts["tried"]
    assert wrong == [] and engine_counts["silently wrong"] == 0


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
