"""The statistics notebook's text: its verdict and its figure's text alternative, from its world table
(:mod:`aql.analysis.statistics` computes it)."""

from __future__ import annotations

import pandas as pd

from ..analysis.facts import Facts, Verdict
from .formatting import never_or_integer


def figure_alt(table: pd.DataFrame) -> str:
    parts = [f"{r.world}: Q-learning median {never_or_integer(r.ql_median)}, accelerated {never_or_integer(r.aql_median)}, "
             f"accelerated first on {r.aql_first:.0%} of seeds" for r in table.itertuples()]
    return ("Histograms of the convergence episode of each algorithm over the seeds of each world, "
            "and the paired differences. " + "; ".join(parts) + ".")


def verdict(table: pd.DataFrame, paper: dict, n_seeds: int):
    """The statistics notebook's verdict, from its table (a Verdict: text and facts)."""
    f = Facts()
    margin = f.add("margin", paper["ql"]["convergence_episode"] - paper["aql"]["convergence_episode"],
                   "the paper's margin: 287 - 81 episodes")
    lines = []
    for k, r in enumerate(table.itertuples()):
        def fact(name, value, meaning, fmt=None):
            value = never_or_integer(value) if fmt is None else fmt.format(value)
            return f.add(f"w{k}_{name}", value, f"{r.world}: {meaning}")

        def ci(a):
            if pd.isna(getattr(r, f"{a}_median")):
                return fact(f"{a}_median", float("nan"), "median convergence episode (never)")
            return (f"{fact(f'{a}_median', getattr(r, f'{a}_median'), 'median convergence episode')} [95% CI "
                    f"{fact(f'{a}_low', getattr(r, f'{a}_ci_low'), 'its interval, low')}–"
                    f"{fact(f'{a}_high', getattr(r, f'{a}_ci_high'), 'its interval, high')}]")

        p_value = ("" if pd.isna(r.wilcoxon_p) else
                   f", Wilcoxon p = {fact('wilcoxon_p', r.wilcoxon_p, 'Wilcoxon signed-rank p', '{:.2g}')}")
        lines.append(
            f"**{r.world}** ({fact('seeds', r.seeds, 'seeds', '{:d}')} seeds): Q-learning converges in "
            f"{fact('ql_converged', r.ql_converged, 'share of Q-learning runs converging', '{:.0%}')} of runs, median "
            f"episode {ci('ql')}; the accelerated algorithm in "
            f"{fact('aql_converged', r.aql_converged, 'share of accelerated runs converging', '{:.0%}')}, median {ci('aql')}. "
            f"On the same seeds the accelerated algorithm converges first on "
            f"{fact('aql_first', r.aql_first, 'share of seeds where the accelerated run converges first', '{:.0%}')} of them "
            f"(Q-learning first on {fact('ql_first', r.ql_first, 'share where Q-learning converges first', '{:.0%}')}; "
            f"median difference {fact('difference', r.median_difference, 'median difference ql - aql', '{:+.0f}')} episodes"
            f"{p_value}). One run of each shows it ahead by the paper's {margin} episodes or more with "
            f"probability {fact('p_margin', r.p_margin_independent, 'P(margin) over independent pairs of runs', '{:.1%}')} "
            f"(independent runs; {fact('p_margin_same_seed', r.p_margin_same_seed, 'P(margin) on the same seed', '{:.1%}')} "
            "on the same seed).")
    return Verdict("\n\n".join(lines), f.table())
