"""The protocol through ``env.reset()`` / ``env.step()``: for environments without a table.

:func:`aql.learners.protocol.run_protocol` needs the whole world as arrays
(:mod:`aql.world.external` reads them from a toy_text table ``P``). An
environment with Discrete observation and action spaces but no such table
runs here instead, in plain Python, the same protocol step by step: training
episodes choosing by eq. (3) over ``QT = QN + QF``, eq. (1) or the fail
branch of Table II (the compiled ``blame_trace``), the greedy run(s) after
each episode. The equations are the very functions of
:mod:`aql.learners.equations` and :mod:`aql.learners.protocol`, called from
Python, and the learner draws from the generators of
:func:`aql.learners.record.generators` in the order ``run_protocol`` does. So
on a deterministic environment a run gives exactly the records of the
compiled engine on that environment's world (tested on FrozenLake and on
:class:`aql.world.gym_env.FailGridEnv`).

Where this path necessarily differs from the compiled one:

- the environment moves the agent, so its slips are drawn from the
  environment's own ``np_random``, not from the run's training and greedy-slip
  generators: on a slippery environment the records differ from the compiled
  engine's (they are still reproducible: see :func:`env_seed`);
- the environment is reset with :func:`env_seed` once before the first
  episode; every episode and every greedy run then starts with an unseeded
  ``reset()``, continuing its generator, as Gymnasium intends; a greedy run
  after a failure with ``greedy_on_fail='restart'`` resets the environment;
- valid actions are learned as they are seen: a state's actions are all valid
  until an ``info["action_mask"]`` (as :class:`~aql.world.gym_env.FailGridEnv`
  and Taxi give) says otherwise; a mask is read as a property of the state;
- a greedy run cannot know that a revisit means a loop: pass
  ``deterministic=True`` for a deterministic environment, and a revisit stops
  the run as a loop, as the compiled engine does (otherwise the run goes on
  to ``greedy_cap``: the same ``greedy_steps``, but ``greedy_end`` 'cap', not 'loop');
- Gymnasium's ``TimeLimit`` (added by ``gymnasium.make``) would cut training
  episodes short: by default the loop steps ``env.unwrapped``, so only
  ``Config.max_steps`` and ``Config.greedy_cap`` bound episodes, as in the
  compiled engine. With ``unwrap=False`` it steps ``env`` as given, and a
  ``truncated`` step ends a training episode as reaching ``max_steps`` does
  (truncated, or a failure with ``max_steps_is_failure``) and a greedy run as
  the cap;
- no step trace is recorded (``RunRecord.trace`` is None).

It is slower, by the cost of ``env.step`` and of a Python loop: on FrozenLake
8x8 (deterministic, 500 episodes, greedy runs included) 70,000 to 95,000
training steps per second on a quiet machine, about half of the time in
FrozenLake's own ``step``, against about 11 million for the compiled engine
on the same world: some 120 to 160 times slower.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..config import DEFAULT_ROOT_SEED, Config, ConfigError, Settings
from .record import (
    RunRecord,
    check_algorithm,
    generators,
    resolve_tracked,
    tracked_indices,
)
from ..world.external import FailureRule, UnsupportedEnvError, discrete_sizes
from .equations import boltzmann, q_learning_target, q_learning_update, temperature
from .protocol import (
    FAIL,
    GOAL,
    GREEDY_CAP,
    GREEDY_FAIL,
    GREEDY_GOAL,
    GREEDY_LOOP,
    TRUNCATED,
    blame_trace,
    max_next_value,
    refresh_q_fail,
    sample_action,
    total_values,
)

ENV_SEED_CHILD = 3  # the run's sequence spawns 0 training, 1 greedy ties, 2 greedy slips
NO_RECORD = np.empty(0)  # blame_trace writes no trace here (record offset -1)


def env_seed(seed: int, root_seed: int = DEFAULT_ROOT_SEED) -> int:
    """The seed of the environment's first reset in run ``seed``: it depends on (root seed, seed).

    Drawn from child 3 of the run's ``SeedSequence(root_seed, spawn_key=(seed,))``,
    after the three children of :func:`aql.learners.record.generators`.
    """
    generators(seed, root_seed)  # the same checks of seed and root seed
    child = np.random.SeedSequence(int(root_seed), spawn_key=(int(seed), ENV_SEED_CHILD))
    return int(child.generate_state(1, np.uint32)[0])


@dataclass
class Learner:
    """The tables of one run, as run_protocol keeps them, and its scratch arrays.

    ``valid[s, a]``: action a exists in s, as far as the environment's masks have said.
    """

    q_normal: np.ndarray
    p_fail: np.ndarray
    q_fail: np.ndarray
    log_survival: np.ndarray  # ln(1 - pF), to follow tau in eq. (2)
    tau_blamed: np.ndarray
    updates: np.ndarray
    visits: np.ndarray  # times each pair was taken in training
    state_seen: np.ndarray  # states left at least once in training
    valid: np.ndarray
    trace_states: np.ndarray  # ring of the last 2c + 1 pairs
    trace_actions: np.ndarray
    q_total: np.ndarray
    probabilities: np.ndarray

    @classmethod
    def new(cls, n_states: int, n_actions: int, st: Settings) -> "Learner":
        ring = 2 * st.c + 1
        return cls(
            q_normal=np.full((n_states, n_actions), st.q_init),
            p_fail=np.zeros((n_states, n_actions)),
            q_fail=np.zeros((n_states, n_actions)),
            log_survival=np.zeros((n_states, n_actions)),
            tau_blamed=np.ones((n_states, n_actions)),
            updates=np.zeros((n_states, n_actions), dtype=np.int64),
            visits=np.zeros((n_states, n_actions), dtype=np.int64),
            state_seen=np.zeros(n_states, dtype=np.bool_),
            valid=np.ones((n_states, n_actions), dtype=np.bool_),
            trace_states=np.zeros(ring, dtype=np.int64),
            trace_actions=np.zeros(ring, dtype=np.int64),
            q_total=np.empty(n_actions),
            probabilities=np.empty(n_actions),
        )


# --- the environment ---------------------------------------------------------------

def state_of(observation, n_states: int) -> int:
    """The 0-based state of an observation of a Discrete space."""
    try:
        state = int(observation)
    except (TypeError, ValueError):
        raise UnsupportedEnvError(
            f"an observation must be a state number, got {observation!r}") from None
    if not 0 <= state < n_states:
        raise UnsupportedEnvError(f"observation {state} is outside 0..{n_states - 1}")
    return state


def note_action_mask(valid: np.ndarray, state: int, info) -> None:
    """Record ``info["action_mask"]`` (1 = the action exists) as the actions of ``state``."""
    mask = info.get("action_mask") if isinstance(info, dict) else None
    if mask is None:
        return
    mask = np.asarray(mask)
    if mask.shape != valid.shape[1:]:
        raise UnsupportedEnvError(
            f"info['action_mask'] must have one entry per action ({valid.shape[1]}), "
            f"got shape {mask.shape}")
    if not mask.any():
        raise UnsupportedEnvError(f"info['action_mask'] leaves state {state} without an action")
    valid[state] = mask != 0


def reset_env(env, learner: Learner, seed: int | None = None) -> int:
    """``env.reset()``: the start state, its action mask noted."""
    observation, info = env.reset(seed=seed)
    state = state_of(observation, learner.valid.shape[0])
    note_action_mask(learner.valid, state, info)
    return state


def step_env(env, learner: Learner, action: int) -> tuple[int, float, bool, bool]:
    """``env.step(action)``: ``(next state, reward, terminated, truncated)``, its mask noted."""
    observation, reward, terminated, truncated, info = env.step(action)
    state = state_of(observation, learner.valid.shape[0])
    note_action_mask(learner.valid, state, info)
    return state, float(reward), bool(terminated), bool(truncated)


# --- one episode, one greedy run -----------------------------------------------------

def blame(learner: Learner, m: int, tau: float, st: Settings) -> None:
    """Table II's fail branch on the last ``m`` pairs: (4), (5), (2) by the compiled blame_trace."""
    blame_trace(learner.p_fail, learner.q_fail, learner.log_survival, learner.tau_blamed,
                learner.trace_states, learner.trace_actions, m, tau, st, NO_RECORD, -1)


def training_episode(env, learner: Learner, st: Settings, tau: float, rng,
                     is_failure: FailureRule, counts: np.ndarray) -> tuple[int, int, int]:
    """One training episode, as run_protocol's: ``(steps, failures, outcome)``.

    ``counts`` receives the episode's new pairs, new states, fails foreseen
    (pF > 0 already) and fails feared (QN < 0 already), as run_protocol counts them.
    """
    ring = learner.trace_states.shape[0]
    s = reset_env(env, learner)
    m = 0  # pairs since the episode began (or since the last failure)
    position = -1  # where pair m sits in the ring
    steps = 0
    fails = 0
    while True:
        # choose an action, a, at s using the policy given in (3)
        total_values(learner.q_normal, learner.q_fail, s, learner.q_total)
        boltzmann(learner.q_total, learner.valid, s, tau, learner.probabilities)
        a = int(sample_action(learner.probabilities, learner.valid, s, rng.random()))
        # take the action, a, and observe a reward, r, and a next state, s'
        s_next, r, terminated, truncated = step_env(env, learner, a)
        fail = bool(is_failure(s, a, s_next, r, terminated))
        goal = terminated and not fail
        if fail and terminated and not st.fail_ends_episode:
            raise ConfigError(
                "the environment ended the episode on a failure (terminated), but "
                "fail_ends_episode is False: a terminated episode cannot go on; "
                "use fail_ends_episode=True for this environment")
        steps += 1
        m += 1
        if learner.visits[s, a] == 0:
            counts[0] += 1
            if not learner.state_seen[s]:
                learner.state_seen[s] = True
                counts[1] += 1
        learner.visits[s, a] += 1
        if fail:
            counts[2] += learner.p_fail[s, a] > 0.0
            counts[3] += learner.q_normal[s, a] < 0.0
        position = position + 1 if position + 1 < ring else 0
        learner.trace_states[position] = s
        learner.trace_actions[position] = a
        if st.accelerated and fail:
            blame(learner, m, tau, st)  # l by (4), pF from m - l to m by (5), QF by (2)
        if not (st.accelerated and fail) or st.q_normal_on_fail:
            # eq. (1); the bootstrap term is 0 at a terminal next state
            terminal = goal or (fail and st.fail_ends_episode)
            q_next = 0.0 if terminal else max_next_value(
                learner.q_normal, learner.valid, s_next, st.bootstrap_valid_only)
            learner.q_normal[s, a] = q_learning_update(
                learner.q_normal[s, a], q_learning_target(r, q_next, st.gamma), st.alpha)
            learner.updates[s, a] += 1
        s = s_next
        if goal:
            return steps, fails, GOAL
        if fail:
            fails += 1
            if st.fail_ends_episode:
                return steps, fails, FAIL
            if st.fail_resets_trace:  # the agent stays in the episode: a new trace (#23)
                m = 0
                position = -1
        if steps >= st.max_steps or truncated:
            if not st.max_steps_is_failure:
                return steps, fails, TRUNCATED
            if st.accelerated and m > 0:  # METHOD.md #9: too long counts as a failure
                blame(learner, m, tau, st)
            return steps, fails + 1, FAIL


def greedy_action(learner: Learner, s: int, st: Settings, tie_rng) -> int:
    """argmax over the valid actions of QT (or QN), ties as greedy_run breaks them."""
    best = -1
    best_value = -np.inf
    ties = 0
    for a in range(learner.q_total.shape[0]):
        if not learner.valid[s, a]:
            continue
        value = learner.q_normal[s, a] if st.greedy_on_normal else learner.q_total[a]
        if best < 0 or value > best_value:
            best, best_value, ties = a, value, 1
        elif value == best_value and st.greedy_random_ties:
            ties += 1
            if tie_rng.random() * ties < 1.0:
                best = a
    return best


def greedy_run(env, learner: Learner, st: Settings, tie_rng, is_failure: FailureRule,
               detect_loops: bool) -> tuple[int, int, float, float, list[int]]:
    """A greedy run from a reset, as protocol.greedy_run: ``(end, steps, sum QN, sum QT, path)``."""
    s = reset_env(env, learner)
    path = [s]
    steps = 0
    sum_normal = 0.0
    sum_total = 0.0
    seen: set[int] = set()
    while steps < st.greedy_cap:
        if detect_loops:
            if s in seen:
                return GREEDY_LOOP, steps, sum_normal, sum_total, path
            seen.add(s)
        total_values(learner.q_normal, learner.q_fail, s, learner.q_total)
        best = greedy_action(learner, s, st, tie_rng)
        sum_normal += learner.q_normal[s, best]
        sum_total += learner.q_total[best]
        s_next, r, terminated, truncated = step_env(env, learner, best)
        fail = bool(is_failure(s, best, s_next, r, terminated))
        s = s_next
        steps += 1
        path.append(s)
        if terminated and not fail:
            return GREEDY_GOAL, steps, sum_normal, sum_total, path
        if fail:
            if not st.greedy_restart:
                return GREEDY_FAIL, steps, sum_normal, sum_total, path
            s = reset_env(env, learner)
        elif truncated:  # the environment's own step limit (unwrap=False)
            return GREEDY_CAP, steps, sum_normal, sum_total, path
    return GREEDY_CAP, steps, sum_normal, sum_total, path


# --- a run -----------------------------------------------------------------------------

def run_env(algorithm: str, env, seed: int, config: Config | None = None, *,
            is_failure: FailureRule, root_seed: int = DEFAULT_ROOT_SEED,
            tracked_pairs=None, deterministic: bool = False, unwrap: bool = True) -> RunRecord:
    """One run of the paper's protocol (``algorithm`` 'ql' or 'aql') on a Gymnasium env.

    ``env`` needs Discrete observation and action spaces numbered from 0.
    ``is_failure(state, action, next_state, reward, terminated) -> bool`` says
    which transitions are failures (e.g. :func:`aql.world.external.frozen_lake_failure`,
    :meth:`aql.world.gym_env.FailGridEnv.is_failure`); a terminated transition
    that is no failure reaches a goal. ``deterministic=True`` declares the
    environment deterministic, so a greedy run that revisits a state is a loop
    and stops; ``unwrap`` steps ``env.unwrapped`` rather than ``env`` (see the
    module docstring for both, and for where this differs from the compiled
    engine). ``tracked_pairs`` as in :func:`aql.api.run`.
    Returns a RunRecord without a trace.
    """
    check_algorithm(algorithm)
    config = config if config is not None else Config()
    if not isinstance(config, Config):
        raise ConfigError(f"config must be an aql Config, got {type(config).__name__}")
    if config.slip != 0.0:
        raise ConfigError("slip applies to aql's grid maps; an environment slips by its own "
                          "rules (leave slip at 0)")
    if not callable(is_failure):
        raise ConfigError("is_failure must be a function "
                          "(state, action, next_state, reward, terminated) -> bool")
    if config.fail_returns_to_start and not config.fail_ends_episode:
        raise ConfigError("fail_returns_to_start moves the agent back to S inside an episode, "
                          "which an environment cannot be told to do; leave it False (the "
                          "environment decides where a failure leaves the agent)")
    n_states, n_actions = discrete_sizes(env)
    tracked_pairs = resolve_tracked(tracked_pairs, n_states)
    tracked_states, tracked_actions = tracked_indices(tracked_pairs, n_states,
                                                      "the given environment")
    rng, tie_rng, _ = generators(seed, root_seed)  # greedy slips are the environment's own
    target = env.unwrapped if unwrap else env
    st = config.settings(accelerated=algorithm == "aql")
    learner = Learner.new(n_states, n_actions, st)
    detect_loops = bool(deterministic) and not st.greedy_random_ties

    n_episodes = st.episodes
    train_steps = np.zeros(n_episodes, dtype=np.int64)
    train_fails = np.zeros(n_episodes, dtype=np.int64)
    outcome = np.zeros(n_episodes, dtype=np.int8)
    taus = np.zeros(n_episodes)
    greedy_steps = np.zeros(n_episodes, dtype=np.int64)
    greedy_end = np.zeros(n_episodes, dtype=np.int8)
    greedy_sum_normal = np.zeros(n_episodes)
    greedy_sum_total = np.zeros(n_episodes)
    greedy_success = np.zeros(n_episodes)
    greedy_mean_steps = np.zeros(n_episodes)
    tracked_q = np.zeros((n_episodes, len(tracked_pairs)))
    tracked_updates = np.zeros((n_episodes, len(tracked_pairs)), dtype=np.int64)
    counts = np.zeros((n_episodes, 4), dtype=np.int64)  # new pairs, new states, foreseen, feared
    path: list[int] = []

    reset_env(target, learner, seed=env_seed(seed, root_seed))
    tau = temperature(st.first_k, st.tau_max, st.tau_min)
    for episode in range(1, n_episodes + 1):
        tau_before = tau
        tau = temperature(episode - 1 + st.first_k, st.tau_max, st.tau_min)  # eq. (6)
        if st.p_fail_decay < 1.0 and episode > 1:
            learner.p_fail *= st.p_fail_decay  # METHOD.md #7
            refresh_q_fail(learner.q_fail, learner.log_survival, learner.p_fail,
                           learner.tau_blamed, tau, st.q_fail_frozen)
        elif tau != tau_before and not st.q_fail_frozen:
            np.multiply(learner.log_survival, tau, learner.q_fail)  # eq. (2) at the new tau
        steps, fails, ended = training_episode(target, learner, st, tau, rng, is_failure,
                                               counts[episode - 1])
        train_steps[episode - 1] = steps
        train_fails[episode - 1] = fails
        outcome[episode - 1] = ended
        taus[episode - 1] = tau

        # the greedy evaluation: rollout 0 is the paper's greedy run, recorded in full
        g_end, g_steps, g_normal, g_total, path = greedy_run(
            target, learner, st, tie_rng, is_failure, detect_loops)
        successes = 1 if g_end == GREEDY_GOAL else 0
        success_steps = g_steps if g_end == GREEDY_GOAL else 0
        for _ in range(1, st.greedy_rollouts):
            r_end, r_steps, _, _, _ = greedy_run(
                target, learner, st, tie_rng, is_failure, detect_loops)
            if r_end == GREEDY_GOAL:
                successes += 1
                success_steps += r_steps
        greedy_end[episode - 1] = g_end
        greedy_success[episode - 1] = successes / st.greedy_rollouts
        greedy_mean_steps[episode - 1] = success_steps / successes if successes else np.nan
        if g_end == GREEDY_GOAL:
            greedy_steps[episode - 1] = g_steps
            greedy_sum_normal[episode - 1] = g_normal
            greedy_sum_total[episode - 1] = g_total
        else:  # METHOD.md #11: recorded as the cap
            greedy_steps[episode - 1] = st.greedy_cap
            greedy_sum_normal[episode - 1] = np.nan
            greedy_sum_total[episode - 1] = np.nan
        tracked_q[episode - 1] = learner.q_normal[tracked_states, tracked_actions]
        tracked_updates[episode - 1] = learner.updates[tracked_states, tracked_actions]

    return RunRecord(
        algorithm, int(seed), int(root_seed), config, tracked_pairs, train_steps, train_fails,
        outcome, taus, greedy_steps, greedy_end, greedy_sum_normal, greedy_sum_total,
        greedy_success, greedy_mean_steps, tracked_q, tracked_updates,
        counts[:, 0].copy(), counts[:, 1].copy(), counts[:, 2].copy(), counts[:, 3].copy(),
        learner.q_normal, learner.p_fail, learner.q_fail, learner.updates, learner.visits,
        np.array(path, dtype=np.int64), None, False,
    )
