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
absent; each carries in its metadata its task key, its seeds and a checksum
of every column's values (:func:`column_checksum`), and is checked against
them whenever it is read: a truncated file, a flipped byte anywhere (data
pages, footer, metadata), one written for another task, one whose seeds
differ, or one without a checksum is a :class:`BadPartition`, named and
recomputed (or, read as stored, refused), never read as good.
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import os
import shutil
import time
from contextlib import contextmanager
from pathlib import Path

# The writing of a file whole or not at all, shared by every layer; temporary_name is
# imported from here too (aql.runs.store.temporary_name).
from ..paths import process_alive, temporary_name, write_atomically  # noqa: F401

KEY_FIELD = b"aql_task_key"
SEEDS_FIELD = b"aql_seeds"
CHECKSUM_FIELD = b"aql_column_sha256"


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
    """Write a task's table (a pyarrow Table, one row per seed) atomically under ``parts``, with
    its key, seeds and column checksums in its metadata; no temporary file is left if it fails."""
    import pyarrow.parquet as pq

    path = part_path(parts, key)
    path.parent.mkdir(parents=True, exist_ok=True)
    metadata = dict(table.schema.metadata or {})
    metadata[KEY_FIELD] = key.encode()
    metadata[SEEDS_FIELD] = json.dumps([int(s) for s in seeds]).encode()
    metadata[CHECKSUM_FIELD] = json.dumps(column_checksums(table)).encode()
    table = table.replace_schema_metadata(metadata)
    # Its own temporary, as before, not temporary_name's: NAME.tmp-PID-NS, new at every call;
    # remove_temporaries finds every partition's by '*.parquet.tmp-*'.
    with write_atomically(path, path.with_name(
            f"{path.name}.tmp-{os.getpid()}-{time.monotonic_ns()}")) as temporary:
        with open(temporary, "wb") as sink:
            pq.write_table(table, sink, compression="zstd")
            sink.flush()
            os.fsync(sink.fileno())
    return path


def column_checksums(table) -> dict[str, str]:
    """Every column's :func:`column_checksum`, by name, in the table's order."""
    return {name: column_checksum(table.column(name)) for name in table.column_names}


def column_checksum(column) -> str:
    """A sha256 of a column's values (a pyarrow Array or ChunkedArray): its nulls, its list
    lengths and every value, whatever its chunks, so a column read back from Parquet has the
    checksum it was written with exactly when it holds the same values."""
    import pyarrow as pa

    digest = hashlib.sha256()
    if isinstance(column, pa.ChunkedArray):
        column = column.combine_chunks()
    _feed(digest, column)
    return digest.hexdigest()[:32]


def _feed(digest, array) -> None:
    """Feed ``array``'s length, nulls, list lengths and values to ``digest``, from its buffers
    (no pyarrow.compute and no ``to_numpy`` of a nullable array: both import pandas)."""
    import numpy as np
    import pyarrow as pa

    from .arrow import list_offsets, to_numpy

    kind = array.type
    digest.update(f"{len(array)}:{array.null_count};".encode())
    null = np.zeros(len(array), dtype=bool)
    if array.null_count:
        validity = array.buffers()[0]
        if validity is None:  # a null array: every value null
            null = np.ones(len(array), dtype=bool)
        else:
            bits = np.unpackbits(np.frombuffer(validity, np.uint8), bitorder="little")
            null = ~bits[array.offset:array.offset + len(array)].astype(bool)
        digest.update(np.packbits(null).tobytes())
    if pa.types.is_null(kind):
        return
    if pa.types.is_list(kind) or pa.types.is_large_list(kind):
        offsets = list_offsets(array)
        lengths = np.where(null, 0, np.diff(offsets))
        digest.update(b"list;" + lengths.astype(np.int64).tobytes())
        _feed(digest, array.values.slice(offsets[0], offsets[-1] - offsets[0]))
    elif pa.types.is_integer(kind) or pa.types.is_floating(kind) or pa.types.is_boolean(kind):
        if array.null_count:  # the values under a null read as 0 (False)
            data = array.buffers()[1]
            if pa.types.is_boolean(kind):
                bits = np.unpackbits(np.frombuffer(data, np.uint8), bitorder="little")
                values = bits[array.offset:array.offset + len(array)].astype(bool)
            else:
                dtype = np.dtype(kind.to_pandas_dtype())
                values = np.frombuffer(data, dtype, count=len(array), offset=array.offset * dtype.itemsize)
            values = np.where(null, np.zeros(1, dtype=values.dtype), values)
        else:
            values = to_numpy(array)
        values = np.ascontiguousarray(values)
        digest.update(f"{values.dtype.str};".encode() + values.tobytes())
    else:  # text, or any other type: its values as JSON
        digest.update(f"{'text' if pa.types.is_string(kind) else kind};".encode()
                      + json.dumps(array.to_pylist(), default=repr).encode())


def check_partition(parts: Path, key: str, seeds) -> None:
    """Raise :class:`BadPartition` unless the partition of ``key`` exists and its footer says it
    holds exactly ``seeds`` of that task, with checksums (a quick check: the data pages and
    their checksums are read by :func:`read_partition`)."""
    import pyarrow.parquet as pq

    path = part_path(parts, key)
    if not path.is_file():
        raise BadPartition(path, "missing")
    try:
        footer = pq.ParquetFile(path)
        metadata, rows = footer.schema_arrow.metadata or {}, footer.metadata.num_rows
    except Exception as error:  # noqa: BLE001 - a damaged footer can fail in any way
        raise _unreadable(path, error) from None
    _check_metadata(path, metadata, rows, key, seeds)
    _expected_checksums(path, metadata, footer.schema_arrow.names)


def _unreadable(path: Path, error: BaseException) -> BadPartition:
    return BadPartition(path, f"unreadable ({error.__class__.__name__}: truncated, damaged or "
                              "not Parquet)")


def _check_metadata(path, metadata, rows, key, seeds) -> None:
    if metadata.get(KEY_FIELD) != key.encode():
        raise BadPartition(path, "written for another task (its key differs)")
    try:
        recorded = json.loads(metadata.get(SEEDS_FIELD, b"null"))
    except ValueError:  # not JSON, or not UTF-8: a damaged footer
        raise BadPartition(path, "its seeds in the footer are damaged") from None
    if recorded != [int(s) for s in seeds] or rows != len(seeds):
        raise BadPartition(path, "its seeds are not the task's")


def _expected_checksums(path, metadata, names) -> dict:
    """The column checksums a partition's footer records; BadPartition if none, damaged, or not
    of exactly its columns."""
    raw = metadata.get(CHECKSUM_FIELD)
    if raw is None:
        raise BadPartition(path, "carries no checksum (written before partitions had them)")
    try:
        expected = json.loads(raw)
    except ValueError:
        raise BadPartition(path, "its checksums in the footer are damaged") from None
    if not isinstance(expected, dict) or list(expected) != list(names):
        raise BadPartition(path, "its columns are not the ones its checksums were made of")
    return expected


def read_partition(parts: Path, key: str, seeds, columns=None):
    """The partition of ``key`` as a pyarrow Table (``columns`` only, if given), checked: its
    footer (see :func:`check_partition`) and the checksum of every column read."""
    import pyarrow.parquet as pq

    path = part_path(parts, key)
    if not path.is_file():
        raise BadPartition(path, "missing")
    try:
        with pq.ParquetFile(path) as footer:  # not pq.read_table: pyarrow.dataset imports pandas
            schema = footer.schema_arrow
            metadata = schema.metadata or {}
            table = footer.read(columns=columns)
    except Exception as error:  # noqa: BLE001 - damaged pages can fail in any way
        raise _unreadable(path, error) from None
    _check_metadata(path, metadata, table.num_rows, key, seeds)
    expected = _expected_checksums(path, metadata, schema.names)
    for name in table.column_names:
        try:
            actual = column_checksum(table.column(name))
        except Exception as error:  # noqa: BLE001 - values a damaged page made undecodable
            raise _unreadable(path, error) from None
        if actual != expected.get(name):
            raise BadPartition(path, f"column {name} does not match its checksum (damaged)")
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


def enclosing_store(path: Path) -> Path | None:
    """The sweep store folder that ``path`` lies in (a folder with a manifest.json and parts/ or
    a .lock), or None."""
    for folder in Path(path).resolve().parents:
        if (folder / "manifest.json").is_file() and ((folder / "parts").exists()
                                                     or (folder / ".lock").exists()):
            return folder
    return None


def has_partitions(root: Path) -> bool:
    """Whether the store ``root`` holds any finished partition."""
    return any((root / "parts").glob("*/*.parquet")) if (root / "parts").is_dir() else False


def remove_if_no_work(root: Path) -> bool:
    """Delete a store folder this command made if no task finished in it; whether it did. Call
    it only on a folder the command created: it never looks at who made it."""
    if not root.is_dir() or has_partitions(root):
        return False
    shutil.rmtree(root, ignore_errors=True)
    return True


def file_sha256(path: Path) -> str:
    """The sha256 of a file's bytes (read in blocks: memory stays flat)."""
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def remove_stale_temporaries(path: Path) -> int:
    """Delete the temporary files of ``path`` (``.NAME.tmp-PID``) that a process killed outright
    (``kill -9``, a power cut) left behind: those whose process is no longer running. Call it
    before a command writes ``path``; how many it removed."""
    removed = 0
    folder = path.parent if str(path.parent) else Path(".")
    try:
        candidates = list(folder.glob(f".{_glob_escape(path.name)}.tmp-*"))
    except OSError:
        return 0
    for candidate in candidates:
        pid = candidate.name.rsplit(".tmp-", 1)[1].split("-", 1)[0]
        if pid.isdigit() and int(pid) != os.getpid() and not process_alive(int(pid)):
            candidate.unlink(missing_ok=True)
            removed += 1
    return removed


def _glob_escape(name: str) -> str:
    return "".join(f"[{c}]" if c in "*?[" else c for c in name)


def write_json(path: Path, data) -> None:
    """Write JSON atomically (temporary file, then rename); no temporary file is left if it fails."""
    with write_atomically(path) as temporary:
        temporary.write_text(json.dumps(data, indent=1, sort_keys=True, default=str) + "\n")
