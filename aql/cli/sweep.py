"""``aql sweep SPEC.yaml --out DIR``: every run of a sweep spec (:mod:`aql.runs.spec`), resumable.

The tasks go to the store ``DIR`` (:mod:`aql.runs.store`) as they finish; a
rerun of the same command computes only what is missing. At the end the
whole table, one row per run (map, reading, algorithm, every option, seed,
results), is written to ``DIR/runs.parquet``. ``--jobs`` local processes by
default; ``--scheduler local`` runs a Dask LocalCluster in this process,
``--scheduler tcp://HOST:8786`` a running Dask cluster whose workers see DIR.
``--as-stored`` computes nothing and writes nothing but the ``--table`` asked for
(and its sidecar): it reads the store's runs as its manifest recorded them, once
the store is checked against the spec (every grid point, the root seed, the
seeds and their batches, what is recorded), and refuses any difference.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from ..learners.stopping import deferred_signals, raise_if_signalled
from . import UsageError, load_compiled_loop
from .progress import ProgressBar


def add_parser(commands) -> None:
    sweep = commands.add_parser("sweep", help="run a sweep spec (maps x readings x algorithms x "
                                "seeds) into a resumable store")
    sweep.add_argument("spec", type=Path, help="a sweep spec (YAML), e.g. data/sweeps/readings_reconstruction.yaml")
    sweep.add_argument("--out", type=Path, required=True, help="the store folder (created)")
    sweep.add_argument("--jobs", type=int, default=None, help="worker processes (default: every core)")
    sweep.add_argument("--scheduler", default=None, metavar="ADDRESS|local",
                       help="Dask: 'local' for a LocalCluster of --jobs workers, or "
                            "tcp://HOST:8786 (default: local processes, no Dask)")
    sweep.add_argument("--seeds", default=None, help="override the spec's seeds (A-B or a,b,c)")
    sweep.add_argument("--table", type=Path, default=None, metavar="FILE.parquet",
                       help="also write the per-run table there (e.g. the committed "
                            "data/sweeps/NAME.parquet of a study)")
    sweep.add_argument("--as-stored", action="store_true",
                       help="compute nothing: check the store against the spec (every grid point, "
                            "the root seed, the seeds) and write only the table asked for "
                            "(--table) of the runs it holds, with the task keys its manifest "
                            "recorded (runs computed by code that has changed since are read as "
                            "they are)")
    sweep.add_argument("--quiet", action="store_true", help="no progress on stderr")


def check_outside_stores(table: Path, out: Path) -> None:
    """UsageError if the table would be written inside a sweep store (this one or another): it
    would replace what the store holds."""
    from ..runs.store import enclosing_store

    inside = enclosing_store(table)
    if inside is None and out.resolve() in table.resolve().parents:
        inside = out
    if inside is not None:
        raise UsageError(f"--table {table}: is inside the sweep store {inside}; write the table "
                         "outside it")


def main(args) -> int:
    from ..runs.engine import run_sweep, write_runs
    from ..runs.spec import load_spec, parse_seeds

    if args.jobs is not None and args.jobs < 1:
        raise UsageError(f"--jobs must be >= 1, got {args.jobs}")
    if args.out.exists() and not args.out.is_dir():
        raise UsageError(f"--out {args.out}: exists and is not a folder")
    if args.table is not None:
        if args.table.suffix != ".parquet":
            raise UsageError(f"--table {args.table}: expected a .parquet file")
        if not args.table.parent.is_dir():
            raise UsageError(f"--table {args.table}: folder {args.table.parent} does not exist")
        if args.table.is_dir():
            raise UsageError(f"--table {args.table}: is a folder")
        check_outside_stores(args.table, args.out)
        from ..provenance import SidecarConflict, check_sidecar_free
        from ..runs.store import remove_stale_temporaries

        try:
            check_sidecar_free(args.table)
        except SidecarConflict as conflict:
            raise UsageError(f"--table {conflict}") from None
        for leftover in (args.table, args.table.with_suffix(".json")):
            remove_stale_temporaries(leftover)
    spec = load_spec(args.spec)
    if args.seeds is not None:
        spec = spec.replace(seeds=parse_seeds(args.seeds, "--seeds"))
    started = time.perf_counter()
    if args.as_stored:  # a pure read: nothing is computed, and only the --table asked for is written
        from ..runs.engine import read_manifest, sweep_as_stored

        sweep = sweep_as_stored(args.out, spec)
        rows = sum(len(sweep.tasks[key].seeds) for keys in sweep.keys for key in keys)
        if args.table is not None:
            manifest = read_manifest(sweep.root)
            rows = write_table(sweep, args, spec, {
                "result_code_fingerprint": manifest.get("code", "not recorded by the store"),
                "computed_by_code": manifest.get("code_fingerprint", "not recorded by the store's "
                                                 "manifest (written before it kept it)"),
            })
        if not args.quiet:
            print(f"{spec.name}: {rows} runs of {len(sweep.points)} grid points read as stored in "
                  f"{args.out}" + (f" -> {args.table}" if args.table else " (no --table: nothing "
                                   "written)"), file=sys.stderr)
        return 0
    if args.scheduler is None:  # on Dask the workers load it
        load_compiled_loop()
    # runs computed: grid points that an option cannot change (Q-learning under an option of
    # the accelerated algorithm alone) share their tasks, so the table has more rows
    bar = ProgressBar(spec.name, enabled=not args.quiet, unit="runs computed")
    try:
        sweep = run_sweep(spec, args.out, args.jobs, args.scheduler, progress=bar)
    finally:
        bar.close()
    raise_if_signalled()
    path, rows = write_runs(sweep)
    if args.table is not None:
        from ..runs.spec import result_code_fingerprint

        write_table(sweep, args, spec, {"result_code_fingerprint": result_code_fingerprint(),
                                        "computed_by_code": "the code of this sidecar's code_fingerprint"})
    if not args.quiet:
        computed = sum(len(task.seeds) for task in sweep.tasks.values())
        print(f"{spec.name}: {rows} runs of {len(sweep.points)} grid points, from {computed} runs "
              f"computed in {len(sweep.tasks)} tasks, in {time.perf_counter() - started:.1f} s "
              f"-> {path}", file=sys.stderr)
    return 0


def write_table(sweep, args, spec, computed_by: dict) -> int:
    """Write the per-run table to ``--table`` and its sidecar (``computed_by``: the result code's
    fingerprint and the whole code's that computed the runs); returns the rows."""
    from ..provenance import write_sidecar
    from ..runs.engine import write_runs

    with deferred_signals():  # the table and its sidecar: no signal between them
        _, rows = write_runs(sweep, args.table)
        try:
            write_sidecar(args.table, {
                "spec": spec.name, "spec_file": args.spec.name, "runs": rows,
                "grid_points": len(sweep.points), "tasks": len(sweep.tasks),
                "seeds": len(spec.seeds), "root_seed": spec.root_seed, **computed_by,
            })
        except BaseException:  # a table without its sidecar is not left
            args.table.unlink(missing_ok=True)
            raise
    return rows
