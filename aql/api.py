"""What a reader calls: one run of the protocol (:func:`run`), or many seeds (:func:`run_seeds`).

Both sit above the layers they use: :func:`run` builds the world and hands it
to :func:`aql.runs.experiment.run_in_world`; :func:`run_seeds` makes a spec and
runs it through the sweep engine (:func:`aql.runs.engine.run_sweep`), so many
seeds are stored, resumed and spread over processes the way a sweep's are.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Callable, Iterable, Sequence

from .config import DEFAULT_ROOT_SEED, Config, ConfigError
from .learners.record import EPISODE_ARRAYS, RunRecord, resolve_tracked, tracked_indices
from .runs.engine import run_sweep
from .runs.experiment import check_memory, run_in_world, warn_if_cap_below_path
from .runs.spec import make_spec
from .world.grid import GridMap, load_map
from .world.transitions import World, build_world

if TYPE_CHECKING:
    import pandas as pd


def run(
    algorithm: str,
    seed: int,
    config: Config | None = None,
    grid: GridMap | None = None,
    root_seed: int = DEFAULT_ROOT_SEED,
    tracked_pairs: Sequence[tuple[int, int]] | None = None,
    trace_window: tuple[int, int] | None = None,
    trace_capacity: int = 200_000,
    world: World | None = None,
) -> RunRecord:
    """One run of the paper's protocol (``algorithm`` 'ql' or 'aql') for one seed.

    The world is the map ``grid`` (default: the reconstruction of Fig. 3) with
    the config's slip, or a ready ``world`` (one built from another
    environment's transition table, :mod:`aql.world.external`). ``tracked_pairs``
    (paper numbering) get their QN and update count recorded after every
    episode; by default the paper's Fig. 5 pairs that exist in the world.
    ``trace_window=(first, last)`` records every step of episodes first..last
    (1-based, inclusive) with the pF each pair was given, for Fig. 2.
    """
    config = config if config is not None else Config()
    if world is None:
        grid = grid if grid is not None else load_map()
        world = build_world(grid, config.slip, config.slip_model)
        where = grid.source
        warn_if_cap_below_path(grid, config)
    elif grid is not None:
        raise ConfigError("give a map (grid) or a world, not both")
    elif config.slip != 0.0:
        raise ConfigError("slip applies to grid maps; a ready world has its own transitions")
    else:
        where = "the given world"
    return run_in_world(algorithm, seed, config, world, where, root_seed, tracked_pairs,
                        trace_window, trace_capacity)


def run_seeds(
    algorithm: str | Sequence[str],
    seeds: Iterable[int],
    config: Config | None = None,
    grid: GridMap | None = None,
    root_seed: int = DEFAULT_ROOT_SEED,
    tracked_pairs: Sequence[tuple[int, int]] | None = None,
    workers: int | None = None,
    chunk_size: int = 50,
    checkpoint_dir: str | Path | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> pd.DataFrame:
    """The protocol for many seeds, one tidy row per (algorithm, seed, episode).

    ``algorithm`` is 'ql', 'aql' or a list of them. Runs through the sweep
    engine (:func:`aql.runs.engine.run_sweep`): seeds in tasks of
    ``chunk_size`` over ``workers`` processes (default: every core); with
    ``checkpoint_dir`` the tasks are stored there and reused by a later call
    with the same inputs, so an interrupted run loses nothing already
    computed. ``progress(done, total)`` is called as runs finish. The result
    is the same whatever ``workers`` and ``chunk_size`` are. Refuses, naming
    the seeds, a table too large for the memory this machine has.
    """
    import pyarrow as pa

    config = config if config is not None else Config()
    grid = grid if grid is not None else load_map()
    algorithms = [algorithm] if isinstance(algorithm, str) else list(dict.fromkeys(algorithm))
    tracked_pairs = resolve_tracked(tracked_pairs, grid.n_states)
    tracked_indices(tracked_pairs, grid.n_states, grid.source)  # fail now, not in a worker
    columns = len(EPISODE_ARRAYS) + 2 * len(tracked_pairs)

    def check(n_seeds: int) -> None:
        check_memory(len(algorithms) * n_seeds * config.episodes * (columns + 3) * 8 * 2,
                     f"{n_seeds} seeds x {len(algorithms)} algorithms x {config.episodes} episodes")

    if hasattr(seeds, "__len__"):  # a range of 10**9 seeds is refused before it is listed
        check(len(seeds))
    seeds = [int(s) for s in seeds]
    if not seeds:
        raise ConfigError("no seeds to run")
    check(len(seeds))
    spec = make_spec([grid], algorithms, seeds, config, root_seed, tuple(EPISODE_ARRAYS),
                     tracked_pairs, chunk_size)
    sweep = run_sweep(spec, checkpoint_dir, workers, progress=progress)
    tables = [table for _, table in sweep.episode_tables()]
    return pa.concat_tables(tables).to_pandas()


