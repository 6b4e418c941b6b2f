"""What one run of the protocol is and leaves: its random streams, its record, its per-episode arrays.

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

from dataclasses import dataclass
from typing import TYPE_CHECKING, Sequence

import numpy as np

from ..config import ALGORITHMS, DEFAULT_ROOT_SEED, PAPER_TRACKED_PAIRS, Config, ConfigError
from ..world.grid import action_index, state_index
from .protocol import GREEDY_ENDS, OUTCOMES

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
    """``algorithm`` if it is one of :data:`aql.config.ALGORITHMS`, else ConfigError naming them."""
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
        the names of :data:`EPISODE_ARRAYS` (codes as their names)."""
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


# Per-episode records a sweep can keep, as list columns: name -> what (in the order of
# ``aql run``'s tidy table).
EPISODE_ARRAYS = {
    "tau": "the temperature of eq. (6) in each episode",
    "new_pairs": "state-action pairs taken for the first time in each episode",
    "new_states": "states left for the first time in each episode",
    "fails_foreseen": "fail moves of each episode whose pair was already blamed (pF > 0)",
    "fails_feared": "fail moves of each episode whose pair already had QN < 0",
    "train_steps": "training steps of each episode",
    "train_fails": "moves into a fail state in each episode",
    "outcome": "how each training episode ended: goal, fail or truncated",
    "greedy_steps": "greedy length after each episode (greedy_cap when it reaches no goal)",
    "greedy_end": "how each greedy run ended: goal, fail, loop or cap",
    "greedy_sum_q_normal": "sum of QN along each greedy path",
    "greedy_sum_q_total": "sum of QT along each greedy path",
    "greedy_success": "share of each episode's greedy runs reaching a goal",
    "greedy_mean_steps": "their mean length",
    "tracked_q": "QN of each tracked pair after each episode (columns q_<state>_<action>)",
    "tracked_updates": "eq. (1) updates of each tracked pair so far (updates_<state>_<action>)",
}
# Arrays stored as codes, and the names the codes stand for.
EPISODE_CODES = {"outcome": OUTCOMES, "greedy_end": GREEDY_ENDS}


def episode_arrays(record: RunRecord, names) -> dict[str, np.ndarray]:
    """The chosen per-episode arrays of a run; a tracked pair's become ``q_<s>_<a>`` etc."""
    arrays = {}
    for name in names:
        if name not in EPISODE_ARRAYS:
            raise KeyError(name)
        if name in ("tracked_q", "tracked_updates"):
            prefix = "q" if name == "tracked_q" else "updates"
            values = getattr(record, name)
            for j, pair in enumerate(record.tracked_pairs):
                arrays[pair_column(prefix, pair)] = values[:, j]
        else:
            arrays[name] = getattr(record, name)
    return arrays
