"""Q-learning (Table I) and accelerated Q-learning (Table II): one loop, compiled once.

:func:`run_protocol` is the paper's experiment for one seed: ``episodes``
training episodes, each followed by a greedy run from S. The same loop is
both algorithms: with ``accelerated`` off, no pair is ever blamed, every
``pF`` stays 0, so ``QT = QN`` and the loop is Table I. With it on, a move
into a fail state takes the fail branch of Table II instead of eq. (1).

Everything random comes from the three generators passed in, so a seed
decides a run entirely (:func:`aql.learners.record.generators`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .. import jit  # noqa: F401  (first: numba's cache folder, keyed by the compiled source)

from ..config import REBLAME_MAX, REBLAME_NOISY_OR
from ..world.grid import EAST, NORTH, SOUTH, WEST
from ..world.transitions import INTO_FAIL, INTO_GOAL, step
from .equations import (
    boltzmann,
    failure_probability,
    q_fail,
    q_learning_target,
    q_learning_update,
    temperature,
    trace_length,
)

GOAL, FAIL, TRUNCATED = 0, 1, 2
OUTCOMES = ("goal", "fail", "truncated")  # how a training episode ended
GREEDY_GOAL, GREEDY_FAIL, GREEDY_LOOP, GREEDY_CAP = 0, 1, 2, 3
GREEDY_ENDS = ("goal", "fail", "loop", "cap")  # how a greedy run ended
GRID_ACTIONS = (EAST, WEST, SOUTH, NORTH)  # the actions of every grid map (0, 1, 2, 3)


@njit(cache=True, inline="always", error_model="numpy")
def total_values(q_normal, q_fail_table, s, out):
    """``QT(s, .) = QN(s, .) + QF(s, .)``, the values eq. (3) weighs."""
    for a in range(out.shape[0]):
        out[a] = q_normal[s, a] + q_fail_table[s, a]
    return out


@njit(cache=True, error_model="numpy")
def refresh_q_fail(q_fail_table, log_survival, p_fail, tau_blamed, tau, frozen):
    """Eq. (2) for every blamed pair after pF faded: ``QF = tau * ln(1 - pF)``.

    With the current tau (METHOD.md #5) or, ``frozen``, the tau at the pair's
    last blame. Also refreshes ``log_survival = ln(1 - pF)``.
    """
    n_states, n_actions = p_fail.shape
    for s in range(n_states):
        for a in range(n_actions):
            if p_fail[s, a] > 0.0:
                log_survival[s, a] = math.log1p(-p_fail[s, a])
                q_fail_table[s, a] = q_fail(p_fail[s, a], tau_blamed[s, a] if frozen else tau)


@njit(cache=True, inline="always", error_model="numpy")
def sample_action(probabilities, valid, s, u):
    """The valid action of ``s`` whose cumulative probability first exceeds the uniform ``u``."""
    cumulative = 0.0
    last_valid = -1
    for a in range(probabilities.shape[0]):
        if valid[s, a]:
            cumulative += probabilities[a]
            last_valid = a
            if u < cumulative:
                return a
    return last_valid  # u within rounding of 1


@njit(cache=True, inline="always", error_model="numpy")
def max_next_value(q_normal, valid, s_next, valid_only):
    """``max_a' QN(s', a')`` of eq. (1), over the actions valid in s' (METHOD.md #16)."""
    best = -np.inf
    for a in range(q_normal.shape[1]):
        if (valid[s_next, a] or not valid_only) and q_normal[s_next, a] > best:
            best = q_normal[s_next, a]
    return best


@njit(cache=True, error_model="numpy")
def blame_trace(p_fail, q_fail_table, log_survival, tau_blamed, trace_states, trace_actions,
                m, tau, st, recorded_p_fail, record_offset):
    """Table II, fail branch: length l by (4), pF from m - l to m by (5), QF by (2).

    ``trace_states`` / ``trace_actions`` are a ring of the last 2c + 1 pairs,
    pair i (1-based) at ``(i - 1) % ring``. When the episode is being recorded, the pF given to
    pair i is written to ``recorded_p_fail[record_offset + i - 1]``.
    """
    l = trace_length(m, st.c)
    first = m - l
    if st.blame_l_pairs and l > 0:
        first += 1  # METHOD.md #8: l pairs, m-l+1 .. m
    ring = trace_states.shape[0]
    for i in range(first, m + 1):
        p_new = failure_probability(i, m, l, st.p_min, st.p_max)
        s = trace_states[(i - 1) % ring]
        a = trace_actions[(i - 1) % ring]
        p_old = p_fail[s, a]
        if st.reblame == REBLAME_MAX:
            p_new = max(p_old, p_new)
        elif st.reblame == REBLAME_NOISY_OR:
            p_new = min(1.0 - (1.0 - p_old) * (1.0 - p_new), st.p_max)
        p_fail[s, a] = p_new
        q_fail_table[s, a] = q_fail(p_new, tau)
        log_survival[s, a] = math.log1p(-p_new)
        tau_blamed[s, a] = tau
        if record_offset >= 0:
            recorded_p_fail[record_offset + i - 1] = p_new


@njit(cache=True, error_model="numpy")
def greedy_run(world, q_normal, q_fail_table, st, tie_rng, move_rng, stamp, stamp_id, q_total,
               path):
    """One greedy run from S (Section IV-B): the randomness of (3) removed.

    Follows argmax of QT = QN + QF at the current tau (or of QN, METHOD.md #10).
    Returns ``(end, actions, sum of QN, sum of QT)``, ``end`` one of
    GREEDY_ENDS; the protocol records a run that does not end at a goal as
    ``greedy_cap`` (METHOD.md #11). ``path[0..actions]`` holds the states
    visited. Random ties draw from ``tie_rng``, slips from ``move_rng``. In a
    deterministic world with lowest-number ties the run is deterministic, so
    revisiting a state means it loops: it stops there (and a restart from S
    after a fail state, ``greedy_on_fail='restart'``, would only retrace the
    same path, so it is a loop at once). In a stochastic world a revisit is
    no loop: the run goes on to a goal, a fail state or the cap.
    """
    s = world.start
    steps = 0
    sum_normal = 0.0
    sum_total = 0.0
    detect_loops = not st.greedy_random_ties and not world.stochastic
    path[0] = s
    while steps < st.greedy_cap:
        if detect_loops:
            if stamp[s] == stamp_id:
                return GREEDY_LOOP, steps, sum_normal, sum_total
            stamp[s] = stamp_id
        total_values(q_normal, q_fail_table, s, q_total)
        best = -1
        best_value = -np.inf
        ties = 0
        for a in range(q_total.shape[0]):
            if not world.valid[s, a]:
                continue
            value = q_normal[s, a] if st.greedy_on_normal else q_total[a]
            if best < 0 or value > best_value:
                best, best_value, ties = a, value, 1
            elif value == best_value and st.greedy_random_ties:
                ties += 1
                if tie_rng.random() * ties < 1.0:
                    best = a
        sum_normal += q_normal[s, best]
        sum_total += q_total[best]
        k = step(world.n_outcomes, world.cum_prob, s, best, move_rng) if world.stochastic else 0
        kind = world.kind[s, best, k]
        s = world.next_state[s, best, k]
        steps += 1
        path[steps] = s
        if kind == INTO_GOAL:
            return GREEDY_GOAL, steps, sum_normal, sum_total
        if kind == INTO_FAIL:
            if not st.greedy_restart:
                return GREEDY_FAIL, steps, sum_normal, sum_total
            s = world.start
    return GREEDY_CAP, steps, sum_normal, sum_total


def greedy_path(world, q_normal, q_fail_table, settings, seed=0):
    """The greedy run of :func:`greedy_run` on given tables: ``(states, end)``.

    ``states`` are the 0-based states visited, S first; ``end`` is one of
    GREEDY_ENDS ('goal', 'fail', 'loop', 'cap'). ``seed`` feeds random ties and slips.
    """
    n_states, n_actions = q_normal.shape
    stamp = np.full(n_states, -1, dtype=np.int64)
    path = np.empty(settings.greedy_cap + 1, dtype=np.int64)
    tie_rng = np.random.default_rng(seed)
    move_rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(1)[0])
    end, steps, _, _ = greedy_run(
        world, np.ascontiguousarray(q_normal, dtype=np.float64),
        np.ascontiguousarray(q_fail_table, dtype=np.float64), settings,
        tie_rng, move_rng, stamp, 0, np.empty(n_actions), path)
    return path[: steps + 1].copy(), GREEDY_ENDS[end]


@njit(cache=True, error_model="numpy", nogil=True)
def run_protocol(world, st, rng, tie_rng, move_rng, tracked_states, tracked_actions,
                 trace_first, trace_last, trace_capacity, stop):
    """The paper's protocol for one seed: :func:`protocol_loop` over the world's actions.

    In a world with the four actions of a grid, they are passed as the tuple
    GRID_ACTIONS, whose length numba knows when it compiles: every loop over
    the actions of a state (eqs. (1) and (3)) is then unrolled, which made
    Q-learning's runs about 20% faster and the accelerated algorithm's about 5%
    (benchmarks/speed.py measures the loop against a plain C one). Any other
    number of actions runs the same loop with ``range(n_actions)``; the price
    is a second compilation of the loop when numba's cache is cold.

    ``stop`` is a one-element array the loop reads between episodes (and every 2**20 training
    steps): once it is not 0 the loop returns at once with what it has, which the caller
    discards (:func:`aql.learners.stopping.call_stoppable`: Ctrl-C or SIGTERM during a run).
    The loop runs without the GIL, so that the main thread can take a signal meanwhile.
    """
    if world.valid.shape[1] == len(GRID_ACTIONS):
        return protocol_loop(world, st, rng, tie_rng, move_rng, tracked_states, tracked_actions,
                             trace_first, trace_last, trace_capacity, GRID_ACTIONS, stop)
    return protocol_loop(world, st, rng, tie_rng, move_rng, tracked_states, tracked_actions,
                         trace_first, trace_last, trace_capacity, range(world.valid.shape[1]), stop)


@njit(cache=True, error_model="numpy", nogil=True)
def protocol_loop(world, st, rng, tie_rng, move_rng, tracked_states, tracked_actions,
                  trace_first, trace_last, trace_capacity, actions, stop):
    """The paper's protocol for one seed: Table I (or Table II with ``st.accelerated``).

    Per episode it records the training steps, failures and outcome, tau, the
    pairs and states taken for the first time, the fail moves already blamed
    (pF > 0) or already valued below 0 (QN < 0) before they were taken, the
    greedy evaluation (``st.greedy_rollouts`` greedy runs: the first one's
    length, end and sums of QN and QT, and the share of runs reaching a goal
    and their mean length), and QN and the number of eq. (1) updates of the
    tracked pairs. At the end: the QN, pF, QF, update-count and visit-count tables and the
    last episode's first greedy run's path (to wherever it ended); for
    episodes ``trace_first..trace_last``, every step (state, action, next
    state) with the pF the pair was given (NaN if never blamed).
    Training draws from ``rng``; greedy runs draw ties from ``tie_rng`` and
    slips from ``move_rng``. ``actions`` are the world's actions (see
    :func:`run_protocol`); every table is allocated with ``len(actions)``
    columns, so that numba knows the loops' length where it can.
    """
    n_states, n_actions = world.valid.shape[0], len(actions)
    q_normal = np.full((n_states, n_actions), st.q_init)
    p_fail = np.zeros((n_states, n_actions))
    q_fail_table = np.zeros((n_states, n_actions))
    log_survival = np.zeros((n_states, n_actions))  # ln(1 - pF), to follow tau in eq. (2)
    tau_blamed = np.ones((n_states, n_actions))
    updates = np.zeros((n_states, n_actions), dtype=np.int64)
    visits = np.zeros((n_states, n_actions), dtype=np.int64)  # times each pair was taken
    ring = 2 * st.c + 1
    trace_states = np.zeros(ring, dtype=np.int64)
    trace_actions = np.zeros(ring, dtype=np.int64)
    q_total = np.empty(n_actions)
    probabilities = np.empty(n_actions)
    stamp = np.full(n_states, -1, dtype=np.int64)
    path = np.empty(st.greedy_cap + 1, dtype=np.int64)
    spare_path = np.empty(st.greedy_cap + 1 if st.greedy_rollouts > 1 else 1, dtype=np.int64)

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
    tracked_q = np.zeros((n_episodes, tracked_states.shape[0]))
    tracked_updates = np.zeros((n_episodes, tracked_states.shape[0]), dtype=np.int64)
    new_pairs = np.zeros(n_episodes, dtype=np.int64)  # pairs taken for the first time
    new_states = np.zeros(n_episodes, dtype=np.int64)  # states left for the first time
    fails_foreseen = np.zeros(n_episodes, dtype=np.int64)  # fail moves already blamed (pF > 0)
    fails_feared = np.zeros(n_episodes, dtype=np.int64)  # fail moves with QN already below 0
    state_seen = np.zeros(n_states, dtype=np.bool_)

    rec_episode = np.zeros(trace_capacity, dtype=np.int64)
    rec_step = np.zeros(trace_capacity, dtype=np.int64)
    rec_state = np.zeros(trace_capacity, dtype=np.int64)
    rec_action = np.zeros(trace_capacity, dtype=np.int64)
    rec_next = np.zeros(trace_capacity, dtype=np.int64)
    rec_p_fail = np.full(trace_capacity, np.nan)
    n_recorded = 0
    trace_overflow = False
    tau = temperature(st.first_k, st.tau_max, st.tau_min)
    g_steps = 0

    for episode in range(1, n_episodes + 1):
        if stop[0] != 0:  # Ctrl-C or SIGTERM: the caller discards this run
            break
        tau_before = tau
        tau = temperature(episode - 1 + st.first_k, st.tau_max, st.tau_min)  # eq. (6)
        if st.p_fail_decay < 1.0 and episode > 1:
            p_fail *= st.p_fail_decay  # METHOD.md #7
            refresh_q_fail(q_fail_table, log_survival, p_fail, tau_blamed, tau, st.q_fail_frozen)
        elif tau != tau_before and not st.q_fail_frozen:
            np.multiply(log_survival.reshape(log_survival.size), tau,  # flat: LLVM vectorises it
                        q_fail_table.reshape(q_fail_table.size))  # eq. (2) at the new tau, exactly
        recording = trace_first <= episode <= trace_last
        s = world.start  # choose a starting state, s
        m = 0  # pairs since the episode began (or since the last failure)
        position = -1  # where pair m sits in the ring of the last 2c + 1 pairs
        record_offset = n_recorded if recording else -1
        steps = 0
        fails = 0
        ended = TRUNCATED
        while True:  # repeat (for each step)
            # choose an action, a, at s using the policy given in (3)
            total_values(q_normal, q_fail_table, s, q_total)
            boltzmann(q_total, world.valid, s, tau, probabilities)
            a = sample_action(probabilities, world.valid, s, rng.random())
            # take the action, a, and observe a reward, r, and a next state, s'
            k = step(world.n_outcomes, world.cum_prob, s, a, rng) if world.stochastic else 0
            s_next = world.next_state[s, a, k]
            r = world.reward[s, a, k]
            fail = world.kind[s, a, k] == INTO_FAIL
            goal = world.kind[s, a, k] == INTO_GOAL
            if fail and st.fail_returns_to_start and not st.fail_ends_episode:
                s_next = world.start  # METHOD.md #24: back to S, the episode going on
            steps += 1
            m += 1
            if visits[s, a] == 0:
                new_pairs[episode - 1] += 1
                if not state_seen[s]:
                    state_seen[s] = True
                    new_states[episode - 1] += 1
            visits[s, a] += 1
            if fail:  # was this failure foreseen: by QF (Table II) or by QN (what eq. (1) learned)?
                if p_fail[s, a] > 0.0:
                    fails_foreseen[episode - 1] += 1
                if q_normal[s, a] < 0.0:
                    fails_feared[episode - 1] += 1
            position = position + 1 if position + 1 < ring else 0  # (m - 1) % ring
            trace_states[position] = s
            trace_actions[position] = a
            if recording:
                if n_recorded < trace_capacity:
                    rec_episode[n_recorded] = episode
                    rec_step[n_recorded] = steps
                    rec_state[n_recorded] = s
                    rec_action[n_recorded] = a
                    rec_next[n_recorded] = s_next
                    n_recorded += 1
                else:
                    trace_overflow = True
                    record_offset = -1
            if st.accelerated and fail:
                # l by (4), pF from m - l to m by (5), QF by (2)
                blame_trace(p_fail, q_fail_table, log_survival, tau_blamed, trace_states,
                            trace_actions, m, tau, st, rec_p_fail, record_offset)
            if not (st.accelerated and fail) or st.q_normal_on_fail:
                # eq. (1); the bootstrap term is 0 at a terminal next state
                terminal = goal or (fail and st.fail_ends_episode)
                q_next = 0.0 if terminal else max_next_value(
                    q_normal, world.valid, s_next, st.bootstrap_valid_only)
                q_normal[s, a] = q_learning_update(
                    q_normal[s, a], q_learning_target(r, q_next, st.gamma), st.alpha)
                updates[s, a] += 1
            s = s_next  # s <- s'
            if goal:  # until s is a goal state
                ended = GOAL
                break
            if fail:
                fails += 1
                if st.fail_ends_episode:
                    ended = FAIL
                    break
                if st.fail_resets_trace:  # the agent stays in the episode: a new trace (#23)
                    m = 0
                    position = -1
                    record_offset = n_recorded if (recording and not trace_overflow) else -1
            if (steps & 0xFFFFF) == 0 and stop[0] != 0:  # a very long episode: stop inside it too
                break
            if steps >= st.max_steps:
                if st.max_steps_is_failure:  # METHOD.md #9: too long counts as a failure
                    ended = FAIL
                    fails += 1
                    if st.accelerated and m > 0:
                        blame_trace(p_fail, q_fail_table, log_survival, tau_blamed,
                                    trace_states, trace_actions, m, tau, st, rec_p_fail,
                                    record_offset)
                break

        train_steps[episode - 1] = steps
        train_fails[episode - 1] = fails
        outcome[episode - 1] = ended
        taus[episode - 1] = tau
        # the greedy evaluation: rollout 0 is the paper's greedy run, recorded in full
        first_id = (episode - 1) * st.greedy_rollouts + 1
        g_end, g_steps, g_normal, g_total = greedy_run(
            world, q_normal, q_fail_table, st, tie_rng, move_rng, stamp, first_id, q_total, path)
        successes = 1 if g_end == GREEDY_GOAL else 0
        success_steps = g_steps if g_end == GREEDY_GOAL else 0
        for rollout in range(1, st.greedy_rollouts):
            r_end, r_steps, _, _ = greedy_run(world, q_normal, q_fail_table, st, tie_rng,
                                              move_rng, stamp, first_id + rollout, q_total,
                                              spare_path)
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
        for j in range(tracked_states.shape[0]):
            tracked_q[episode - 1, j] = q_normal[tracked_states[j], tracked_actions[j]]
            tracked_updates[episode - 1, j] = updates[tracked_states[j], tracked_actions[j]]

    final_path_length = g_steps
    return (
        train_steps, train_fails, outcome, taus, greedy_steps, greedy_end, greedy_sum_normal,
        greedy_sum_total, greedy_success, greedy_mean_steps, tracked_q, tracked_updates,
        new_pairs, new_states, fails_foreseen, fails_feared,
        q_normal, p_fail, q_fail_table, updates, visits, path[: final_path_length + 1].copy(),
        rec_episode[:n_recorded].copy(), rec_step[:n_recorded].copy(),
        rec_state[:n_recorded].copy(), rec_action[:n_recorded].copy(),
        rec_next[:n_recorded].copy(), rec_p_fail[:n_recorded].copy(), trace_overflow,
    )
