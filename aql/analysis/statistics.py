"""How sure the numbers are: bootstrap intervals of medians, paired comparisons, and the chance
that a single run, all the paper had, shows what it reports.

Convergence episodes here count a run that never converges as later than any
(:func:`aql.analysis.summaries.convergence_or_never`), so medians and
differences are defined for every run.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .summaries import convergence_or_never

PAPER_MARGIN = 287 - 81  # episodes by which the paper's accelerated run converged first


def median_interval(values, confidence: float = 0.95, resamples: int = 2000, seed: int = 0):
    """The median and its bootstrap confidence interval (percentile method, scipy; BCa fails on a
    median with ties) as (median, low, high)."""
    from scipy.stats import bootstrap

    values = np.asarray(values, dtype=float)
    if len(values) < 2 or np.all(values == values[0]):
        return float(np.median(values)), float(np.median(values)), float(np.median(values))
    result = bootstrap((values,), np.median, confidence_level=confidence, n_resamples=resamples,
                       method="percentile", random_state=np.random.default_rng(seed))
    low, high = result.confidence_interval
    return float(np.median(values)), float(low), float(high)


def paired(runs: pd.DataFrame, column: str = "convergence_stable") -> pd.DataFrame:
    """Q-learning and the accelerated algorithm on the same seeds (the same random streams):
    one row per seed with both convergence episodes and their difference (ql - aql)."""
    wide = {}
    for algorithm in ("ql", "aql"):
        part = runs[runs["algorithm"] == algorithm].sort_values("seed")
        wide[algorithm] = pd.Series(convergence_or_never(part, column), index=part["seed"].to_numpy())
    table = pd.DataFrame(wide).dropna()
    table["difference"] = table["ql"] - table["aql"]
    return table.rename_axis("seed").reset_index()


def paired_test(table: pd.DataFrame) -> dict:
    """Wilcoxon's signed-rank test of the paired differences, and the share of seeds on which
    each algorithm converges first."""
    from scipy.stats import wilcoxon

    d = table["difference"].to_numpy()
    nonzero = d[d != 0]
    p_value = float(wilcoxon(nonzero).pvalue) if len(nonzero) >= 10 else float("nan")
    return {"seeds": len(d), "aql_first": float((d > 0).mean()), "ql_first": float((d < 0).mean()),
            "ties": float((d == 0).mean()), "median_difference": float(np.median(d)),
            "wilcoxon_p": p_value}


def margin_probability(runs: pd.DataFrame, margin: float = PAPER_MARGIN,
                       column: str = "convergence_stable") -> dict:
    """The chance that one run of each algorithm shows the accelerated one converging at least
    ``margin`` episodes first (the paper's 287 - 81 = 206): over every pair of an independent
    Q-learning run and accelerated run (as the paper's two runs were), and over runs on the
    same seed. A run that never converges counts as later than any; a pair in which the
    accelerated run never converges never shows the margin."""
    ql = convergence_or_never(runs[runs["algorithm"] == "ql"], column)
    aql = convergence_or_never(runs[runs["algorithm"] == "aql"], column)
    episodes = int(runs["episodes"].iloc[0])
    aql_converged = aql[aql <= episodes]
    # P(ql - aql >= margin) over independent pairs, counting through the sorted Q-learning values
    ql_sorted = np.sort(ql)
    ahead = len(ql) - np.searchsorted(ql_sorted, aql_converged + margin, side="left")
    independent = float(ahead.sum() / (len(ql) * len(aql))) if len(ql) and len(aql) else np.nan
    same_seed = paired(runs, column)
    converged_pair = same_seed["aql"] <= episodes
    return {
        "margin": margin,
        "independent_pairs": independent,
        "same_seed": float(((same_seed["difference"] >= margin) & converged_pair).mean()),
    }
