"""One run of the protocol in a world built once, and what a run needs of the machine.

Its seeds and its record are :mod:`aql.learners.record`'s; :func:`aql.api.run`
and :func:`aql.api.run_seeds` are the calls a reader makes.
"""

from __future__ import annotations

import warnings
from typing import Sequence

from ..config import DEFAULT_ROOT_SEED, Config, ConfigError
from ..learners.protocol import run_protocol
from ..learners.record import (
    RunRecord,
    check_algorithm,
    generators,
    resolve_tracked,
    tracked_indices,
)
from ..learners.stopping import call_stoppable
from ..world.grid import GridMap
from ..world.transitions import World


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
    """:func:`aql.api.run` in a world already built (its slip, if any, is the world's; ``where`` names it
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
    from ..world.transitions import build_world

    tiny = build_world(parse_map("SG\n", "<warm-up>"))
    run_in_world("aql", 0, Config(episodes=1), tiny, "<warm-up>", tracked_pairs=((1, 1),))
