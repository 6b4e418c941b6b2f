"""A sweep's store on disk: one Parquet partition per task, a manifest, a lock.

Layout of a store folder ``DIR``::

    DIR/manifest.json          the spec and its grid: every point and the keys of its tasks
    DIR/parts/ab/abcd....parquet   one partition per task, named by the task's key
    DIR/.lock                  held (flock) while a sweep writes here

A task's key hashes everything that decides its runs (world, canonical
config, algorithm, seeds, root seed, what is recorded, and the source of
the code that computes them), so a partition is valid for exactly one task
and can be shared by every grid point that maps to it. Each partition is
written to a temporary file and renamed, so a partition is either whole or
absent; each carries its task key and seeds in its metadata, and is checked
against them when read: a truncated file, one written for another task, or
one whose seeds differ is named and recomputed, never read as good.
"""

from __future__ import annotations

import fcntl
import json
import os
import time
from contextlib import contextmanager
from pathlib import Path

KEY_FIELD = b"aql_task_key"
SEEDS_FIELD = b"aql_seeds"


class StoreError(ValueError):
    """A store that cannot be used (locked by another sweep, not a folder, ...)."""


class BadPartition(Exception):
    """A partition that does not hold what its task needs; ``reason`` says why."""

    def __init__(self, path: Path, reason: str):
        super().__init__(f"{path}: {reason}")
        self.path, self.reason = path, reason


def part_path(parts: Path, key: str) -> Path:
    return parts / key[:2] / f"{key}.parquet"


def write_partition(parts: Path, key: str, seeds, table) -> Path:
    """Write a task's table (a pyarrow Table, one row per seed) atomically under ``parts``."""
    import pyarrow.parquet as pq

    path = part_path(parts, key)
    path.parent.mkdir(parents=True, exist_ok=True)
    metadata = dict(table.schema.metadata or {})
    metadata[KEY_FIELD] = key.encode()
    metadata[SEEDS_FIELD] = json.dumps([int(s) for s in seeds]).encode()
    table = table.replace_schema_metadata(metadata)
    temporary = path.with_name(f"{path.name}.tmp-{os.getpid()}-{time.monotonic_ns()}")
    with open(temporary, "wb") as sink:
        pq.write_table(table, sink, compression="zstd")
        sink.flush()
        os.fsync(sink.fileno())
    os.replace(temporary, path)
    return path


def check_partition(parts: Path, key: str, seeds) -> None:
    """Raise :class:`BadPartition` unless the partition of ``key`` exists and its footer says it
    holds exactly ``seeds`` of that task (a quick check: the data pages are read by :func:`read_partition`)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    path = part_path(parts, key)
    if not path.exists():
        raise BadPartition(path, "missing")
    try:
        metadata = pq.read_metadata(path)
    except (OSError, pa.ArrowException) as error:
        raise BadPartition(path, f"unreadable ({error.__class__.__name__}: truncated or not Parquet)")
    _check_metadata(path, metadata.metadata or {}, metadata.num_rows, key, seeds)


def _check_metadata(path, metadata, rows, key, seeds) -> None:
    if metadata.get(KEY_FIELD) != key.encode():
        raise BadPartition(path, "written for another task (its key differs)")
    if json.loads(metadata.get(SEEDS_FIELD, b"null")) != [int(s) for s in seeds] or rows != len(seeds):
        raise BadPartition(path, "its seeds are not the task's")


def read_partition(parts: Path, key: str, seeds, columns=None):
    """The partition of ``key`` as a pyarrow Table, checked (see :func:`check_partition`)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    path = part_path(parts, key)
    try:
        with pq.ParquetFile(path) as reader:  # not pq.read_table: pyarrow.dataset imports pandas
            table = reader.read(columns=columns)
            metadata = reader.metadata.metadata or {}
    except FileNotFoundError:
        raise BadPartition(path, "missing") from None
    except (OSError, pa.ArrowException) as error:
        raise BadPartition(path, f"unreadable ({error.__class__.__name__}: truncated or not Parquet)")
    _check_metadata(path, metadata, table.num_rows, key, seeds)
    if columns is None or "seed" in columns:
        if table.column("seed").to_pylist() != [int(s) for s in seeds]:
            raise BadPartition(path, "its seed column is not the task's seeds")
    return table


def remove_temporaries(parts: Path) -> int:
    """Delete half-written partitions left by an interrupted sweep; how many there were."""
    removed = 0
    if parts.exists():
        for path in parts.glob("*/*.parquet.tmp-*"):
            path.unlink(missing_ok=True)
            removed += 1
    return removed


@contextmanager
def locked(root: Path):
    """Hold ``root/.lock`` for the duration; a second writer gets :class:`StoreError` at once."""
    root.mkdir(parents=True, exist_ok=True)
    path = root / ".lock"
    handle = open(path, "a+")
    try:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.seek(0)
            holder = handle.read().strip() or "another process"
            raise StoreError(f"{root}: another sweep is writing here ({holder}); wait for it "
                             "to finish or write elsewhere") from None
        handle.seek(0)
        handle.truncate()
        handle.write(f"pid {os.getpid()}, since {time.strftime('%Y-%m-%d %H:%M:%S')}\n")
        handle.flush()
        yield
    finally:
        handle.close()  # closing releases the lock; a killed process releases it too


def write_json(path: Path, data) -> None:
    """Write JSON atomically (temporary file, then rename)."""
    temporary = path.with_name(f"{path.name}.tmp-{os.getpid()}")
    temporary.write_text(json.dumps(data, indent=1, sort_keys=True, default=str) + "\n")
    os.replace(temporary, path)
