"""When a run "reached the goal" (METHOD.md #12, #21): the rules every run's row is computed with.

The paper's numbers over seeds, and their comparison with its single run, are
:mod:`aql.analysis.convergence`'s.
"""

from __future__ import annotations

import numpy as np

from ..config import CONVERGENCE_RULES, ConfigError


def convergence_episode(greedy_steps: np.ndarray, cap: int = 1000, rule: str = "stable") -> float:
    """The episode (1-based) at which a run "reached the goal" (METHOD.md #12); NaN if never.

    ``stable``: the first episode from which the greedy length equals its
    final value through the last episode (NaN if the final run fails).
    ``first_goal``: the first episode whose greedy run reaches a goal.
    """
    steps = np.asarray(greedy_steps)
    if rule == "first_goal":
        hits = np.flatnonzero(steps < cap)
        return float(hits[0] + 1) if hits.size else float("nan")
    if rule != "stable":
        raise ConfigError(f"convergence rule must be one of {', '.join(CONVERGENCE_RULES)}, got {rule!r}")
    final = steps[-1]
    if final >= cap:
        return float("nan")
    differs = np.flatnonzero(steps != final)
    return float(differs[-1] + 2) if differs.size else 1.0


def success_convergence_episode(success: np.ndarray, threshold: float = 0.9) -> float:
    """In a stochastic world (METHOD.md #21): the first episode (1-based) from which the share of
    greedy runs reaching a goal stays at or above ``threshold`` through the last episode; NaN if
    the last episode's share is below it."""
    below = np.flatnonzero(np.asarray(success) < threshold)
    if below.size and below[-1] == len(success) - 1:
        return float("nan")
    return float(below[-1] + 2) if below.size else 1.0


def first_episode_where(mask: np.ndarray) -> float:
    """The first episode (1-based) at which ``mask`` holds; NaN if it never does."""
    hits = np.flatnonzero(mask)
    return float(hits[0] + 1) if hits.size else float("nan")


def last_episode_where(mask: np.ndarray) -> float:
    """The last episode (1-based) at which ``mask`` holds; NaN if it never does."""
    hits = np.flatnonzero(mask)
    return float(hits[-1] + 1) if hits.size else float("nan")
