"""The world as arrays the compiled loop reads: a transition table, possibly stochastic.

Every move of the learners goes through :func:`step`. In the paper's world
(Section IV-A: "a deterministic one") each action has one outcome. The paper
leaves "nondeterministic environment" as further work; a slip probability
``slip`` gives each action several outcomes (METHOD.md #19):

- ``uniform``: with probability ``1 - slip`` the chosen move; with ``slip``
  another valid move of the state instead, drawn uniformly;
- ``perpendicular`` (Gymnasium FrozenLake's slippery rule): the chosen move
  with ``1 - slip``, each of the two perpendicular moves with ``slip / 2``;
  a perpendicular move that would leave the grid leaves the agent where it
  is, as FrozenLake does at its edges.

With ``slip = 0`` every action has exactly one outcome and :func:`step` draws
nothing from the generator, so the runs are those of the deterministic world.

A transition is classified (``kind``) as plain, into a goal (it ends the
episode, a success) or a failure: on a grid, by the cell it enters. A world
built from another environment's table (:mod:`aql.world.external`) may have
failures that do not enter a fail *state* (CliffWalking's cliff sends the
agent back to the start), which is why the kind belongs to the transition.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from .. import jit  # noqa: F401  (first: numba's cache folder, keyed by the compiled source)

from .grid import (
    ACTION_MOVES,
    FAIL,
    GOAL,
    N_ACTIONS,
    REWARD_FAIL,
    REWARD_GOAL,
    START,
    GridMap,
    breadth_first,
)

PLAIN, INTO_GOAL, INTO_FAIL = 0, 1, 2  # the kind of a transition
SLIP_MODELS = ("uniform", "perpendicular")
# The two moves perpendicular to each action (East, West, South, North).
PERPENDICULAR = ((2, 3), (2, 3), (0, 1), (0, 1))


class World(NamedTuple):
    """A world as arrays (0-based states and actions); outcome ``k`` of action ``a`` in ``s``:

    next_state[s, a, k]  the state it leads to
    cum_prob[s, a, k]    cumulative probability of outcomes 0..k (the last is 1)
    reward[s, a, k]      the reward of that transition
    kind[s, a, k]        PLAIN, INTO_GOAL (ends the episode) or INTO_FAIL
    n_outcomes[s, a]     how many outcomes action a has in s (1: deterministic)
    valid[s, a]          action a exists in s (on a grid: no move leaves it)
    is_goal[s], is_fail[s]  goal and fail *states* (for drawing; the loop reads ``kind``)
    start                the start state
    stochastic           some action has more than one outcome

    Outcome 0 is always the intended move. An invalid action keeps the
    agent in place with reward 0 and is never chosen by the learners.
    """

    next_state: np.ndarray
    cum_prob: np.ndarray
    reward: np.ndarray
    kind: np.ndarray
    n_outcomes: np.ndarray
    valid: np.ndarray
    is_goal: np.ndarray
    is_fail: np.ndarray
    start: int
    stochastic: bool

    def intended(self) -> np.ndarray:
        """``[s, a]``: the state the chosen move leads to when it does not slip."""
        return self.next_state[:, :, 0]


def check_slip(slip: float, slip_model: str) -> None:
    """Raise ``ValueError`` naming the problem for a slip outside [0, 1) or an unknown model."""
    if isinstance(slip, bool) or not isinstance(slip, (int, float)) or not 0.0 <= slip < 1.0:
        raise ValueError(f"slip must be a probability in [0, 1), got {slip!r}")
    if slip_model not in SLIP_MODELS:
        raise ValueError(f"slip_model must be one of {', '.join(SLIP_MODELS)}, got {slip_model!r}")


def build_world(grid: GridMap, slip: float = 0.0, slip_model: str = "uniform") -> World:
    """Transition table, valid-action masks and rewards of a map (Section IV-A), with slips."""
    check_slip(slip, slip_model)
    n = grid.n_states
    rows, cols = np.divmod(np.arange(n), grid.width)
    target = np.empty((n, N_ACTIONS), dtype=np.int64)
    valid = np.empty((n, N_ACTIONS), dtype=np.bool_)
    for a, (d_row, d_col) in enumerate(ACTION_MOVES):
        r, c = rows + d_row, cols + d_col
        valid[:, a] = (0 <= r) & (r < grid.height) & (0 <= c) & (c < grid.width)
        target[:, a] = np.where(valid[:, a], r * grid.width + c, np.arange(n))
    flat = grid.cells.ravel()
    is_goal = flat == GOAL
    is_fail = flat == FAIL

    if slip == 0.0:
        next_state = target[:, :, None].copy()
        probability = np.ones((n, N_ACTIONS, 1))
        n_outcomes = np.ones((n, N_ACTIONS), dtype=np.int64)
    else:  # outcomes of (s, a): [(probability, next state), ...], the intended move first
        width = N_ACTIONS if slip_model == "uniform" else 3
        next_state = np.repeat(np.arange(n, dtype=np.int64)[:, None], N_ACTIONS * width, axis=1)
        next_state = next_state.reshape(n, N_ACTIONS, width)
        probability = np.zeros((n, N_ACTIONS, width))
        probability[:, :, 0] = 1.0
        n_outcomes = np.ones((n, N_ACTIONS), dtype=np.int64)
        for s in range(n):
            for a in np.flatnonzero(valid[s]):
                outcomes = [(1.0 - slip, target[s, a])]
                if slip_model == "uniform":
                    others = [b for b in range(N_ACTIONS) if b != a and valid[s, b]]
                    outcomes += [(slip / len(others), target[s, b]) for b in others]
                else:
                    outcomes += [(slip / 2.0, target[s, b] if valid[s, b] else s)
                                 for b in PERPENDICULAR[a]]
                for k, (p, s_next) in enumerate(outcomes):
                    probability[s, a, k] = p
                    next_state[s, a, k] = s_next
                n_outcomes[s, a] = len(outcomes)
    cum_prob = np.cumsum(probability, axis=2)
    last = np.arange(cum_prob.shape[2])[None, None, :] >= (n_outcomes - 1)[:, :, None]
    cum_prob[last] = 1.0  # exactly 1 from the last outcome on, whatever the rounding
    entered = flat[next_state]
    moved = next_state != np.arange(n)[:, None, None]
    kind = np.where(moved & (entered == GOAL), INTO_GOAL,
                    np.where(moved & (entered == FAIL), INTO_FAIL, PLAIN)).astype(np.int8)
    reward = np.where(kind == INTO_GOAL, REWARD_GOAL,
                      np.where(kind == INTO_FAIL, REWARD_FAIL, 0.0))
    start = int(np.flatnonzero(flat == START)[0])
    return World(next_state, cum_prob, reward, kind, n_outcomes, valid, is_goal, is_fail, start,
                 bool((n_outcomes > 1).any()))


def shortest_world_path(world: World) -> int:
    """Fewest actions from the start into a goal through transitions of positive probability that
    are no failures; -1 if there is none (:func:`aql.world.grid.breadth_first` over the
    transition table)."""
    n = world.valid.shape[0]
    possible = world.valid[:, :, None] & (  # [s, a, k]: action a exists in s, outcome k too
        np.arange(world.next_state.shape[2]) < world.n_outcomes[:, :, None])
    next_state = world.next_state.reshape(n, -1).tolist()
    plain = (possible & (world.kind == PLAIN)).reshape(n, -1).tolist()
    into_goal = (possible & (world.kind == INTO_GOAL)).any(axis=(1, 2))  # one action from a goal

    def plain_moves(s: int) -> list[int]:
        return [s_next for s_next, ok in zip(next_state[s], plain[s]) if ok]

    search = breadth_first(n, [world.start], plain_moves, set(np.flatnonzero(into_goal).tolist()))
    return -1 if search.reached < 0 else search.distance[search.reached] + 1


@njit(cache=True, error_model="numpy")
def draw_outcome(cum_prob, state, action, n, rng):
    """One of the ``n`` outcomes of ``action`` in ``state``, drawn by their probabilities."""
    u = rng.random()
    for k in range(n - 1):
        if u < cum_prob[state, action, k]:
            return k
    return n - 1


@njit(cache=True, error_model="numpy")
def step(n_outcomes, cum_prob, state, action, rng):
    """The outcome ``k`` of ``action`` in ``state``: drawn from ``rng`` only if there are several.

    Called with ``world.n_outcomes`` and ``world.cum_prob``; the caller reads
    ``world.next_state[state, action, k]``, ``reward`` and ``kind``. In a world
    that is not ``stochastic`` every ``k`` is 0, and the compiled loop skips
    the call (``step(...) if world.stochastic else 0``): the lookup of
    ``n_outcomes`` it saves cost the paper's deterministic protocol 2-5%.
    Measured: with the draw written inline here, or with numba's
    ``inline="always"``, the deterministic loop ran 1.4-2 times slower; as it
    stands (small enough for LLVM to inline, the draw out of line) it costs a
    lookup and a branch.
    """
    n = n_outcomes[state, action]
    if n == 1:
        return 0
    return draw_outcome(cum_prob, state, action, n, rng)
