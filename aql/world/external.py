"""Worlds read from Gymnasium environments that aql did not write (FrozenLake, CliffWalking).

Gymnasium's toy_text environments expose their whole dynamics as a table
``env.unwrapped.P[s][a] = [(probability, next state, reward, terminated), ...]``.
:func:`world_from_env` turns such a table into an aql
:class:`~aql.world.transitions.World`, so the compiled protocol runs on it::

    lake = frozen_lake_world("8x8")
    record = aql.run("aql", 0, lake.config(), world=lake.world)

What a table does not say is which transitions are failures, the events the
accelerated algorithm blames (Table II). A failure rule says it: a function
``is_failure(state, action, next_state, reward, terminated) -> bool``. A
transition is then INTO_FAIL when the rule says so, INTO_GOAL when it ends
the episode (``terminated``) and is no failure, and PLAIN otherwise.

The conventions differ from aql's grid (:mod:`aql.world.grid`), and so do
those of the two environments between themselves:

- FrozenLake numbers its states from the *top-left* cell, ``row * ncol + col``
  with row 0 the top row, and its actions 0 Left, 1 Down, 2 Right, 3 Up. The
  paper-numbering helpers of :mod:`aql.world.grid` (state 1 bottom-left;
  East, West, South, North) do not apply to it. Its ``F`` is a *frozen* cell,
  free to walk on (not aql's fail cell); ``H``, a hole, is the fail state, and
  it ends the episode: the paper's default reading (METHOD.md #3).
- CliffWalking (4 x 12, states from the top-left, actions 0 Up, 1 Right,
  2 Down, 3 Left) gives -100 for a step into the cliff and puts the agent back
  on the start *without ending the episode*: a fail state under METHOD.md #3's
  alternative reading, so a run on it needs ``fail_ends_episode=False``
  (:func:`cliff_walking_world` says so in its ``config_changes``).
- Both keep the agent in place at an edge instead of masking the move, so
  every action is valid in every state.

World's docstring says outcome 0 is the intended move; in a world read from a
table the outcomes keep the table's order instead (slippery FrozenLake lists
``(a - 1) % 4, a, (a + 1) % 4``), so outcome 0 is whatever the table puts first.
"""

from __future__ import annotations

from typing import Callable, NamedTuple, Sequence

import gymnasium
import numpy as np
from gymnasium import spaces

from ..config import Config
from .transitions import INTO_FAIL, INTO_GOAL, PLAIN, World

FailureRule = Callable[[int, int, int, float, bool], bool]
PROBABILITY_TOLERANCE = 1e-6  # how far the outcomes of a pair may sum from 1
FROZEN_LAKE_MAPS = ("4x4", "8x8")
FROZEN_LAKE_CELLS = "SFHG"
CLIFF_REWARD = -100  # CliffWalking's reward for a step into the cliff, and no other step's


class UnsupportedEnvError(ValueError):
    """An environment aql cannot learn on or read a world from; the message names the problem."""


class ExternalWorld(NamedTuple):
    """A world read from a Gymnasium environment, with what a run on it needs.

    world           the aql World (0-based states and actions, the environment's own numbering)
    env             the environment it was read from (for :func:`aql.learners.env_loop.run_env`)
    is_failure      the failure rule its transitions were classified with
    config_changes  the :class:`~aql.config.Config` fields the environment's conventions need
    description     those conventions in words
    """

    world: World
    env: gymnasium.Env
    is_failure: FailureRule
    config_changes: dict
    description: str

    def config(self, base: Config | None = None) -> Config:
        """``base`` (default: the paper's Config) with :attr:`config_changes` applied."""
        return (base if base is not None else Config()).replace(**self.config_changes)


# --- reading a table --------------------------------------------------------------

def discrete_sizes(env) -> tuple[int, int]:
    """``(n_states, n_actions)`` of an env with Discrete observation and action spaces from 0."""
    if not isinstance(env, gymnasium.Env):
        raise UnsupportedEnvError(f"expected a gymnasium.Env, got {type(env).__name__}")
    sizes = []
    for what in ("observation", "action"):
        space = getattr(env, f"{what}_space", None)
        if not isinstance(space, spaces.Discrete):
            raise UnsupportedEnvError(
                f"the {what} space must be Discrete (a finite set numbered 0..n-1), got {space}")
        if int(space.start) != 0:
            raise UnsupportedEnvError(
                f"the {what} space must be numbered from 0, got Discrete({space.n}, "
                f"start={space.start})")
        sizes.append(int(space.n))
    return sizes[0], sizes[1]


def start_state(env) -> int:
    """The start of ``env.unwrapped``: from ``initial_state_distrib`` or ``start_state_index``.

    Raises :class:`UnsupportedEnvError` if the start is not one single state
    (Taxi, for one, starts anywhere) or the env tells neither.
    """
    base = env.unwrapped
    distribution = getattr(base, "initial_state_distrib", None)
    if distribution is not None:
        starts = np.flatnonzero(np.asarray(distribution, dtype=float) > 0.0)
        if len(starts) != 1:
            raise UnsupportedEnvError(
                f"the start is not a single state: initial_state_distrib gives {len(starts)} "
                "states a positive probability; pass start= to choose one")
        return int(starts[0])
    if getattr(base, "start_state_index", None) is not None:
        return int(base.start_state_index)
    raise UnsupportedEnvError(
        f"cannot tell the start state of {type(base).__name__}: it has neither "
        "initial_state_distrib nor start_state_index; pass start=")


def env_transition_table(env) -> dict:
    """``env.unwrapped.P``, or a clear error if the environment has no such table."""
    table = getattr(env.unwrapped, "P", None)
    if table is None:
        raise UnsupportedEnvError(
            f"{type(env.unwrapped).__name__} has no transition table P (toy_text's "
            "P[s][a] = [(probability, next state, reward, terminated), ...]); run the learners "
            "through its reset/step with aql.learners.env_loop.run_env instead")
    return table


def pair_outcomes(table, s: int, a: int, n_states: int) -> list[tuple[float, int, float, bool]]:
    """The outcomes ``(probability, next state, reward, terminated)`` of ``table[s][a]``."""
    try:
        entries = list(table[s][a])
    except (KeyError, IndexError, TypeError):
        raise UnsupportedEnvError(f"transition table P has no entry P[{s}][{a}]") from None
    if not entries:
        raise UnsupportedEnvError(f"P[{s}][{a}] lists no outcome")
    outcomes = []
    for entry in entries:
        if len(entry) != 4:
            raise UnsupportedEnvError(
                f"P[{s}][{a}] has {entry!r}; expected "
                "(probability, next state, reward, terminated)")
        probability, s_next, reward, terminated = entry
        if not 0 <= int(s_next) < n_states:
            raise UnsupportedEnvError(
                f"P[{s}][{a}] leads to state {s_next}, outside 0..{n_states - 1}")
        if not 0.0 <= float(probability) <= 1.0:
            raise UnsupportedEnvError(f"P[{s}][{a}] has probability {probability}, outside [0, 1]")
        outcomes.append((float(probability), int(s_next), float(reward), bool(terminated)))
    total = sum(p for p, _, _, _ in outcomes)
    if abs(total - 1.0) > PROBABILITY_TOLERANCE:
        raise UnsupportedEnvError(f"the outcomes of P[{s}][{a}] sum to {total}, not 1")
    return outcomes


def world_from_env(env, is_failure: FailureRule, *, start: int | None = None,
                   goal_states: Sequence[int] = (), fail_states: Sequence[int] = (),
                   valid: np.ndarray | None = None) -> World:
    """An aql World from the toy_text-style table ``env.unwrapped.P`` (module docstring).

    For each (s, a) the outcomes of ``P[s][a]``, in P's order, become outcomes
    ``k`` of the World: ``next_state``, ``cum_prob`` (the last exactly 1),
    ``reward`` and ``kind``: INTO_FAIL when ``is_failure(s, a, s', reward,
    terminated)``, else INTO_GOAL when ``terminated``, else PLAIN. Every action
    is valid unless ``valid[s, a]`` says otherwise. ``start`` defaults to the
    env's own single start (:func:`start_state`). ``goal_states`` and
    ``fail_states`` mark ``is_goal`` / ``is_fail``, which only drawings read
    (the loop reads ``kind``); by default none. The World is stochastic when
    some pair has more than one outcome.
    """
    n_states, n_actions = discrete_sizes(env)
    table = env_transition_table(env)
    outcomes = [[pair_outcomes(table, s, a, n_states) for a in range(n_actions)]
                for s in range(n_states)]
    width = max(len(o) for row in outcomes for o in row)
    next_state = np.repeat(np.arange(n_states, dtype=np.int64), n_actions * width)
    next_state = next_state.reshape(n_states, n_actions, width)
    probability = np.zeros((n_states, n_actions, width))
    reward = np.zeros((n_states, n_actions, width))
    kind = np.full((n_states, n_actions, width), PLAIN, dtype=np.int8)
    n_outcomes = np.zeros((n_states, n_actions), dtype=np.int64)
    for s in range(n_states):
        for a in range(n_actions):
            for k, (p, s_next, r, terminated) in enumerate(outcomes[s][a]):
                probability[s, a, k] = p
                next_state[s, a, k] = s_next
                reward[s, a, k] = r
                if is_failure(s, a, s_next, r, terminated):
                    kind[s, a, k] = INTO_FAIL
                elif terminated:
                    kind[s, a, k] = INTO_GOAL
            n_outcomes[s, a] = len(outcomes[s][a])
    cum_prob = np.cumsum(probability, axis=2)
    last = np.arange(width)[None, None, :] >= (n_outcomes - 1)[:, :, None]
    cum_prob[last] = 1.0  # exactly 1 from the last outcome on, as build_world does
    return World(
        next_state=next_state, cum_prob=cum_prob, reward=reward, kind=kind,
        n_outcomes=n_outcomes,
        valid=valid_actions(valid, n_states, n_actions),
        is_goal=state_flags(goal_states, n_states, "goal_states"),
        is_fail=state_flags(fail_states, n_states, "fail_states"),
        start=checked_start(start, env, n_states),
        stochastic=bool((n_outcomes > 1).any()),
    )


def valid_actions(valid, n_states: int, n_actions: int) -> np.ndarray:
    """``valid`` as a checked bool array, or every action valid."""
    if valid is None:
        return np.ones((n_states, n_actions), dtype=np.bool_)
    valid = np.asarray(valid, dtype=np.bool_)
    if valid.shape != (n_states, n_actions):
        raise UnsupportedEnvError(
            f"valid must have shape ({n_states}, {n_actions}), got {valid.shape}")
    if not valid.any(axis=1).all():
        raise UnsupportedEnvError(
            f"valid leaves state {int(np.flatnonzero(~valid.any(axis=1))[0])} without an action")
    return valid.copy()


def state_flags(states: Sequence[int], n_states: int, what: str) -> np.ndarray:
    """A bool per state, True for ``states``."""
    flags = np.zeros(n_states, dtype=np.bool_)
    for s in states:
        if not 0 <= int(s) < n_states:
            raise UnsupportedEnvError(f"{what}: state {s} is outside 0..{n_states - 1}")
        flags[int(s)] = True
    return flags


def checked_start(start: int | None, env, n_states: int) -> int:
    if start is None:
        return start_state(env)
    if not 0 <= int(start) < n_states:
        raise UnsupportedEnvError(f"start {start} is outside 0..{n_states - 1}")
    return int(start)


# --- failure rules ----------------------------------------------------------------

def entering(states: Sequence[int]) -> FailureRule:
    """The failure rule 'a move into one of ``states`` is a failure' (FrozenLake: its holes)."""
    failing = frozenset(int(s) for s in states)

    def is_failure(state, action, next_state, reward, terminated) -> bool:
        return int(next_state) in failing

    return is_failure


def cliff_failure(state, action, next_state, reward, terminated) -> bool:
    """CliffWalking's failure rule: a step into the cliff, the one step that gives -100."""
    return reward == CLIFF_REWARD


# --- FrozenLake ---------------------------------------------------------------------

def frozen_lake_cells(env, letter: str) -> np.ndarray:
    """The states of FrozenLake's cells marked ``letter`` (S, F, H or G), from the top-left."""
    return np.flatnonzero(env.unwrapped.desc.ravel() == letter.encode())


def frozen_lake_failure(env) -> FailureRule:
    """FrozenLake's failure rule: entering a hole ``H``."""
    return entering(frozen_lake_cells(env, "H"))


def check_frozen_lake_map(map_name: str | None, desc: Sequence[str] | None) -> None:
    if desc is None:
        if map_name not in FROZEN_LAKE_MAPS:
            raise ValueError(
                f"map_name must be one of {', '.join(FROZEN_LAKE_MAPS)} (or give desc), "
                f"got {map_name!r}")
        return
    rows = list(desc)
    if not rows or any(len(row) != len(rows[0]) for row in rows):
        raise ValueError("desc must be a non-empty list of rows of equal length")
    for number, row in enumerate(rows, start=1):
        bad = sorted(set(row) - set(FROZEN_LAKE_CELLS))
        if bad:
            raise ValueError(f"desc row {number}: unknown cell {bad[0]!r} (expected S, F, H or G)")
    if sum(row.count("S") for row in rows) != 1:
        raise ValueError("desc must have exactly one start cell 'S'")


def frozen_lake_env(map_name: str = "8x8", desc: Sequence[str] | None = None,
                    is_slippery: bool = False, success_rate: float = 1.0 / 3.0,
                    reward_schedule: tuple[float, float, float] = (100, -100, 0)):
    """``gymnasium.make("FrozenLake-v1", ...)``, by default deterministic with the paper's rewards.

    ``reward_schedule`` is FrozenLake's ``(goal, hole, frozen)``: the reward of
    a step into G, into H, and onto any other cell (S included), given when
    the cell is entered. (100, -100, 0) are the paper's goal, fail and plain
    rewards; Gymnasium's own default is (1, 0, 0). ``desc`` (rows, top row
    first, e.g. from ``generate_random_map``) replaces ``map_name``. Slippery:
    the intended move with ``success_rate``, each perpendicular one with the
    rest halved.
    """
    check_frozen_lake_map(map_name, desc)
    if len(reward_schedule) != 3:
        raise ValueError(
            f"reward_schedule must be (goal, hole, frozen), got {reward_schedule!r}")
    if not isinstance(is_slippery, bool):
        raise ValueError(f"is_slippery must be True or False, got {is_slippery!r}")
    if not 0.0 <= success_rate <= 1.0:
        raise ValueError(f"success_rate must be a probability in [0, 1], got {success_rate!r}")
    return gymnasium.make(
        "FrozenLake-v1", desc=None if desc is None else list(desc),
        map_name=map_name, is_slippery=is_slippery, success_rate=success_rate,
        reward_schedule=tuple(reward_schedule))


def frozen_lake_world(map_name: str = "8x8", desc: Sequence[str] | None = None,
                      is_slippery: bool = False, success_rate: float = 1.0 / 3.0,
                      reward_schedule: tuple[float, float, float] = (100, -100, 0)
                      ) -> ExternalWorld:
    """FrozenLake (:func:`frozen_lake_env`) as an aql world; a hole is the fail state.

    A hole ends the episode, the paper's default reading, so the Config needs
    no change. ``is_goal`` marks the G cell, ``is_fail`` the holes.
    """
    env = frozen_lake_env(map_name, desc, is_slippery, success_rate, reward_schedule)
    is_failure = frozen_lake_failure(env)
    world = world_from_env(env, is_failure, goal_states=frozen_lake_cells(env, "G"),
                           fail_states=frozen_lake_cells(env, "H"))
    nrow, ncol = env.unwrapped.desc.shape
    goal, hole, frozen = reward_schedule
    slips = (f"slippery: the intended move with probability {success_rate:.4g}, each "
             "perpendicular move with half the rest" if is_slippery else "deterministic")
    description = (
        f"FrozenLake {nrow}x{ncol}, {slips}. States 0..{nrow * ncol - 1} row by row from the "
        "top-left (row * ncol + col, row 0 the top row); actions 0 Left, 1 Down, 2 Right, "
        "3 Up, so aql.world.grid's paper numbering does not apply. F is frozen (free), "
        f"H a hole: the fail state ({hole}), which ends the episode (METHOD.md #3, the "
        f"paper's default reading); G the goal ({goal}); any other step {frozen}. A move off "
        "the edge stays put: every action is valid.")
    return ExternalWorld(world, env, is_failure, {}, description)


# --- CliffWalking ---------------------------------------------------------------------

def cliff_walking_world(is_slippery: bool = False) -> ExternalWorld:
    """CliffWalking-v1 as an aql world; the cliff is a failure that does not end the episode.

    A step into the cliff gives -100 and puts the agent back on the start (36),
    the episode going on: METHOD.md #3's alternative reading, so the config
    changes are ``{"fail_ends_episode": False}`` (:meth:`ExternalWorld.config`).
    ``is_goal`` marks state 47; ``is_fail`` the cliff cells 37..46, for drawing
    only, as the agent is never in one.
    """
    if not isinstance(is_slippery, bool):
        raise ValueError(f"is_slippery must be True or False, got {is_slippery!r}")
    env = gymnasium.make("CliffWalking-v1", is_slippery=is_slippery)
    nrow, ncol = env.unwrapped.shape
    # As its docstring lays them out: the cliff along the bottom row but its two ends, which
    # are the start (bottom-left) and the goal (bottom-right).
    cliff = np.arange((nrow - 1) * ncol + 1, nrow * ncol - 1)
    goal = nrow * ncol - 1
    world = world_from_env(env, cliff_failure, goal_states=(goal,), fail_states=cliff)
    description = (
        f"CliffWalking 4x12{', slippery' if is_slippery else ''}. States 0..47 row by row "
        "from the top-left; actions 0 Up, 1 Right, 2 Down, 3 Left (not aql's numbering). "
        f"Start {world.start}, goal {goal}; every step -1; a step into the cliff "
        f"({int(cliff[0])}..{int(cliff[-1])}) gives -100 and puts the agent back on the start "
        "without ending the episode: a failure under METHOD.md #3's alternative reading, "
        "so runs need fail_ends_episode=False. A move off the edge stays put: every action "
        "is valid.")
    return ExternalWorld(world, env, cliff_failure, {"fail_ends_episode": False}, description)


def world_from_spec(env_id: str, kwargs: dict) -> ExternalWorld:
    """The world a sweep spec's ``gym:`` entry names (:mod:`aql.runs.spec`).

    ``FrozenLake-v1`` takes the arguments of :func:`frozen_lake_world`, plus
    ``random_map_seed`` (and ``size``, default 8; ``frozen``, default 0.8) for a map
    drawn by Gymnasium's ``generate_random_map``; ``CliffWalking-v1`` those of
    :func:`cliff_walking_world`.
    """
    kwargs = dict(kwargs)
    if env_id == "FrozenLake-v1":
        if "random_map_seed" in kwargs:
            from gymnasium.envs.toy_text.frozen_lake import generate_random_map

            seed = kwargs.pop("random_map_seed")
            size, frozen = kwargs.pop("size", 8), kwargs.pop("frozen", 0.8)
            kwargs["desc"] = generate_random_map(size=size, p=frozen, seed=seed)
            kwargs["map_name"] = None
        if "reward_schedule" in kwargs:
            kwargs["reward_schedule"] = tuple(kwargs["reward_schedule"])
        return frozen_lake_world(**kwargs)
    if env_id == "CliffWalking-v1":
        return cliff_walking_world(**kwargs)
    raise UnsupportedEnvError(f"{env_id}: a sweep can read FrozenLake-v1 or CliffWalking-v1 "
                              "(other environments: aql.world.external.world_from_env)")
