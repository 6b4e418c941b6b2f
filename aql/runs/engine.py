"""The one engine for many runs: a sweep's tasks computed on local processes or a Dask cluster.

:func:`run_sweep` takes a checked :class:`~aql.runs.spec.Spec`, writes its
manifest into the store folder, finds which tasks' partitions are missing
or bad, computes those (each worker writes its own partition; only a short
acknowledgement comes back), and returns a :class:`Sweep` that reads the
table. ``aql run``, ``aql sweep`` and the notebooks' many-seed runs all go
through it.

What it guarantees:

- The table depends on the spec alone, not on the number of workers, the
  backend, or the order tasks finish in (a run depends only on its seeds).
- Interrupted at any moment (Ctrl-C, SIGTERM, SIGKILL, a lost worker), a
  rerun computes only what is missing and ends with the same table: every
  partition is renamed into place only when whole, and checked when read.
- Ctrl-C or SIGTERM stops the workers at once and keeps every finished task;
  workers die with the main process even when it is killed outright (the
  kernel's parent-death signal, and a watchdog thread as a fallback).
- Two sweeps never write one store at once (a lock; the second one is told).
- Results stream to disk task by task: memory does not grow with the seeds.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from ..learners.stopping import deferred_signals, record_signal
from ..paths import write_atomically
from .spec import Spec, Task, result_code_fingerprint
from .store import (
    BadPartition,
    StoreError,
    check_partition,
    has_partitions,
    locked,
    read_partition,
    remove_stale_temporaries,
    remove_temporaries,
    write_json,
    write_partition,
)

Progress = Callable[[int, int], None]


class Interrupted(KeyboardInterrupt):
    """The sweep was stopped (Ctrl-C or SIGTERM); finished tasks are kept in the store."""

    def __init__(self, done: int, total: int, root: Path, signal_name: str = "SIGINT"):
        if done:
            told = (f"interrupted ({signal_name}): {done} of {total} tasks are done and kept in "
                    f"{root}; rerun the same command to finish")
        else:
            told = (f"interrupted ({signal_name}) before any of the {total} tasks finished; "
                    "nothing half-written is left")
        super().__init__(told)
        self.done, self.total, self.root, self.signal_name = done, total, root, signal_name


class Terminated(KeyboardInterrupt):
    """SIGTERM, turned into an exception so the same clean-up runs as for Ctrl-C."""


def _code_fingerprint() -> str:
    return result_code_fingerprint()


# --- one task -------------------------------------------------------------------------------

def compute_task(task: Task, key: str, parts: str, fingerprint: str) -> tuple[str, int, float]:
    """Run a task's seeds and write its partition; returns (key, runs, seconds).

    Runs in a worker. ``fingerprint`` is the client's code fingerprint: a
    worker whose aql differs refuses, rather than store results under a key
    that does not describe them.
    """
    if _code_fingerprint() != fingerprint:
        raise StoreError(f"a worker's aql code differs from the client's (result code "
                         f"{_code_fingerprint()[:12]} against {fingerprint[:12]}); install the "
                         "same version on every worker")
    started = time.perf_counter()
    run = task.source.runner(task.algorithm, task.config, task.root_seed, task.tracked_pairs)
    table = records_table((run(seed) for seed in task.seeds), task.record_episodes)
    write_partition(Path(parts), key, task.seeds, table)
    return key, len(task.seeds), time.perf_counter() - started


def records_table(records, record_episodes):
    """The pyarrow Table of a task's runs (an iterable of RunRecords, each dropped once its row is
    taken): one row per run (:func:`aql.runs.records.run_row`), the chosen per-episode arrays as
    ``episode_*`` list columns."""
    import pyarrow as pa

    from .arrow import array
    from ..learners.record import episode_arrays
    from .records import run_row

    rows = []
    for record in records:
        row = run_row(record)
        for name, values in episode_arrays(record, record_episodes).items():
            row[f"episode_{name}"] = values
        rows.append(row)
    columns = {name: [row.get(name) for row in rows] for name in _ordered_names(rows)}
    return nan_to_null(pa.table({name: array(values) for name, values in columns.items()}))


def _ordered_names(rows) -> list[str]:
    names = {}
    for row in rows:
        for name in row:
            names.setdefault(name, None)
    return list(names)


def nan_to_null(table):
    """``table`` with every float NaN of its scalar columns a null.

    A run's NaN means "none" (never converged, no goal reached, never updated). Stored as NaN,
    DuckDB and polars count it as a number (their median of ``convergence_stable`` is not pandas');
    a null is missing to every reader, and pandas still reads it as NaN.
    """
    import pyarrow as pa

    from .arrow import nan_as_null

    for i, field in enumerate(table.schema):
        if pa.types.is_floating(field.type):
            column = table.column(i)
            nulled = pa.chunked_array([nan_as_null(chunk) for chunk in column.chunks], field.type)
            if nulled.null_count != column.null_count:
                table = table.set_column(i, field, nulled)
    return table


# --- local processes ------------------------------------------------------------------------

def _worker_start(parent: int) -> None:
    """In each worker: leave Ctrl-C to the main process, and die with it."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG: killed when the parent dies
    except (OSError, AttributeError):
        pass  # not Linux: the watchdog below still ends the worker
    if os.getppid() != parent:
        os._exit(1)

    def watchdog():
        while True:
            time.sleep(0.5)
            if os.getppid() != parent:
                os._exit(1)

    threading.Thread(target=watchdog, daemon=True).start()


def _kill(pool) -> None:
    """Kill the pool's workers and wait (a second at most each) until they are gone, so that
    none writes a partition's temporary file after the caller removes what they left."""
    processes = list(getattr(pool, "_processes", {}).values())
    for process in processes:
        try:
            process.kill()
        except (OSError, AttributeError):
            pass
    for process in processes:
        try:
            process.join(timeout=1)
        except (OSError, AttributeError, AssertionError):
            pass
    pool.shutdown(wait=False, cancel_futures=True)


# Below this much work (episode-states: seeds x episodes x states, summed over the tasks) a sweep
# runs in this process: starting workers and handing them tasks costs about 40 ms on this 2-core
# machine, and a run costs about 50 ns per episode-state (10.6 ms for a Q-learning run of 500
# episodes on the 400-state reconstruction, 288 ms on a 10,000-state map), so two workers win from
# about 80 ms of work, 1.6 million episode-states (eight runs of the paper's protocol).
# benchmarks/speed.py (section h) measures both sides of it.
IN_PROCESS_BELOW = 1_500_000


def work_of(tasks) -> int:
    """The episode-states of ``tasks`` ([(key, task)]): what a run's cost grows with."""
    return sum(len(t.seeds) * t.config.episodes * t.source.n_states for _, t in tasks)


def run_local(tasks, parts: Path, jobs: int, progress: Progress, fingerprint: str,
              retries: int = 2, stored: Callable[[str], None] | None = None) -> None:
    """Compute ``tasks`` ([(key, task)]) on ``jobs`` local processes; in this one if jobs == 1,
    if there is one task, or if they are less work than :data:`IN_PROCESS_BELOW`.
    ``stored(key)``, in this process, as each task's partition is in place."""
    stored = stored or (lambda key: None)
    total = sum(len(t.seeds) for _, t in tasks)
    done = 0
    if jobs <= 1 or len(tasks) <= 1 or work_of(tasks) < IN_PROCESS_BELOW:
        for key, task in tasks:
            _, runs, _ = compute_task(task, key, str(parts), fingerprint)
            done += runs
            progress(done, total)
            stored(key)
        return
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from concurrent.futures.process import BrokenProcessPool

    from .experiment import warm_up

    warm_up()  # compile (or load) once here; forked workers inherit it
    methods = multiprocessing.get_all_start_methods()
    context = multiprocessing.get_context("fork" if "fork" in methods else "spawn")
    pending = dict(tasks)
    failures = 0
    while pending:
        pool = ProcessPoolExecutor(max_workers=min(jobs, len(pending)), mp_context=context,
                                   initializer=_worker_start, initargs=(os.getpid(),))
        try:
            futures = {pool.submit(compute_task, task, key, str(parts), fingerprint): key
                       for key, task in pending.items()}
            for future in as_completed(futures):
                key, runs, _ = future.result()
                del pending[key]
                done += runs
                progress(done, total)
                stored(key)
            pool.shutdown(wait=True)
        except BrokenProcessPool:
            _kill(pool)
            failures += 1
            if failures > retries:
                raise StoreError(f"a worker process died {failures} times; {len(pending)} "
                                   "tasks are not done (every finished task is kept: rerun "
                                   "to go on)") from None
            print(f"aql: a worker process died; restarting the workers for the "
                  f"{len(pending)} tasks left", file=sys.stderr)
        except BaseException:
            _kill(pool)
            raise


# --- the sweep --------------------------------------------------------------------------------

@dataclass
class Sweep:
    """A finished sweep: its spec, its grid points and where their partitions are."""

    root: Path
    spec: Spec
    points: list  # [Point]
    keys: list  # [[task key, ...] per point]
    tasks: dict  # key -> Task
    recompute: bool = True  # False (read as stored): a bad partition is refused, not recomputed

    @property
    def parts(self) -> Path:
        return self.root / "parts"

    def identity(self, point) -> dict:
        """The columns that say which run a row is: world, reading, algorithm, every option."""
        from ..config import Config

        columns = {
            "map": point.source.name, "map_sha": point.source.sha,
            "family": point.source.family, "optimum": point.source.optimum,
            "reading": point.reading, "algorithm": point.algorithm,
            "root_seed": self.spec.root_seed,
        }
        columns.update({name: getattr(point.config, name) for name in Config.names()})
        return columns

    def _read(self, key, columns=None):
        task = self.tasks[key]
        try:
            return read_partition(self.parts, key, task.seeds, columns)
        except BadPartition as bad:  # damaged after the sweep checked it: compute it again
            if not self.recompute:
                raise StoreError(f"{bad}; read as stored, nothing is computed: rerun the sweep "
                                 "without --as-stored to recompute it") from None
            print(f"aql: {bad}; recomputing", file=sys.stderr)
            compute_task(task, key, str(self.parts), _code_fingerprint())
            return read_partition(self.parts, key, task.seeds, columns)

    def task_tables(self, columns=None):
        """Per task of every grid point, in order: (point, pyarrow Table of its runs, identity
        columns first). One task's runs at a time in memory, whatever the number of seeds."""
        for point, keys in zip(self.points, self.keys):
            identity = self.identity(point)
            for key in keys:
                yield point, self.task_table(key, identity, columns)

    def task_table(self, key: str, identity: dict, columns=None):
        """One task's runs as a pyarrow Table, the ``identity`` columns first."""
        from .arrow import array

        table = self._read(key, columns)
        n = table.num_rows
        for i, (name, value) in enumerate(identity.items()):
            table = table.add_column(i, name, array([value] * n))
        return table

    def point_tables(self, columns=None):
        """Per grid point, in order: (point, pyarrow Table of all its runs)."""
        import pyarrow as pa

        current, chunks = None, []
        for point, table in self.task_tables(columns):
            if chunks and point is not current:
                yield current, pa.concat_tables(chunks, promote_options="default")
                chunks = []
            current = point
            chunks.append(table)
        if chunks:
            yield current, pa.concat_tables(chunks, promote_options="default")

    def table(self, columns=None, episodes=False):
        """Every run as one pandas DataFrame (identity columns first); ``columns`` restricts the
        result columns read; per-episode list columns only with ``episodes=True``."""
        import pandas as pd

        frames = []
        for _, table in self.point_tables(columns):
            if not episodes:
                table = table.drop_columns([c for c in table.column_names if c.startswith("episode_")])
            frames.append(table.to_pandas())
        return pd.concat(frames, ignore_index=True)

    def episode_tables(self):
        """Per task, in order: (point, its runs as tidy rows, one per (seed, episode))."""
        for point, table in self.task_tables():
            yield point, explode_episodes(table)


def explode_episodes(table):
    """One row per (run, episode) from a table with ``episode_*`` list columns; codes of
    ``outcome`` and ``greedy_end`` become their names."""
    import numpy as np
    import pyarrow as pa

    from .arrow import array, list_offsets, list_values, strings_of_codes, to_numpy
    from ..learners.record import EPISODE_CODES

    lists = [c for c in table.column_names if c.startswith("episode_")]
    if not lists:
        raise ValueError("this sweep recorded no per-episode arrays (spec: record_episodes)")
    lengths = np.diff(list_offsets(table.column(lists[0]).combine_chunks()))
    parents = np.repeat(np.arange(len(lengths)), lengths)
    algorithms, codes = np.unique(np.array(table.column("algorithm").to_pylist(), dtype=object),
                                  return_inverse=True)
    columns = {"algorithm": strings_of_codes(codes[parents], list(algorithms)),
               "seed": array(to_numpy(table.column("seed"))[parents]),
               "episode": array(np.concatenate([np.arange(1, n + 1) for n in lengths]))}
    for name in lists:
        values = list_values(table.column(name).combine_chunks())
        short = name.removeprefix("episode_")
        if short in EPISODE_CODES:
            values = strings_of_codes(to_numpy(values), EPISODE_CODES[short])
        columns[short] = values
    return pa.table(columns)


def plan(spec: Spec):
    """The grid points, the task keys of each, and the distinct tasks (key -> Task), in order."""
    points = spec.points()
    keys, tasks = [], {}
    for point in points:
        point_keys = []
        for task in spec.tasks_of(point):
            key = task.key()
            tasks.setdefault(key, task)
            point_keys.append(key)
        keys.append(point_keys)
    return points, keys, tasks


def _manifest(spec: Spec, points, keys) -> dict:
    from ..provenance import code_fingerprint

    return {
        "name": spec.name, "spec_file": spec.path, "spec": spec.text, "code": result_code_fingerprint(),
        "code_fingerprint": code_fingerprint(), "runs": run_identity(spec),
        "points": [_manifest_point(p, k) for p, k in zip(points, keys)],
    }


def run_identity(spec: Spec) -> dict:
    """What decides a sweep's runs besides its grid points (each point's map, reading, options
    and algorithm): the root seed, the seeds and their batches, what is recorded. The manifest
    keeps it, and a store is read as stored only for a spec with the same."""
    from .spec import format_seeds

    return {"root_seed": spec.root_seed, "seeds": format_seeds(spec.seeds),
            "batch_seeds": spec.batch_seeds, "record_episodes": list(spec.record_episodes),
            "tracked_pairs": None if spec.tracked_pairs is None else [list(p) for p in spec.tracked_pairs]}


def _manifest_point(point, keys) -> dict:
    """A grid point as the manifest records it, with its task keys."""
    return {"map": point.source.name, "map_sha": point.source.sha, "family": point.source.family,
            "reading": point.reading, "options": dict(point.options), "algorithm": point.algorithm,
            "tasks": keys}


def run_sweep(spec: Spec, out: str | Path | None = None, jobs: int | None = None,
              scheduler: str | None = None, progress: Progress | None = None,
              stored: Callable[[str], None] | None = None) -> Sweep:
    """Compute every missing task of ``spec`` into the store ``out`` and return the sweep.

    ``jobs``: worker processes (default: every core). ``scheduler``: None for
    local processes, ``"local"`` for an in-process Dask LocalCluster of
    ``jobs`` workers on 127.0.0.1, or a Dask scheduler address (``tcp://host:8786``,
    ``tls://host:8786``; its workers must see ``out`` at the same path; see
    :mod:`aql.runs.distributed` for what a scheduler exposes). ``out`` None: a temporary
    folder (nothing kept). ``progress(done_runs, total_runs)`` as tasks finish. ``stored(key)``
    for every task whose partition is in the store: at the start for those already there, then
    as each is computed, in this process (``aql run`` writes its table meanwhile).
    """
    if out is None:
        import tempfile

        holder = tempfile.TemporaryDirectory(prefix="aql-sweep-")
        root = Path(holder.name)
    else:
        holder, root = None, Path(out)
        if root.exists() and not root.is_dir():
            raise StoreError(f"{root}: exists and is not a folder")
    if scheduler is not None:
        from .distributed import check_scheduler

        check_scheduler(scheduler)
    jobs = jobs if jobs is not None else (os.cpu_count() or 1)
    if jobs < 1:
        raise StoreError(f"jobs must be >= 1, got {jobs}")
    progress = progress or (lambda done, total: None)
    points, keys, tasks = plan(spec)
    check_tasks_fit(tasks.values())
    fingerprint = _code_fingerprint()
    made = None if holder is not None else first_missing(root)
    new_files = [root / name for name in ("manifest.json", ".lock") if not (root / name).exists()]
    try:
        return _run_in_store(spec, root, holder, jobs, scheduler, progress, points, keys, tasks,
                             fingerprint, stored)
    except BaseException:
        with deferred_signals():  # a second signal does not cut the clean-up short
            if holder is None and not has_partitions(root):  # remove what this sweep made
                if made is not None:
                    shutil.rmtree(made, ignore_errors=True)  # the store and the folders made for it
                for path in new_files:
                    path.unlink(missing_ok=True)
        raise


def _run_in_store(spec, root, holder, jobs, scheduler, progress, points, keys, tasks,
                  fingerprint, stored=None) -> Sweep:
    """:func:`run_sweep`'s work once the plan is made: the lock, the manifest, the tasks."""
    parts = root / "parts"
    if parts.exists() and not parts.is_dir():
        raise StoreError(f"{parts}: is not a folder (a damaged store); move {root} away or "
                         "write elsewhere")
    with locked(root):
        for leftover in ("manifest.json", "runs.parquet"):  # what a kill -9 left
            remove_stale_temporaries(root / leftover)
        write_json(root / "manifest.json", _manifest(spec, points, keys))
        remove_temporaries(parts)
        missing = []
        for key, task in tasks.items():
            try:
                check_partition(parts, key, task.seeds)
            except BadPartition as bad:
                if bad.reason != "missing":
                    print(f"aql: {bad}; recomputing", file=sys.stderr)
                    bad.path.unlink(missing_ok=True)
                missing.append((key, task))
        total = sum(len(t.seeds) for t in tasks.values())
        already = total - sum(len(t.seeds) for _, t in missing)
        progress(already, total)
        waiting = {key for key, _ in missing}
        for key in tasks:
            if stored is not None and key not in waiting:
                stored(key)
        report = lambda done, _total: progress(already + done, total)  # noqa: E731
        previous = signal.getsignal(signal.SIGTERM)
        if threading.current_thread() is threading.main_thread():
            signal.signal(signal.SIGTERM, _raise_terminated)
        try:
            if scheduler is None:
                run_local(missing, parts, jobs, report, fingerprint, stored=stored)
            else:
                from .distributed import run_dask

                run_dask(missing, parts, scheduler, jobs, report, fingerprint, compute_task,
                         _is_done, stored=stored)
        except KeyboardInterrupt as stop:
            with deferred_signals():
                remove_temporaries(parts)  # what the killed workers were writing
            finished = sum(1 for key, task in missing if _is_done(parts, key, task))
            name = "SIGTERM" if isinstance(stop, Terminated) else "SIGINT"
            raise Interrupted(len(tasks) - len(missing) + finished, len(tasks), root, name) from None
        finally:
            if threading.current_thread() is threading.main_thread():
                signal.signal(signal.SIGTERM, previous)
    sweep = Sweep(root, spec, points, keys, tasks)
    sweep._holder = holder  # keep a temporary store alive as long as the sweep
    return sweep


def first_missing(path: Path) -> Path | None:
    """The outermost folder of ``path`` that does not exist yet (what making it would create)."""
    path = Path(path).absolute()
    if path.exists():
        return None
    while not path.parent.exists():
        path = path.parent
    return path


def check_tasks_fit(tasks) -> None:
    """Refuse, before anything runs, a task whose single run or whose batch of runs could not fit
    in memory (a huge greedy_cap or number of episodes), or more than
    :data:`~aql.runs.spec.MAX_EPISODES` episodes per run: the ConfigError names the parameters."""
    from ..config import ConfigError
    from .experiment import check_memory, run_bytes
    from .spec import MAX_EPISODES

    seen = set()
    for task in tasks:
        sizes = (task.config.episodes, task.config.greedy_cap, task.source.n_states,
                 len(task.seeds), len(task.record_episodes))
        if sizes in seen:
            continue
        seen.add(sizes)
        episodes = task.config.episodes
        if episodes > MAX_EPISODES:
            raise ConfigError(f"episodes={episodes}: at most {MAX_EPISODES:,} episodes per run")
        check_memory(run_bytes(task.config, task.source.n_states),
                     f"one run (episodes={episodes}, greedy_cap={task.config.greedy_cap}, "
                     f"c={task.config.c})")
        arrays = len(task.record_episodes) + 2 * len(task.tracked_pairs or ())
        check_memory(len(task.seeds) * arrays * episodes * 8 * 2,  # its rows, then its table
                     f"one task of {len(task.seeds)} seeds x {episodes} episodes with "
                     f"{arrays} per-episode arrays (fewer seeds per task: batch_seeds)")


def _is_done(parts, key, task) -> bool:
    try:
        check_partition(parts, key, task.seeds)
        return True
    except BadPartition:
        return False


def _raise_terminated(signum, frame):
    raise record_signal(Terminated())


def open_sweep(root: str | Path, spec: Spec) -> Sweep:
    """The sweep of ``spec`` in the store ``root`` without computing (every task must be there)."""
    root = Path(root)
    points, keys, tasks = plan(spec)
    missing = [k for k, t in tasks.items() if not _is_done(root / "parts", k, t)]
    if missing:
        raise StoreError(f"{root}: {len(missing)} of {len(tasks)} tasks are not done; run the "
                         "sweep to finish them")
    return Sweep(root, spec, points, keys, tasks)


def write_runs(sweep: Sweep, path: str | Path | None = None, row_group: int = 100_000) -> tuple[Path, int]:
    """Write the sweep's per-run table (no per-episode arrays) to ``path`` (default
    ``<store>/runs.parquet``), atomically, in row groups of about ``row_group`` runs (memory stays
    bounded; large groups compress well), "none" a null (:func:`nan_to_null`); returns (path, rows)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    path = Path(path) if path is not None else sweep.root / "runs.parquet"
    writer, rows, schema, pending, pending_rows = None, 0, None, [], 0

    def flush(temporary):
        nonlocal writer, pending, pending_rows
        table = pa.concat_tables(pending, promote_options="default")
        if writer is None:
            writer = pq.ParquetWriter(temporary, table.schema, compression="zstd")
        writer.write_table(table.cast(writer.schema) if table.schema != writer.schema else table,
                           row_group_size=row_group)
        pending, pending_rows = [], 0

    with write_atomically(path) as temporary:
        for _, table in sweep.task_tables():
            table = table.drop_columns([c for c in table.column_names if c.startswith("episode_")])
            # A partition's footer (its task key, seeds, checksums) describes that partition
            # alone: the table of every run carries none of it.
            table = table.replace_schema_metadata(None)
            pending.append(nan_to_null(table))  # partitions written before nulls were used
            pending_rows += table.num_rows
            rows += table.num_rows
            if pending_rows >= row_group:
                flush(temporary)
        if pending:
            flush(temporary)
        writer.close()
    return path, rows


def sweep_as_stored(root: str | Path, spec: Spec) -> Sweep:
    """The sweep of ``spec`` in the store ``root`` with the task keys its manifest recorded, computing
    nothing: the table of the runs as they were computed, even by code that has changed since (each
    partition is still checked against its key, seeds and checksums when read, and a bad one is
    refused by name: nothing is ever recomputed)."""
    root = Path(root)
    manifest = read_manifest(root)
    recorded = manifest["points"]
    points, _, _ = plan(spec)
    if len(recorded) != len(points):
        raise StoreError(f"{root}: its manifest has {len(recorded)} grid points, the spec {len(points)}"
                         " (the store is of another spec)")
    keys, tasks = [], {}
    for point, entry in zip(points, recorded):
        if _recorded_point(entry) != _recorded_point(_manifest_point(point, [])):
            raise StoreError(f"{root}: its manifest is of another spec (its point {entry.get('map')}, "
                             f"{entry.get('reading')}, {entry.get('algorithm')}, options "
                             f"{entry.get('options')} is not the spec's {point.source.name}, "
                             f"{point.reading}, {point.algorithm}, options {dict(point.options)})")
        batches = spec.tasks_of(point)
        if len(batches) != len(entry["tasks"]):
            raise StoreError(f"{root}: its manifest has {len(entry['tasks'])} tasks for the point "
                             f"{point.source.name}, {point.reading}, {point.algorithm}; the spec's "
                             f"{len(spec.seeds)} seeds in batches of {spec.batch_seeds} make "
                             f"{len(batches)} (other seeds or batch_seeds)")
        keys.append(entry["tasks"])
        for key, task in zip(entry["tasks"], batches):
            tasks.setdefault(key, task)
    check_run_identity(root, manifest, spec)
    bad = _bad_partitions(root / "parts", tasks)
    if bad:
        raise StoreError(f"{len(bad)} of {len(tasks)} tasks cannot be read as stored (nothing is "
                         f"computed); the first: {bad[0]}")
    return Sweep(root, spec, points, keys, tasks, recompute=False)


def check_run_identity(root: Path, manifest: dict, spec: Spec) -> None:
    """StoreError naming the first field of :func:`run_identity` in which the store's runs differ
    from the spec's. A manifest written before it kept them gives the root seed of its spec's
    text (the seeds are checked in every partition's footer, their batches by the task counts)."""
    from ..config import DEFAULT_ROOT_SEED

    wanted = run_identity(spec)
    stored = manifest.get("runs")
    if not isinstance(stored, dict):
        text = manifest.get("spec") if isinstance(manifest.get("spec"), dict) else {}
        stored = {"root_seed": text.get("root_seed", DEFAULT_ROOT_SEED)}
    for name, value in wanted.items():
        if name in stored and stored[name] != value:
            raise StoreError(f"{root}: its runs are of {name} {stored[name]!r}, the spec's of "
                             f"{value!r}: the store is of another spec, so its runs are not "
                             "this spec's (nothing is written)")


def read_manifest(root: Path) -> dict:
    """A store's manifest; StoreError (one line) if it has none or it is not the engine's JSON."""
    path = root / "manifest.json"
    try:
        manifest = json.loads(path.read_text(encoding="utf-8"))
        if not isinstance(manifest, dict) or not isinstance(manifest.get("points"), list):
            raise ValueError("no list of points")
        return manifest
    except FileNotFoundError:
        raise StoreError(f"{root}: no manifest.json: not a sweep store") from None
    except (OSError, ValueError) as error:
        raise StoreError(f"{path}: not a sweep manifest ({error.__class__.__name__})") from None


def _recorded_point(entry: dict) -> tuple:
    """What identifies a manifest's point, whatever the code: map name, reading, options,
    algorithm (not the map's hash: the map's text as the code writes it may have changed)."""
    return (entry.get("map"), entry.get("reading"),
            json.dumps(entry.get("options"), sort_keys=True, default=str), entry.get("algorithm"))


def _bad_partitions(parts: Path, tasks: dict) -> list[BadPartition]:
    """The tasks' partitions that are missing or fail the footer's check."""
    bad = []
    for key, task in tasks.items():
        try:
            check_partition(parts, key, task.seeds)
        except BadPartition as error:
            bad.append(error)
    return bad


def load_runs(store: str | Path):
    """The per-run table a sweep wrote to ``<store>/runs.parquet``, as a DataFrame."""
    import pandas as pd

    path = Path(store) / "runs.parquet"
    if not path.exists():
        raise StoreError(f"{store}: no runs.parquet (run the sweep to the end first)")
    return pd.read_parquet(path)
