"""The readings notebook's text: its verdict and its figures' text alternatives, from its tables
(:mod:`aql.analysis.readings` computes them)."""

from __future__ import annotations

import pandas as pd

from ..analysis.facts import Facts, Verdict
from ..analysis.readings import FACTORS
from .formatting import never_or_integer


def one_at_a_time_alt(alone: pd.DataFrame) -> str:
    """The text alternative of the one-at-a-time figure."""
    parts = []
    for reading, group in alone.groupby("reading", sort=False):
        values = {r.algorithm: r for r in group.itertuples()}
        parts.append(f"{reading}: Q-learning {values['ql'].converged}/{values['ql'].runs} converge "
                     f"(median {never_or_integer(values['ql'].converged_median)}), accelerated "
                     f"{values['aql'].converged}/{values['aql'].runs} "
                     f"(median {never_or_integer(values['aql'].converged_median)})")
    return ("Dot plot of the convergence episode per reading and algorithm, and bars of the share "
            "of runs converging. " + "; ".join(parts) + ".")


def levels_alt(effects: pd.DataFrame) -> str:
    """The text alternative of the factorial's level figure."""
    parts = [f"{r.factor}={r.level}: {r.share_converged:.0%}" for r in effects.itertuples()]
    return ("Bars: accelerated Q-learning's share of runs converging at each level of each factor "
            "of the factorial on the reconstruction. " + "; ".join(parts) + ".")


def verdict(alone, effects, versus, by_reading, paper, n_seeds, ens_versus=None, cut=None):
    """The readings notebook's verdict, from its numbers: a :class:`aql.analysis.facts.Verdict`
    whose facts hold every number the text quotes."""
    f = Facts()

    def row(reading, algorithm):
        return alone[(alone["reading"] == reading) & (alone["algorithm"] == algorithm)].iloc[0]

    default = "default readings"
    aql_default, ql_default = row(default, "aql"), row(default, "ql")
    f.add("seeds", n_seeds, "seeds per reading and algorithm, one at a time")
    f.add("aql_default_converged", int(aql_default.converged), "accelerated runs converging, default readings")
    f.add("ql_default_converged", int(ql_default.converged), "Q-learning runs converging, default readings")
    f.add("ql_default_median", never_or_integer(ql_default.converged_median), "Q-learning's median convergence episode, default readings")
    f.add("paper_ql", paper["ql"]["convergence_episode"], "the paper's Q-learning convergence episode")
    rescuing = alone[(alone["algorithm"] == "aql") & (alone["converged"] > 0) & (alone["reading"] != default)]
    parts = []
    for k, r in enumerate(rescuing.itertuples()):
        c = f.add(f"rescue_{k}_converged", int(r.converged), f"accelerated runs converging: {r.reading}")
        m = f.add(f"rescue_{k}_median", never_or_integer(r.converged_median), f"their median convergence episode: {r.reading}")
        parts.append(f"{r.reading} ({c}/{int(r.runs)}, median {m})")
    lines = [
        f"**One at a time, on the reconstruction ({f['seeds']} seeds each).** Under the default readings "
        f"the accelerated algorithm converges in {f['aql_default_converged']} of {int(aql_default.runs)} "
        f"runs and Q-learning in {f['ql_default_converged']} (median episode {f['ql_default_median']}, the "
        f"paper's {f['paper_ql']}). "
        + ("The readings under which the accelerated algorithm converges at all: " + "; ".join(parts) + "."
           if parts else "No single reading makes it converge.")]
    faster_alone = []
    for k, r in enumerate(rescuing.itertuples()):
        q = row(r.reading, "ql")
        if not pd.isna(r.convergence_median) and (pd.isna(q.convergence_median)
                                                  or r.convergence_median < q.convergence_median):
            a = f.add(f"faster_{k}_aql", never_or_integer(r.convergence_median), f"accelerated median (never counting as later): {r.reading}")
            b = f.add(f"faster_{k}_ql", never_or_integer(q.convergence_median), f"Q-learning median: {r.reading}")
            faster_alone.append(f"{r.reading} (accelerated {a}, Q-learning {b})")
    lines.append("Alone, it converges before Q-learning (medians, a run that never converges counting "
                 "as later than any) under " + ("; ".join(faster_alone) if faster_alone else "none of them") + ".")
    ql_changed = alone[(alone["algorithm"] == "ql") & ~alone["same_runs_as_default"] & (alone["reading"] != default)]
    if len(ql_changed):
        items = []
        for k, r in enumerate(ql_changed.itertuples()):
            c = f.add(f"ql_changed_{k}_converged", int(r.converged), f"Q-learning runs converging: {r.reading}")
            m = f.add(f"ql_changed_{k}_median", never_or_integer(r.converged_median), f"their median: {r.reading}")
            items.append(f"{r.reading} ({c}/{int(r.runs)} converge, median {m})")
        lines.append("The readings that change Q-learning's own runs: " + "; ".join(items) + ".")
    counts = versus["faster"].value_counts()
    spread = effects.groupby("factor")["share_converged"].agg(lambda x: x.max() - x.min())
    strongest = spread.sort_values(ascending=False)
    n = f.add("factorial_cells", len(versus), "combinations of the accelerated algorithm's readings in the factorial")
    first = f.add("factorial_aql_first", int(counts.get("aql", 0)), "combinations where the accelerated algorithm converges first")
    after = f.add("factorial_ql_first", int(counts.get("ql", 0)), "combinations where Q-learning converges first")
    neither = f.add("factorial_neither", int(counts.get("neither", 0)), "combinations where neither converges")
    s0 = f.add("strongest_factor", strongest.index[0], "the factor moving the accelerated share of converging runs most")
    d0 = f.add("strongest_spread", f"{strongest.iloc[0]:.0%}", "its spread between levels")
    s1 = f.add("second_factor", strongest.index[1], "the next factor")
    d1 = f.add("second_spread", f"{strongest.iloc[1]:.0%}", "its spread")
    lines.append(
        f"**Jointly, on the reconstruction ({n} combinations of the accelerated algorithm's readings).** "
        f"It converges before Q-learning in {first} of them, after it in {after}, and neither converges "
        f"in {neither}. The factor that moves its share of converging runs most is {s0} (METHOD.md "
        f"#{FACTORS[s0]}: {d0} between its levels), then {s1} ({d1}).")
    near = f.add("near_paper", int(((versus["convergence_median"] - paper["aql"]["convergence_episode"]).abs() <= 30).sum()),
                 "combinations whose accelerated median lies within 30 episodes of the paper's 81")
    lines.append(f"Combinations whose median is within 30 episodes of the paper's "
                 f"{paper['aql']['convergence_episode']}: {near}.")
    if ens_versus is not None:
        counts = ens_versus["faster"].value_counts()
        m = f.add("ensemble_factorial_maps", ens_versus["map"].nunique(), "generated maps in the factorial")
        c = f.add("ensemble_factorial_cells", len(ens_versus), "their (map, combination) cells")
        a = f.add("ensemble_factorial_aql_first", int(counts.get("aql", 0)), "cells where the accelerated algorithm converges first")
        q = f.add("ensemble_factorial_ql_first", int(counts.get("ql", 0)), "cells where Q-learning converges first")
        lines.append(f"**Jointly, on {m} generated maps** (those where Q-learning comes closest to the "
                     f"paper's numbers): the accelerated algorithm converges first in {a} of {c} cells, "
                     f"Q-learning in {q}.")
    if cut is not None and len(cut):
        total = f.add("cut_runs", int(cut["runs"].sum()), "reconstruction runs in both factorials")
        diff = f.add("cut_different", int(cut["different"].sum()), "of them ending differently with the 10,000-step cut")
        lines.append(f"That factorial cuts a training episode at 10,000 steps instead of 100,000: on the "
                     f"reconstruction, {diff} of {total} runs end differently for it (the table above "
                     "says by how much), so its numbers are those of a different safety limit, not the "
                     "same runs.")
    items = []
    for k, (reading, r) in enumerate(by_reading.set_index("reading").iterrows()):
        items.append(f"{reading} {f.add(f'ensemble_{k}', f'{r.share_aql_first:.0%}', f'share of the 240 generated maps where the accelerated algorithm converges first: {reading}')}")
    lines.append("**On the 240 generated maps**, the share of maps on which the accelerated algorithm "
                 "converges first, by reading: " + "; ".join(items) + ".")
    return Verdict("\n\n".join(lines), f.table())
