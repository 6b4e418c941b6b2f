"""Runs of the protocol: one seed, or many seeds spread over processes.

Seeds. Run ``seed`` of root seed ``root_seed`` draws from
``SeedSequence(root_seed, spawn_key=(seed,))``, the ``seed``-th child that
``SeedSequence(root_seed).spawn`` would give; it spawns three streams, one for
training (eq. (3) and the world's slips), one for the greedy runs' random
ties and one for the greedy runs' slips. A run therefore
depends on (root seed, seed, config, map) alone: not on which process ran
it, nor on what ran before it. Both algorithms get the same streams for the
same seed.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Callable, Iterable, Sequence

import numpy as np

from ..config import ALGORITHMS, DEFAULT_ROOT_SEED, PAPER_TRACKED_PAIRS, Config, ConfigError
from ..learners.protocol import GREEDY_ENDS, OUTCOMES, run_protocol
from ..learners.stopping import call_stoppable
from ..world.grid import GridMap, action_index, load_map, state_index
from ..world.transitions import World, build_world

if TYPE_CHECKING:  # pandas loads only where a table is made (a worker's runs need none)
    import pandas as pd



def generators(seed: int, root_seed: int = DEFAULT_ROOT_SEED):
    """The training, greedy-tie and greedy-slip generators of run ``seed`` (module docstring).

    The first two are the children 0 and 1 of the run's sequence whatever
    follows, so adding the third changed no deterministic run.
    """
    for name, value in (("seed", seed), ("root seed", root_seed)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
            raise ConfigError(f"{name} must be a non-negative integer, got {value!r}")
    sequence = np.random.SeedSequence(int(root_seed), spawn_key=(int(seed),))
    return tuple(np.random.default_rng(child) for child in sequence.spawn(3))


def check_algorithm(algorithm: str) -> str:
    if algorithm not in ALGORITHMS:
        raise ConfigError(f"algorithm must be one of {', '.join(ALGORITHMS)}, got {algorithm!r}")
    return algorithm


def tracked_indices(pairs: Sequence[tuple[int, int]], n_states: int, where: str):
    """0-based (states, actions) arrays of pairs given in the paper's numbering."""
    try:
        states = np.array([state_index(s, n_states) for s, _ in pairs], dtype=np.int64)
        actions = np.array([action_index(a) for _, a in pairs], dtype=np.int64)
    except ValueError as error:
        raise ConfigError(f"tracked pair: {error} on {where}") from None
    return states, actions


def resolve_tracked(pairs: Sequence[tuple[int, int]] | None, n_states: int):
    """The pairs to track: those given, or the paper's Fig. 5 pairs that exist in the world."""
    if pairs is None:
        pairs = [(s, a) for s, a in PAPER_TRACKED_PAIRS if s <= n_states]
    return tuple((int(s), int(a)) for s, a in pairs)


def pair_column(prefix: str, pair: tuple[int, int]) -> str:
    """Column name of a tracked pair, e.g. ``q_394_1`` for Q(394, 1)."""
    return f"{prefix}_{pair[0]}_{pair[1]}"


@dataclass
class RunRecord:
    """Everything one run of the protocol returns. States and actions are 0-based arrays."""

    algorithm: str
    seed: int
    root_seed: int
    config: Config
    tracked_pairs: tuple[tuple[int, int], ...]  # paper numbering
    train_steps: np.ndarray
    train_fails: np.ndarray
    outcome: np.ndarray  # codes into OUTCOMES
    tau: np.ndarray
    greedy_steps: np.ndarray  # actions to the goal, or greedy_cap (METHOD.md #11)
    greedy_end: np.ndarray  # codes into GREEDY_ENDS: goal, fail, loop, cap
    greedy_sum_q_normal: np.ndarray
    greedy_sum_q_total: np.ndarray
    greedy_success: np.ndarray  # share of the episode's greedy runs reaching a goal
    greedy_mean_steps: np.ndarray  # their mean length (NaN if none did)
    tracked_q: np.ndarray  # [episode, pair] QN after each episode
    tracked_updates: np.ndarray  # [episode, pair] eq. (1) updates so far
    new_pairs: np.ndarray  # pairs taken for the first time in each episode
    new_states: np.ndarray  # states left for the first time in each episode
    fails_foreseen: np.ndarray  # fail moves of each episode whose pair already had pF > 0
    fails_feared: np.ndarray  # fail moves of each episode whose pair already had QN < 0
    q_normal: np.ndarray  # final QN [state, action]
    p_fail: np.ndarray  # final pF [state, action]
    q_fail: np.ndarray  # final QF [state, action], eq. (2) at the last episode's tau
    updates: np.ndarray  # final count of eq. (1) updates [state, action]
    visits: np.ndarray  # final count of times each pair was taken in training [state, action]
    final_path: np.ndarray  # states of the last greedy run, S first, to wherever it ended
    trace: pd.DataFrame | None  # the recorded window (paper numbering), one row per step
    trace_overflow: bool

    def episode_columns(self) -> dict[str, np.ndarray]:
        """The per-episode records as named columns (see :meth:`episodes`), in the order and with
        the names of :data:`aql.runs.records.EPISODE_ARRAYS` (codes as their names)."""
        from .records import EPISODE_ARRAYS, EPISODE_CODES, episode_arrays

        n = len(self.train_steps)
        columns = {
            "algorithm": np.full(n, self.algorithm, dtype=object),
            "seed": np.full(n, self.seed),
            "episode": np.arange(1, n + 1),
        }
        for name, values in episode_arrays(self, EPISODE_ARRAYS).items():
            codes = EPISODE_CODES.get(name)
            columns[name] = np.array(codes, dtype=object)[values] if codes else values
        return columns

    def episodes(self) -> pd.DataFrame:
        """One tidy row per episode."""
        import pandas as pd

        return pd.DataFrame(self.episode_columns())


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


def warn_if_cap_below_path(grid: GridMap, config: Config) -> None:
    """A greedy cap below the map's shortest path can only ever record the cap: say so."""
    from ..world.grid import shortest_path_length

    if config.greedy_cap >= grid.n_states - 1:  # no fail-free shortest path is that long
        return
    shortest = shortest_path_length(grid)
    if shortest is not None and config.greedy_cap < shortest:
        warnings.warn(f"greedy_cap={config.greedy_cap} is below the shortest path of "
                      f"{grid.source} ({shortest} actions): every greedy run will end at the cap",
                      stacklevel=3)


def run_in_world(algorithm: str, seed: int, config: Config, world: World, where: str = "the world",
                 root_seed: int = DEFAULT_ROOT_SEED,
                 tracked_pairs: Sequence[tuple[int, int]] | None = None,
                 trace_window: tuple[int, int] | None = None,
                 trace_capacity: int = 200_000) -> RunRecord:
    """:func:`run` in a world already built (its slip, if any, is the world's; ``where`` names it
    in errors). Many runs of one world build it once and call this."""
    check_algorithm(algorithm)
    n_states = world.valid.shape[0]
    tracked_pairs = resolve_tracked(tracked_pairs, n_states)
    states, actions = tracked_indices(tracked_pairs, n_states, where)
    check_memory(run_bytes(config, n_states, trace_capacity if trace_window else 0),
                 f"one run (episodes={config.episodes}, greedy_cap={config.greedy_cap}"
                 + (f", trace_capacity={trace_capacity})" if trace_window else ")"))
    first, last = trace_window if trace_window is not None else (0, -1)
    if trace_window is not None and not 1 <= first <= last <= config.episodes:
        raise ConfigError(
            f"trace_window must satisfy 1 <= first <= last <= episodes ({config.episodes}), "
            f"got {trace_window}"
        )
    rng, tie_rng, move_rng = generators(seed, root_seed)
    out = call_stoppable(  # Ctrl-C or SIGTERM: stopped within an episode, one clean exception
        run_protocol, world, config.settings(accelerated=algorithm == "aql"), rng, tie_rng,
        move_rng, states, actions, int(first), int(last),
        int(trace_capacity) if trace_window else 0,
    )
    (train_steps, train_fails, outcome, tau, greedy_steps, greedy_end, g_normal, g_total,
     g_success, g_mean_steps, tracked_q, tracked_updates, new_pairs, new_states, fails_foreseen,
     fails_feared, q_normal, p_fail, q_fail, updates, visits, path,
     t_episode, t_step, t_state, t_action, t_next, t_p_fail, overflow) = out
    trace = None
    if trace_window is not None:
        import pandas as pd

        trace = pd.DataFrame({
            "episode": t_episode,
            "step": t_step,
            "state": t_state + 1,  # the paper's numbering
            "action": t_action + 1,
            "next_state": t_next + 1,
            "p_fail": t_p_fail,
        })
    return RunRecord(
        algorithm, int(seed), int(root_seed), config, tracked_pairs, train_steps, train_fails,
        outcome, tau, greedy_steps, greedy_end, g_normal, g_total, g_success, g_mean_steps,
        tracked_q, tracked_updates, new_pairs, new_states, fails_foreseen, fails_feared, q_normal,
        p_fail, q_fail, updates, visits, path, trace, bool(overflow),
    )


# --- many seeds ---------------------------------------------------------------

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

    from .engine import run_sweep
    from .records import EPISODE_ARRAYS
    from .spec import make_spec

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


def run_bytes(config: Config, n_states: int, trace_capacity: int = 0) -> int:
    """The memory one run allocates (bytes): its tables, per-episode records, greedy path, trace."""
    tables = 6 * n_states * 4 * 8
    episodes = config.episodes * (14 * 8 + 2 * 4 * 8)
    greedy = 2 * (config.greedy_cap + 1) * 8
    trace = trace_capacity * 6 * 8
    ring = 2 * (2 * config.c + 1) * 8  # the last 2c + 1 pairs (eq. 4)
    return tables + episodes + greedy + trace + ring


def check_memory(needed: int, what: str) -> None:
    """Refuse (ConfigError naming ``what``) a result needing more memory than is available."""
    if needed < 2**28:  # a quarter of a GiB: nothing to ask the system about
        return
    import psutil

    available = psutil.virtual_memory().available
    if needed > 0.8 * available:
        raise ConfigError(f"{what} would need about {needed / 2**30:.1f} GiB of memory, more "
                          f"than the {available / 2**30:.1f} GiB available; ask for fewer")


def warm_up() -> None:
    """Compile the loop (or load it from numba's cache) with a one-episode run."""
    from ..world.grid import parse_map

    tiny = parse_map("SG\n", "<warm-up>")
    run("aql", 0, Config(episodes=1), tiny, tracked_pairs=((1, 1),))
