"""Which readings of the text decide the result: one at a time, and jointly (a full factorial).

Works on per-run tables of sweeps (:mod:`aql.runs.engine`): one row per run
with its reading, options and results.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..config import Config
from .summaries import convergence_or_never, summarize

# The factors of the factorial studies (data/sweeps/factorial_*.yaml) and their METHOD.md question.
FACTORS = {
    "fail_ends_episode": 3, "q_normal_on_fail": 4, "q_fail_tau": 5, "reblame": 6,
    "p_fail_decay": 7, "blamed_pairs": 8, "reading": 9, "greedy_values": 10,
}
DEFAULT_LEVELS = {name: getattr(Config(), name) for name in FACTORS if name != "reading"}  # METHOD.md's


def one_at_a_time(runs: pd.DataFrame, default: str = "default readings") -> pd.DataFrame:
    """Per reading and algorithm (in the spec's order): :func:`aql.analysis.summaries.summarize`,
    with the share of runs that converge and whether the reading changed that algorithm's runs
    (a reading that cannot change Q-learning shares its runs with the default)."""
    table = summarize(runs, ["reading", "algorithm"])
    table["share_converged"] = table["converged"] / table["runs"]
    base = {a: runs[(runs["reading"] == default) & (runs["algorithm"] == a)]
            for a in ("ql", "aql")}
    same = []
    for reading, algorithm in zip(table["reading"], table["algorithm"]):
        these = runs[(runs["reading"] == reading) & (runs["algorithm"] == algorithm)]
        columns = ["seed", "train_steps", "final_greedy_steps", "convergence_stable"]
        same.append(these[columns].reset_index(drop=True).equals(
            base[algorithm][columns].reset_index(drop=True)))
    table["same_runs_as_default"] = same
    return table


def level_effects(runs: pd.DataFrame, factors) -> pd.DataFrame:
    """Per factor and level, over every cell of the factorial that has that level (the other
    factors at every level, equally): share of runs converging, median convergence (a run that
    never converges later than any), median final length over runs reaching a goal."""
    rows = []
    for factor in factors:
        for level, group in runs.groupby(factor, sort=True):
            conv = convergence_or_never(group)
            episodes = int(group["episodes"].iloc[0])
            reached = group[group["final_greedy_end"] == "goal"]
            median = float(np.median(conv))
            rows.append({
                "factor": factor, "question": FACTORS.get(factor), "level": str(level),
                "default": factor in DEFAULT_LEVELS and level == DEFAULT_LEVELS[factor]
                or (factor == "reading" and "no step limit" in str(level)),
                "runs": len(group), "share_converged": float((conv <= episodes).mean()),
                "convergence_median": median if median <= episodes else float("nan"),
                "final_median": float(reached["final_greedy_steps"].median()) if len(reached) else float("nan"),
            })
    return pd.DataFrame(rows)


def cells(runs: pd.DataFrame, factors) -> pd.DataFrame:
    """Per combination of ``factors`` (and map, algorithm): the summary of its runs."""
    return summarize(runs, ["map", *factors, "algorithm"])


def against_q_learning(cells_table: pd.DataFrame, factors, ql_factors) -> pd.DataFrame:
    """Each accelerated cell beside the Q-learning cell of the same map and Q-learning-relevant
    factors: both medians (never = later than any) and which is faster."""
    aql = cells_table[cells_table["algorithm"] == "aql"]
    ql = (cells_table[cells_table["algorithm"] == "ql"]
          .drop_duplicates(["map", *ql_factors])[["map", *ql_factors, "convergence_median", "converged", "runs"]]
          .rename(columns={"convergence_median": "ql_median", "converged": "ql_converged",
                           "runs": "ql_runs"}))
    table = aql.merge(ql, on=["map", *ql_factors], how="left")
    aql_never, ql_never = table["convergence_median"].isna(), table["ql_median"].isna()
    table["faster"] = np.select(
        [aql_never & ql_never, ql_never | (~aql_never & (table["convergence_median"] < table["ql_median"])),
         aql_never | (table["ql_median"] < table["convergence_median"])],
        ["neither", "aql", "ql"], "tie")
    return table


def faster_by(versus: pd.DataFrame, columns) -> pd.DataFrame:
    """Per value of ``columns`` (a name or a list): on how many cells (maps) each algorithm
    converges first, and the share where the accelerated one does."""
    columns = [columns] if isinstance(columns, str) else list(columns)
    counts = versus.groupby(columns, sort=False)["faster"].value_counts().unstack(fill_value=0)
    for name in ("aql", "ql", "tie", "neither"):
        if name not in counts:
            counts[name] = 0
    counts = counts[["aql", "ql", "tie", "neither"]]
    counts["cells"] = counts.sum(axis=1)
    counts["share_aql_first"] = counts["aql"] / counts["cells"]
    return counts.reset_index()


def safety_cut_check(full: pd.DataFrame, cut: pd.DataFrame, factors, map_name: str = "fig3_reconstruction") -> pd.DataFrame:
    """The same runs (map, algorithm, readings, seed) with the safety limit of #9's default at
    100,000 steps (``full``) and at 10,000 (``cut``): per algorithm, how many runs there are in
    both, how many end differently (convergence episode or final length), and by how much."""
    keys = ["algorithm", *[f for f in factors if f != "reading"], "max_steps_is_failure", "seed"]
    a = full[full["map"] == map_name]
    b = cut[cut["map"] == map_name]
    both = b.merge(a, on=keys, suffixes=("_cut", "_full"))
    rows = []
    for algorithm, group in both.groupby("algorithm", sort=False):
        c, f = group["convergence_stable_cut"], group["convergence_stable_full"]
        same = (((c == f) | (c.isna() & f.isna()))
                & (group["final_greedy_steps_cut"] == group["final_greedy_steps_full"]))
        shift = (c - f).abs().dropna()
        rows.append({"algorithm": algorithm, "runs": len(group), "different": int((~same).sum()),
                     "share_different": float((~same).mean()),
                     "median_shift_where_both_converge": float(shift[shift > 0].median()) if (shift > 0).any() else 0.0,
                     "converging_in_one_only": int((c.isna() ^ f.isna()).sum()),
                     "runs_truncated_by_the_cut": int((group["truncated_episodes_cut"] > 0).sum())})
    return pd.DataFrame(rows)
