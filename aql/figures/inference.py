"""The inference notebook's figure: what Q-learning's numbers predict for the accelerated
algorithm, reading by reading, and where the joint posterior puts its mass."""

from __future__ import annotations

import textwrap

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from . import ALGORITHM_STYLE

SHORT = {"fail_ends_episode": "#3 fail ends", "max_steps_is_failure": "#9 1,000 fail",
         "q_normal_on_fail": "#4 QN on fail", "greedy_values": "#10 greedy", "q_fail_tau": "#5 tau",
         "reblame": "#6 reblame", "p_fail_decay": "#7 decay", "blamed_pairs": "#8 pairs"}


def reading_label(row, columns) -> str:
    """A reading in a few words: each option that differs from METHOD.md's default."""
    from ..analysis.inference import DEFAULT_LEVELS

    changed = [f"{SHORT.get(c, c)} {row[c]}" for c in columns if c in row and row[c] != DEFAULT_LEVELS.get(c)]
    return ", ".join(changed) if changed else "default readings"


def plot_inference(predictive: pd.DataFrame, marginals: pd.DataFrame, sets: list[str], joint_set: str,
                   paper_episode: float, tolerance: float) -> plt.Figure:
    """(a) Per reading of the accelerated algorithm with posterior mass given Q-learning's numbers,
    the probability that one accelerated run converges within ``tolerance`` of the paper's episode,
    with its 90% interval, for each observation set of ``sets``; (b) the joint posterior (both
    algorithms' numbers, set ``joint_set``) against the prior, by reading and family."""
    fig = plt.figure(figsize=(14, 7.5), layout="constrained")
    grid = fig.add_gridspec(1, 2, width_ratios=[1.3, 1])
    ax, bx = fig.add_subplot(grid[0]), fig.add_subplot(grid[1])
    one = predictive[(predictive["reading"] == "one reading") & predictive["observations"].isin(sets)]
    columns = [c for c in SHORT if c in one]
    # the readings holding at least 1% of the mass given Q-learning's numbers under some set
    held = one.groupby([c for c in columns], dropna=False)["mass"].transform("max") >= 0.01
    live = one[held & (one["mass"] > 0)]
    labels = list(dict.fromkeys(reading_label(r, columns) for _, r in live.iterrows()))
    mass = {reading_label(r, columns): [] for _, r in live.iterrows()}
    for _, r in live.iterrows():
        mass[reading_label(r, columns)].append(f"{r['mass']:.0%}")
    colors = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd"]
    for k, name in enumerate(sets):
        part = live[live["observations"] == name]
        y = np.array([labels.index(reading_label(r, columns)) for _, r in part.iterrows()]) + 0.18 * (k - (len(sets) - 1) / 2)
        p = part["p_convergence_matches"].to_numpy()
        err = np.vstack([p - part["p_convergence_matches_low"].to_numpy(), part["p_convergence_matches_high"].to_numpy() - p])
        ax.errorbar(p, y, xerr=np.clip(err, 0, None), fmt="o", color=colors[k % len(colors)], markersize=4,
                    capsize=2, linewidth=1, label=name)
    ax.set_yticks(range(len(labels)))
    ax.set_yticklabels(["\n".join(textwrap.wrap(label, 40)) + f"\n(mass {' / '.join(mass[label])})"
                        for label in labels], fontsize=7)
    ax.invert_yaxis()
    ax.set_xlim(-0.02, max(0.25, float(live["p_convergence_matches_high"].max()) + 0.05) if len(live) else 1)
    ax.set_xlabel(f"P(one accelerated run converges within {tolerance:g} episodes of {paper_episode:g}\n"
                  "| Q-learning's numbers), 90% interval")
    ax.set_title("(a) What Q-learning's numbers predict, reading by reading\n(the readings holding 1% or more "
                 "of the posterior mass; its share per set in brackets)", fontsize=10)
    ax.legend(fontsize=7, loc="upper right", title="observation set", title_fontsize=7)
    ax.grid(axis="x", alpha=0.3)

    part = marginals[(marginals["observations"] == joint_set) & (marginals["kernel"] == "rejection")]
    part = part[part["column"].isin(list(SHORT) + ["family"])]
    part = part[part.groupby("column")["value"].transform("size") > 1]  # a factor held fixed says nothing
    names = [f"{SHORT.get(c, c)}: {v}" for c, v in zip(part["column"], part["value"])]
    y = np.arange(len(part))
    style = ALGORITHM_STYLE["aql"]
    bx.barh(y - 0.2, part["prior"], height=0.38, color="#bbbbbb", label="prior")
    joint = part["joint"].to_numpy()
    err = np.vstack([joint - part["joint_low"].to_numpy(), part["joint_high"].to_numpy() - joint])
    bx.barh(y + 0.2, joint, height=0.38, color=style["color"], xerr=np.clip(err, 0, None), capsize=2,
            label="given both algorithms' numbers")
    bx.set_yticks(y)
    bx.set_yticklabels(names, fontsize=7)
    bx.invert_yaxis()
    bx.set_xlim(0, 1.05)
    bx.set_xlabel("posterior mass (90% interval)")
    empty = not np.nansum(joint) > 0
    bx.set_title(f"(b) Joint posterior, '{joint_set}'" + ("\n(empty: no cell matches both)" if empty else ""),
                 fontsize=10)
    bx.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.08), ncol=2)
    bx.grid(axis="x", alpha=0.3)
    return fig


def figure_alt(predictive: pd.DataFrame, marginals: pd.DataFrame, sets: list[str], joint_set: str) -> str:
    """The figure's text alternative, from the same tables."""
    parts = []
    for name in sets:
        row = predictive[(predictive["observations"] == name) & (predictive["reading"] == "all")]
        if len(row):
            r = row.iloc[0]
            parts.append(f"under '{name}', one accelerated run converges within tolerance of 81 with probability "
                         f"{r['p_convergence_matches']:.1%} (90% {r['p_convergence_matches_low']:.1%} to "
                         f"{r['p_convergence_matches_high']:.1%}) over all readings")
    joint = marginals[(marginals["observations"] == joint_set) & (marginals["kernel"] == "rejection")]
    top = joint.sort_values("joint", ascending=False).head(3)
    lead = "; ".join(f"{c} = {v} {m:.0%}" for c, v, m in zip(top["column"], top["value"], top["joint"]))
    return ("(a) Per reading of the accelerated algorithm: " + "; ".join(parts)
            + f". (b) Joint posterior under '{joint_set}' against the prior; largest masses: {lead or 'none (empty)'}.")
