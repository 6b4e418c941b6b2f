"""The same protocol as a plain-Python loop of the usual tutorial kind: numpy per step.

This is the speed baseline of benchmarks/speed.py, not part of the package:
the map, the equations and the protocol are the paper's, written the way a
tutorial writes tabular Q-learning (a numpy softmax and ``rng.choice`` per
step, Python lists for the trace). It draws its random numbers differently
from aql, so its runs are not the same runs; their statistics are.
"""

from __future__ import annotations

import numpy as np

from aql.config import Config
from aql.world.transitions import World


def run_tutorial(world: World, accelerated: bool, seed: int, config: Config = Config()):
    """Returns (training steps, greedy lengths) of one run of the protocol."""
    rng = np.random.default_rng(seed)
    n_states, n_actions = world.valid.shape
    next_state = world.intended()  # the paper's world is deterministic
    q_normal = np.zeros((n_states, n_actions))
    p_fail = np.zeros((n_states, n_actions))
    terminal = world.is_goal | world.is_fail
    total_steps = 0
    greedy_lengths = []
    for episode in range(1, config.episodes + 1):
        tau = max(config.tau_max - episode, config.tau_min)
        s = world.start
        trace = []
        while True:
            actions = np.flatnonzero(world.valid[s])
            q_total = q_normal[s, actions] + tau * np.log1p(-p_fail[s, actions])
            weights = np.exp((q_total - q_total.max()) / tau)
            a = rng.choice(actions, p=weights / weights.sum())
            s_next = next_state[s, a]
            r = world.reward[s, a, 0]
            trace.append((s, a))
            total_steps += 1
            if accelerated and world.is_fail[s_next]:
                m = len(trace)
                c = config.c
                l = 2 * c if m > 2 * c else (c + 1 if m > c + 1 else min(c - 1, m - 1))
                for i in range(m - l, m + 1):
                    p = config.p_max if l == 0 else config.p_min * np.exp(
                        np.log(config.p_max / config.p_min) * (i - (m - l)) / l)
                    p_fail[trace[i - 1]] = p
            else:
                target = r if terminal[s_next] else r + config.gamma * q_normal[
                    s_next, world.valid[s_next]].max()
                q_normal[s, a] += config.alpha * (target - q_normal[s, a])
            s = s_next
            if terminal[s] or total_steps >= 10**9:
                break
        # greedy run
        s, length, seen = world.start, 0, set()
        while length < config.greedy_cap and s not in seen:
            seen.add(s)
            actions = np.flatnonzero(world.valid[s])
            q_total = q_normal[s, actions] + tau * np.log1p(-p_fail[s, actions])
            s = next_state[s, actions[np.argmax(q_total)]]
            length += 1
            if world.is_goal[s] or world.is_fail[s]:
                break
        greedy_lengths.append(length if world.is_goal[s] else config.greedy_cap)
    return total_steps, greedy_lengths
