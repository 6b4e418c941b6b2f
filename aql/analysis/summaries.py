"""Per-run tables of a sweep (:mod:`aql.runs.records`) condensed per group: the paper's numbers
as distributions over seeds, and which algorithm is faster.

A run that never converges has no convergence episode. Medians over the
converged runs alone would favour an algorithm that rarely converges, so the
comparisons here use :func:`convergence_or_never`: a never-converging run
counts as episode ``episodes + 1`` (later than any), and a median above
``episodes`` reads "never".
"""

from __future__ import annotations

import numpy as np
import pandas as pd

LABELS = {
    "runs": "runs (seeds)",
    "converged": "runs that converge (METHOD.md #12 'stable')",
    "convergence_median": "median convergence episode, a run that never converges counting as later than any",
    "convergence_q1": "its first quartile",
    "convergence_q3": "its third quartile",
    "converged_median": "median convergence episode over the runs that converge",
    "reach_goal": "runs whose last greedy run reaches a goal",
    "final_median": "median final greedy length over those runs",
    "at_optimum": "runs whose final greedy path is the map's shortest",
    "goal_episodes_median": "median number of training episodes reaching a goal",
    "first_goal_median": "median first training episode reaching a goal (later than any if none)",
}


def convergence_or_never(runs: pd.DataFrame, column: str = "convergence_stable") -> np.ndarray:
    """Each run's convergence episode, ``episodes + 1`` for a run that never converges."""
    return runs[column].fillna(runs["episodes"] + 1).to_numpy(dtype=float)


def median_or_never(values: np.ndarray, episodes: int) -> float:
    """The median; NaN ("never") when it lies beyond the last episode."""
    if len(values) == 0:
        return float("nan")
    median = float(np.median(values))
    return float("nan") if median > episodes else median


def summarize(runs: pd.DataFrame, by) -> pd.DataFrame:
    """One row per group of ``by`` (e.g. ["map", "reading", "algorithm"]): :data:`LABELS`."""
    rows = []
    for key, group in runs.groupby(list(by), sort=False, dropna=False):
        key = key if isinstance(key, tuple) else (key,)
        episodes = int(group["episodes"].iloc[0])
        conv = convergence_or_never(group)
        converged = group["convergence_stable"].dropna()
        reached = group[group["final_greedy_end"] == "goal"]
        first_goal = group["first_goal_episode"].fillna(episodes + 1)
        q = lambda x, p: float(np.percentile(x, p)) if len(x) else float("nan")  # noqa: E731
        rows.append({
            **dict(zip(by, key)),
            "runs": len(group),
            "converged": len(converged),
            "convergence_median": median_or_never(conv, episodes),
            "convergence_q1": q(conv, 25) if q(conv, 25) <= episodes else float("nan"),
            "convergence_q3": q(conv, 75) if q(conv, 75) <= episodes else float("nan"),
            "converged_median": q(converged, 50),
            "reach_goal": len(reached),
            "final_median": q(reached["final_greedy_steps"], 50),
            "at_optimum": int((reached["final_greedy_steps"] == group["optimum"].iloc[0]).sum()),
            "goal_episodes_median": q(group["goal_episodes"], 50),
            "first_goal_median": median_or_never(first_goal.to_numpy(dtype=float), episodes),
        })
    return pd.DataFrame(rows)


def faster(summary: pd.DataFrame, by) -> pd.DataFrame:
    """Per group of ``by`` (without "algorithm"): both algorithms' median convergence (never =
    later than any) and which is faster: 'aql', 'ql', 'tie' or 'neither' (neither converges)."""
    rows = []
    for key, group in summary.groupby(list(by), sort=False):
        key = key if isinstance(key, tuple) else (key,)
        values = dict(zip(group["algorithm"], group["convergence_median"]))
        ql, aql = values.get("ql", np.nan), values.get("aql", np.nan)
        if np.isnan(ql) and np.isnan(aql):
            winner = "neither"
        elif np.isnan(ql) or (not np.isnan(aql) and aql < ql):
            winner = "aql"
        elif np.isnan(aql) or ql < aql:
            winner = "ql"
        else:
            winner = "tie"
        rows.append({**dict(zip(by, key)), "ql_median": ql, "aql_median": aql, "faster": winner})
    return pd.DataFrame(rows)
