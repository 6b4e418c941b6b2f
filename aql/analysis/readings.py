"""Which readings of the text decide the result: one at a time, and jointly (a full factorial).

Works on per-run tables of sweeps (:mod:`aql.runs.engine`): one row per run
with its reading, options and results.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .summaries import convergence_or_never, summarize

# The factors of the factorial studies (data/sweeps/factorial_*.yaml) and their METHOD.md question.
FACTORS = {
    "fail_ends_episode": 3, "q_normal_on_fail": 4, "q_fail_tau": 5, "reblame": 6,
    "p_fail_decay": 7, "blamed_pairs": 8, "reading": 9, "greedy_values": 10,
}
DEFAULT_LEVELS = {"fail_ends_episode": True, "q_normal_on_fail": False, "q_fail_tau": "current",
                  "reblame": "replace", "p_fail_decay": 1.0, "blamed_pairs": "l+1",
                  "greedy_values": "total"}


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


def _fmt(x) -> str:
    return "never" if pd.isna(x) else f"{x:.0f}"


def one_at_a_time_alt(alone: pd.DataFrame) -> str:
    """The text alternative of the one-at-a-time figure."""
    parts = []
    for reading, group in alone.groupby("reading", sort=False):
        values = {r.algorithm: r for r in group.itertuples()}
        parts.append(f"{reading}: Q-learning {values['ql'].converged}/{values['ql'].runs} converge "
                     f"(median {_fmt(values['ql'].converged_median)}), accelerated "
                     f"{values['aql'].converged}/{values['aql'].runs} "
                     f"(median {_fmt(values['aql'].converged_median)})")
    return ("Dot plot of the convergence episode per reading and algorithm, and bars of the share "
            "of runs converging. " + "; ".join(parts) + ".")


def levels_alt(effects: pd.DataFrame) -> str:
    """The text alternative of the factorial's level figure."""
    parts = [f"{r.factor}={r.level}: {r.share_converged:.0%}" for r in effects.itertuples()]
    return ("Bars: accelerated Q-learning's share of runs converging at each level of each factor "
            "of the factorial on the reconstruction. " + "; ".join(parts) + ".")


def verdict(alone, effects, versus, by_reading, paper, n_seeds) -> str:
    """The readings notebook's verdict, from its numbers."""
    def row(reading, algorithm):
        return alone[(alone["reading"] == reading) & (alone["algorithm"] == algorithm)].iloc[0]

    default = "default readings"
    aql_default, ql_default = row(default, "aql"), row(default, "ql")
    rescuing = alone[(alone["algorithm"] == "aql") & (alone["converged"] > 0)
                     & (alone["reading"] != default)]
    ql_changed = alone[(alone["algorithm"] == "ql") & ~alone["same_runs_as_default"]
                       & (alone["reading"] != default)]
    lines = [
        f"**One at a time, on the reconstruction ({n_seeds} seeds each).** Under the default "
        f"readings the accelerated algorithm converges in {aql_default.converged} of "
        f"{aql_default.runs} runs and Q-learning in {ql_default.converged} (median episode "
        f"{_fmt(ql_default.converged_median)}, the paper's {paper['ql']['convergence_episode']}). "
        + (f"The readings under which the accelerated algorithm converges at all: "
           + "; ".join(f"{r.reading} ({r.converged}/{r.runs}, median {_fmt(r.converged_median)})"
                       for r in rescuing.itertuples()) + "."
           if len(rescuing) else "No single reading makes it converge.")
    ]
    faster_alone = []
    for r in rescuing.itertuples():
        q = row(r.reading, "ql")
        a_med, q_med = r.convergence_median, q.convergence_median
        if not pd.isna(a_med) and (pd.isna(q_med) or a_med < q_med):
            faster_alone.append(f"{r.reading} (accelerated {_fmt(a_med)}, Q-learning {_fmt(q_med)})")
    lines.append("Alone, it converges before Q-learning (medians, never counting as later than any) "
                 "under " + ("; ".join(faster_alone) if faster_alone else "none of them") + ".")
    if len(ql_changed):
        lines.append("The readings that change Q-learning's own runs: " + "; ".join(
            f"{r.reading} ({r.converged}/{r.runs} converge, median {_fmt(r.converged_median)})"
            for r in ql_changed.itertuples()) + ".")
    counts = versus["faster"].value_counts()
    spread = effects.groupby("factor")["share_converged"].agg(lambda s: s.max() - s.min())
    strongest = spread.sort_values(ascending=False)
    lines.append(
        f"**Jointly, on the reconstruction ({len(versus)} combinations of the accelerated "
        f"algorithm's readings).** It converges before Q-learning in {counts.get('aql', 0)} of "
        f"them, after it in {counts.get('ql', 0)}, and neither converges in "
        f"{counts.get('neither', 0)}. The factor that moves its share of converging runs most is "
        f"{strongest.index[0]} (METHOD.md #{FACTORS[strongest.index[0]]}: "
        f"{strongest.iloc[0]:.0%} between its levels), then {strongest.index[1]} "
        f"({strongest.iloc[1]:.0%}).")
    paper_like = versus[(versus["convergence_median"] - paper["aql"]["convergence_episode"]).abs() <= 30]
    lines.append(f"Combinations whose median is within 30 episodes of the paper's "
                 f"{paper['aql']['convergence_episode']}: {len(paper_like)}.")
    ens = by_reading.set_index("reading")
    lines.append("**On the 240 generated maps**, the share of maps on which the accelerated "
                 "algorithm converges first, by reading: " + "; ".join(
                     f"{reading} {r.share_aql_first:.0%}" for reading, r in ens.iterrows()) + ".")
    return "\n\n".join(lines)
