"""From per-episode records to the paper's numbers: convergence episode, final length, reward.

The paper's claims (Section IV-B) for its single run:
Q-learning "reached the goal state after 287th episode with 35 actions",
the accelerated algorithm "with 33 actions after 81st episode"; "total
received reward" 975.7 and 971.3.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .. import paper
from ..learners.convergence import convergence_episode

if TYPE_CHECKING:  # the rules need numpy alone; pandas loads for the tables
    import pandas as pd

PAPER = paper.RESULTS  # each algorithm's one run in the paper (aql.paper)


def converged_path_q_sum(n_actions: int, gamma: float = 0.9, goal_reward: float = 100.0) -> float:
    """Sum of converged Q along an optimal n-action path: ``sum_j r * gamma^j = r (1 - gamma^n) / (1 - gamma)``.

    METHOD.md #13's hypothesis for the paper's "total received reward":
    975.0 at n = 35, 969.1 at n = 33 with the paper's values.
    """
    return goal_reward * (1.0 - gamma**n_actions) / (1.0 - gamma)


def settle_episode(values: np.ndarray, expected: float, tolerance: float = 0.01) -> np.ndarray:
    """Per run (row of ``values[run, episode]``): the first episode (1-based) from which the
    value stays within ``tolerance * |expected|`` of ``expected`` to the end; NaN if it ends outside.

    The rule ``stable`` of :func:`aql.learners.convergence.convergence_episode`, for a Q value against its converged value.
    """
    values = np.atleast_2d(np.asarray(values, dtype=float))
    close = np.abs(values - expected) <= tolerance * abs(expected)
    n_episodes = values.shape[1]
    last_far = np.where(close.all(axis=1), -1, n_episodes - 1 - np.argmax(~close[:, ::-1], axis=1))
    settle = (last_far + 2).astype(float)
    settle[~close[:, -1]] = np.nan
    return settle


def per_seed(episodes: pd.DataFrame, cap: int = 1000, rule: str = "stable") -> pd.DataFrame:
    """One row per (algorithm, seed): convergence episode, final greedy length and Q sums."""
    import pandas as pd

    rows = []
    for (algorithm, seed), run in episodes.groupby(["algorithm", "seed"], sort=True):
        run = run.sort_values("episode")
        last = run.iloc[-1]
        rows.append({
            "algorithm": algorithm,
            "seed": seed,
            "convergence_episode": convergence_episode(run["greedy_steps"].to_numpy(), cap, rule),
            "final_greedy_steps": int(last["greedy_steps"]),
            "final_greedy_end": (str(last["greedy_end"]) if "greedy_end" in run
                                 else ("goal" if last["greedy_steps"] < cap else "cap")),
            "reaches_goal": bool(last["greedy_end"] == "goal") if "greedy_end" in run
            else bool(last["greedy_steps"] < cap),
            "final_sum_q_normal": last["greedy_sum_q_normal"],
            "final_sum_q_total": last["greedy_sum_q_total"],
            "training_goals": int((run["outcome"] == "goal").sum()),
        })
    return pd.DataFrame(rows)


def seed_table(episodes: pd.DataFrame, reading: str, cap: int = 1000) -> pd.DataFrame:
    """One row per seed of one reading: :func:`per_seed` under the rule 'stable', the rule
    'first_goal' beside it (METHOD.md #12), and the last training episode that failed (NaN if none)."""
    table = per_seed(episodes, cap, "stable")
    first = per_seed(episodes, cap, "first_goal")
    table.insert(3, "convergence_episode_first_goal", first["convergence_episode"].to_numpy())
    table.insert(0, "reading", reading)
    failed = episodes[episodes["outcome"] == "fail"].groupby("seed")["episode"].max()
    table["last_fail_episode"] = table["seed"].map(failed).astype(float)
    return table


def greedy_quantiles(episodes: pd.DataFrame, variant: str, cap: int = 1000) -> pd.DataFrame:
    """Per episode, over the seeds: the quartiles of the greedy length (``q1``, ``median``,
    ``q3``) and the share of greedy runs reaching a goal (a length below ``cap``)."""
    by = episodes.groupby("episode", sort=True)["greedy_steps"]
    table = by.quantile([0.25, 0.5, 0.75]).unstack()
    table.columns = ["q1", "median", "q3"]
    table["reach_fraction"] = (episodes["greedy_steps"] < cap).groupby(episodes["episode"]).mean()
    table = table.reset_index()
    table.insert(0, "variant", variant)
    return table


def headline(seeds: pd.DataFrame, optimum: int = paper.OPTIMAL_PATH,
             episodes: int = paper.EPISODES) -> pd.DataFrame:
    """Per algorithm: the distribution over seeds of the paper's single-run numbers.

    The convergence quantiles are over every seed, a seed that never converges counting as
    later than any (episode ``episodes + 1``); a quantile beyond ``episodes`` is NaN ("never").
    ``converged_median`` is over the seeds that converge alone. ``optimum`` is the map's
    shortest fail-free path (33 on the paper's map).
    """
    import pandas as pd

    rows = []
    for algorithm in [a for a in ("ql", "aql") if a in set(seeds["algorithm"])]:
        s = seeds[seeds["algorithm"] == algorithm]
        converged = s["convergence_episode"].dropna()
        every = s["convergence_episode"].fillna(episodes + 1).to_numpy(dtype=float)
        reached = s[s["reaches_goal"]]
        q = lambda x, p: float(np.percentile(x, p)) if len(x) else float("nan")
        never = lambda x: float("nan") if x > episodes else x  # noqa: E731
        rows.append({
            "algorithm": algorithm,
            "seeds": len(s),
            "converged": len(converged),
            "convergence_median": never(q(every, 50)),
            "convergence_q1": never(q(every, 25)),
            "convergence_q3": never(q(every, 75)),
            "converged_median": q(converged, 50),
            "final_median": q(reached["final_greedy_steps"], 50),
            "final_q1": q(reached["final_greedy_steps"], 25),
            "final_q3": q(reached["final_greedy_steps"], 75),
            "optimum": optimum,
            "final_at_optimum": int((s["final_greedy_steps"] == optimum).sum()),
            "sum_q_normal_median": q(reached["final_sum_q_normal"], 50),
            "sum_q_total_median": q(reached["final_sum_q_total"], 50),
            "paper_convergence": PAPER[algorithm]["convergence_episode"],
            "paper_final": PAPER[algorithm]["final_greedy_steps"],
            "paper_reward": PAPER[algorithm]["total_reward"],
        })
    return pd.DataFrame(rows)


def final_length_counts(seeds: pd.DataFrame, algorithm: str, cap: int = 1000, top: int = 6) -> str:
    """'33: 19, 35: 35, loop: 4, ...' for the most common final greedy lengths; a run that
    reached no goal is counted by how it ended (fail, loop or cap: METHOD.md #11)."""
    import pandas as pd

    s = seeds[seeds["algorithm"] == algorithm]
    ends = s["final_greedy_end"] if "final_greedy_end" in s else np.where(
        s["final_greedy_steps"] < cap, "goal", "cap")
    labels = [str(int(n)) if e == "goal" else str(e) for n, e in zip(s["final_greedy_steps"], ends)]
    counts = pd.Series(labels, dtype=object).value_counts()
    counts = counts.sort_values(ascending=False, kind="stable").head(top)
    return ", ".join(f"{label}: {n}" for label, n in counts.items())


def format_headline(seeds: pd.DataFrame, cap: int = paper.GREEDY_CAP,
                    optimum: int = paper.OPTIMAL_PATH) -> str:
    """The headline table as text: ours (median [IQR]) beside the paper's single run."""
    from ..config import ALGORITHMS

    table = headline(seeds, optimum)
    fmt = lambda x: "-" if np.isnan(x) else f"{x:.0f}"
    never = lambda x: "never" if np.isnan(x) else f"{x:.0f}"  # noqa: E731
    iqr = lambda lo, hi: "no IQR" if np.isnan(lo) and np.isnan(hi) else f"IQR {never(lo)}-{never(hi)}"
    lines = []
    for _, r in table.iterrows():
        name = ALGORITHMS[r["algorithm"]]
        lines += [
            f"{name} ({r['algorithm']}), {r['seeds']} seeds",
            f"  convergence episode (a seed that never converges counts as later than any): "
            f"median {never(r['convergence_median'])} "
            f"[{iqr(r['convergence_q1'], r['convergence_q3'])}], "
            f"{r['converged']}/{r['seeds']} seeds converged to a path    paper: {r['paper_convergence']}",
            f"  final greedy length: median {fmt(r['final_median'])} "
            f"[{iqr(r['final_q1'], r['final_q3'])}] over seeds reaching a goal; "
            f"{r['final_at_optimum']} at the optimum {optimum}    paper: {r['paper_final']}",
            f"    most common: {final_length_counts(seeds, r['algorithm'], cap)}",
            f"  sum of QN along the final greedy path (median over the seeds reaching a goal, "
            f"whatever their path's length): "
            f"{'-' if np.isnan(r['sum_q_normal_median']) else format(r['sum_q_normal_median'], '.1f')}"
            f" (QT: {'-' if np.isnan(r['sum_q_total_median']) else format(r['sum_q_total_median'], '.1f')})"
            f"    paper's 'total received reward': {r['paper_reward']}",
        ]
    return "\n".join(lines)
