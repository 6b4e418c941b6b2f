"""``aql run``: the paper's protocol for many seeds, one tidy row per (algorithm, seed, episode).

It is a sweep of one map and one config (:mod:`aql.runs.engine`): the tasks
are stored in ``OUT.store/`` as they finish, so an interrupted run resumes
where it stopped when the same command is given again; the table is
streamed to ``OUT`` (CSV or Parquet) task by task, in order, as the tasks are
stored (the main process writes while the workers compute), and ``OUT`` minus its
suffix plus ``.json`` gets the sidecar that ``aql summary`` checks the table
against (it binds the table by the sha256 of its bytes). Every check of the
arguments and of the output paths happens before any run starts.

``OUT.store/`` is marked as aql run's own (:data:`OWNER_FILE`) when made:
an existing folder of that name without the mark (a sweep store, say) is
refused, never used or deleted; the store is deleted once the table is
written, or at once if the run fails before finishing any task. An ``OUT``
inside a sweep store is refused.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import time
from pathlib import Path

from ..config import ALGORITHMS, DEFAULT_ROOT_SEED, Config
from ..learners.stopping import deferred_signals, raise_if_signalled
from ..paths import PAPER_MAP, write_atomically
from . import UsageError, load_compiled_loop
from .progress import ProgressBar

FORMATS = (".csv", ".parquet")
OWNER_FILE = "made-by-aql-run"  # in OUT.store: the folder is this command's to resume and delete


def parse_pair(text: str) -> tuple[int, int]:
    """'394:1' -> (394, 1), paper numbering."""
    try:
        state, action = (int(part) for part in text.split(":"))
    except ValueError:
        raise UsageError(f"--track {text!r}: expected STATE:ACTION, e.g. 394:1") from None
    return state, action


def options_epilog() -> str:
    lines = ["options for --option NAME=VALUE (default; the METHOD.md question it answers):"]
    for name, kind, default, help_text, question in Config.describe():
        where = f"METHOD.md #{question}" if question else "paper value"
        lines.append(f"  {name + '=' + str(default):<28} {where:<14} {help_text}")
    return "\n".join(lines)


def add_parser(commands) -> None:
    run = commands.add_parser(
        "run", help="run the paper's protocol for many seeds, write a tidy CSV or Parquet table",
        formatter_class=argparse.RawDescriptionHelpFormatter, epilog=options_epilog(),
    )
    run.add_argument("--algorithm", action="append", choices=sorted(ALGORITHMS), required=True,
                     help="ql (Table I) or aql (Table II); repeat for both")
    run.add_argument("--seeds", required=True, type=str, help="a range A-B or a list a,b,c")
    run.add_argument("--root-seed", type=int, default=DEFAULT_ROOT_SEED,
                     help=f"the root of every seed's stream (default {DEFAULT_ROOT_SEED})")
    run.add_argument("--map", type=Path, default=None,
                     help=f"map file (default: {PAPER_MAP.name}, METHOD.md #1)")
    run.add_argument("--episodes", type=int, default=None, help="episodes per run (default 500)")
    run.add_argument("--option", action="append", default=[], metavar="NAME=VALUE",
                     help="set a parameter of aql.Config (listed below)")
    run.add_argument("--track", action="append", default=None, metavar="STATE:ACTION",
                     help="a pair whose QN to record per episode, paper numbering, e.g. 394:1; "
                          "repeat for more (default: the Fig. 5 pairs 394:1 394:2 191:4 67:1 "
                          "that exist on the map)")
    run.add_argument("--workers", type=int, default=None, help="processes (default: every core)")
    run.add_argument("--scheduler", default=None, metavar="ADDRESS|local",
                     help="run on Dask: 'local' starts a LocalCluster of --workers workers, "
                          "tcp://HOST:8786 uses a running cluster (default: local processes)")
    run.add_argument("--batch-seeds", type=int, default=50, help="seeds per task (default 50)")
    run.add_argument("--out", type=Path, required=True, help="the table to write: FILE.csv or "
                     "FILE.parquet (its sidecar FILE.json beside it)")
    run.add_argument("--quiet", action="store_true", help="no progress on stderr")


def config_from(args) -> Config:
    changes = {}
    for item in args.option:
        if "=" not in item:
            raise UsageError(f"--option {item!r}: expected NAME=VALUE")
        name, value = (part.strip() for part in item.split("=", 1))
        if name in changes:
            raise UsageError(f"--option {name}: given twice")
        changes[name] = Config.parse_value(name, value)
    if args.episodes is not None:
        if "episodes" in changes:
            raise UsageError("--episodes and --option episodes=... both given; give one")
        changes["episodes"] = args.episodes
    return Config().replace(**changes)


def check_output(out: Path, map_path: Path | None) -> tuple[Path, Path]:
    """Refuse, before any run, an output that cannot be written, one inside a sweep store, or a
    store folder this command did not make; returns (sidecar, store)."""
    from ..runs.store import enclosing_store

    if out.suffix not in FORMATS:
        raise UsageError(f"--out {out}: expected a .csv or .parquet file")
    from ..provenance import SidecarConflict, check_sidecar_free

    store = out.with_name(out.name + ".store")
    parent = out.parent if str(out.parent) else Path(".")
    if parent.exists() and not parent.is_dir():
        raise UsageError(f"--out {out}: {parent} is a file, not a folder")
    if not parent.exists():
        raise UsageError(f"--out {out}: folder {parent} does not exist")
    if out.is_dir():
        raise UsageError(f"--out {out}: is a folder; give a file name")
    sidecar = out.with_suffix(".json")
    if sidecar.is_dir():
        raise UsageError(f"--out {out}: its sidecar {sidecar} is a folder")
    try:
        check_sidecar_free(out)  # X.parquet never replaces X.csv's sidecar, nor a user's X.json
    except SidecarConflict as conflict:
        raise UsageError(f"--out {conflict}") from None
    if store.exists() and not store.is_dir():
        raise UsageError(f"--out {out}: {store} (where the finished tasks are kept) is a file")
    if store.is_dir() and not (store / OWNER_FILE).is_file():
        raise UsageError(f"--out {out}: {store} exists and was not made by 'aql run' (a sweep "
                         "store?); it is left alone: move it or give another --out")
    inside = enclosing_store(out)
    if inside is not None:
        raise UsageError(f"--out {out}: is inside the sweep store {inside}; write the table "
                         "outside it")
    if map_path is not None and out.resolve() == Path(map_path).resolve():
        raise UsageError(f"--out {out}: is the map file itself; writing it would destroy the map")
    for target in (out, sidecar):
        if target.exists() and not os.access(target, os.W_OK):
            raise UsageError(f"--out {out}: {target} is read-only")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise UsageError(f"--out {out}: folder {parent} is not writable")
    return sidecar, store


class TableWriter:
    """The tidy table, written to ``out`` task by task in the sweep's order as the tasks' partitions
    are stored (:meth:`stored`, the engine's callback): the main process writes while the workers
    compute. Into a temporary file (:class:`aql.paths.write_atomically`'s), renamed to ``out``
    by :meth:`finish` or deleted by :meth:`discard`."""

    def __init__(self, sweep, out: Path):
        self.sweep, self.out = sweep, out
        self.order = [(point, key) for point, keys in zip(sweep.points, sweep.keys) for key in keys]
        self.identities = {id(point): sweep.identity(point) for point in sweep.points}
        self.ready: set[str] = set()
        self.written = 0  # entries of self.order written
        self.rows = 0
        self.writer = self.sink = None
        self.placing = write_atomically(out)
        self.temporary = self.placing.temporary

    def stored(self, key: str) -> None:
        """Task ``key`` is in the store: write every task up to the first one that is not."""
        raise_if_signalled()
        self.ready.add(key)
        while self.written < len(self.order) and self.order[self.written][1] in self.ready:
            self._write(*self.order[self.written])
            self.written += 1

    def _write(self, point, key: str) -> None:
        from ..runs.engine import explode_episodes

        table = explode_episodes(self.sweep.task_table(key, self.identities[id(point)]))
        if self.writer is None:
            self._open(table.schema)
        self.writer.write_table(table)
        self.rows += table.num_rows

    def _open(self, schema) -> None:
        import pyarrow.csv as pacsv
        import pyarrow.parquet as pq

        if self.out.suffix == ".csv":
            # the header plain, as every other table of the project (pyarrow quotes it)
            self.temporary.write_text(",".join(schema.names) + "\n")
            self.sink = open(self.temporary, "ab")
            self.writer = pacsv.CSVWriter(self.sink, schema, write_options=pacsv.WriteOptions(
                include_header=False, quoting_style="none"))
        else:
            self.writer = pq.ParquetWriter(self.temporary, schema, compression="zstd")

    def finish(self) -> int:
        """Write what is left, put the table in place; returns its rows."""
        for point, key in self.order[self.written:]:
            self._write(point, key)
        self.written = len(self.order)
        self._close()
        self.placing.place()
        return self.rows

    def discard(self) -> None:
        """Close and delete the temporary file (nothing of it is left when the run stops)."""
        self._close()
        self.placing.discard()

    def _close(self) -> None:
        if self.writer is not None:
            self.writer.close()
            self.writer = None
        if self.sink is not None:
            self.sink.close()
            self.sink = None


def write_table(sweep, out: Path) -> int:
    """Write a finished sweep's tidy rows to ``out`` (CSV or Parquet) task by task; returns the rows."""
    writer = TableWriter(sweep, out)
    try:
        return writer.finish()
    finally:
        writer.discard()


def own_store(store: Path) -> bool:
    """Make ``store`` as this command's own (marked with :data:`OWNER_FILE`); whether it was made
    now (False: an earlier, interrupted run of this command made it)."""
    if store.is_dir():
        return False
    store.mkdir()
    (store / OWNER_FILE).write_text("made by 'aql run' for its table; deleted when the table is "
                                    "written\n")
    return True


def main(args) -> int:
    from ..provenance import write_sidecar
    from ..runs.engine import Sweep, check_tasks_fit, plan, run_sweep
    from ..learners.record import EPISODE_ARRAYS
    from ..runs.spec import check_root_seed, format_seeds, make_spec, parse_seeds
    from ..runs.store import StoreError, file_sha256, remove_if_no_work, remove_stale_temporaries
    from ..world.grid import load_map

    seeds = parse_seeds(args.seeds, "--seeds")
    check_root_seed(args.root_seed, "--root-seed")
    config = config_from(args)
    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers must be >= 1, got {args.workers}")
    if args.batch_seeds < 1:
        raise UsageError(f"--batch-seeds must be >= 1, got {args.batch_seeds}")
    sidecar, store = check_output(args.out, args.map)
    grid = load_map(args.map)
    tracked = None if args.track is None else [parse_pair(text) for text in args.track]
    algorithms = list(dict.fromkeys(args.algorithm))
    spec = make_spec([grid], algorithms, seeds, config, args.root_seed, tuple(EPISODE_ARRAYS),
                     tracked, args.batch_seeds, name=args.out.stem)
    started = time.perf_counter()
    points, keys, tasks = plan(spec)
    check_tasks_fit(tasks.values())  # before anything is made or compiled
    for leftover in (args.out, sidecar):  # what a run killed outright (kill -9) left
        remove_stale_temporaries(leftover)
    if args.scheduler is None:  # on Dask the workers load it
        load_compiled_loop()
    bar = ProgressBar(f"{'+'.join(algorithms)}", enabled=not args.quiet)
    table = TableWriter(Sweep(store, spec, points, keys, tasks), args.out)
    made = False
    try:
        try:
            with deferred_signals():  # the folder and its mark together, or neither
                made = own_store(store)
            sweep = run_sweep(spec, store, args.workers, args.scheduler, progress=bar,
                              stored=table.stored)
        except BaseException as error:
            if made:
                with deferred_signals():
                    remove_if_no_work(store)
            if isinstance(error, StoreError):
                raise UsageError(str(error)) from None
            raise
        finally:
            bar.close()
        raise_if_signalled()
        with deferred_signals():  # the table, its sidecar and the store's removal: no signal between
            rows = table.finish()
            try:
                write_sidecar(args.out, {
                    "algorithms": algorithms,
                    "seeds": args.seeds,
                    "seed_ranges": format_seeds(seeds),  # every seed, as parse_seeds reads it: "0-999"
                    "root_seed": args.root_seed,
                    "tracked_pairs": [list(p) for p in sweep.tasks[sweep.keys[0][0]].tracked_pairs or ()]
                    if tracked else None,
                    "map": str(args.map or PAPER_MAP.name),
                    "map_text": grid.to_text(),
                    "config": {name: getattr(config, name) for name in Config.names()},
                    "rows": rows,
                    "format": args.out.suffix.lstrip("."),
                    "table_sha256": file_sha256(args.out),
                })
            except BaseException:  # a table without its sidecar is not left: rerun to write both
                args.out.unlink(missing_ok=True)
                raise
            if (store / OWNER_FILE).is_file():  # never a folder this command did not make
                shutil.rmtree(store, ignore_errors=True)
    finally:
        table.discard()
    if not args.quiet:
        print(f"wrote {args.out} ({rows} rows) in {time.perf_counter() - started:.1f} s",
              file=sys.stderr)
    return 0
