"""Figures of the readings notebook: each reading alone, and the factorial's levels."""

from __future__ import annotations

import textwrap

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from . import ALGORITHM_STYLE

NEVER_X = 540  # where "never converges" is drawn, right of the last episode


def plot_one_at_a_time(table: pd.DataFrame, paper: dict, episodes: int = 500,
                       title: str = "") -> plt.Figure:
    """(a) median convergence episode over the runs that converge, per reading; a hollow marker
    when fewer than half the runs converge, a cross at "never" when none does; (b) the share of
    runs that converge. Q-learning solid, the accelerated algorithm dotted, as the paper draws."""
    readings = list(dict.fromkeys(table["reading"]))
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12.5, 0.42 * len(readings) + 1.8),
                                 gridspec_kw={"width_ratios": [2.2, 1]}, sharey=True)
    y = np.arange(len(readings))[::-1]
    offsets = {"ql": 0.17, "aql": -0.17}
    for algorithm, style in ALGORITHM_STYLE.items():
        part = table[table["algorithm"] == algorithm].set_index("reading").reindex(readings)
        yy = y + offsets[algorithm]
        share = (part["converged"] / part["runs"]).to_numpy()
        x = part["converged_median"].to_numpy()
        for yi, xi, si in zip(yy, x, share):
            if si == 0 or np.isnan(xi):
                ax.plot(NEVER_X, yi, "x", color=style["color"], markersize=8, mew=2)
            else:
                ax.plot(xi, yi, "o", color=style["color"], markersize=8,
                        markerfacecolor=style["color"] if si >= 0.5 else "white", mew=1.8)
        ax.plot([], [], "o", color=style["color"], label=f"{style['label']} (hollow: under half the runs converge)")
        bx.barh(yy, share, height=0.32, color=style["color"], alpha=0.85,
                hatch=None if algorithm == "ql" else "..", edgecolor="white", label=style["label"])
        ax.axvline(paper[algorithm]["convergence_episode"], color=style["color"],
                   linestyle=style["linestyle"], linewidth=1.2,
                   label=f"the paper's {style['label']}: episode {paper[algorithm]['convergence_episode']}")
    ax.set_yticks(y)
    ax.set_yticklabels(["\n".join(textwrap.wrap(r, 46)) for r in readings], fontsize=8)
    ax.set_xlim(0, NEVER_X + 25)
    ax.set_xticks(list(range(0, episodes + 1, 100)) + [NEVER_X])
    ax.set_xticklabels([str(t) for t in range(0, episodes + 1, 100)] + ["never"])
    ax.set_xlabel("convergence episode, median over the runs that converge (METHOD.md #12)")
    ax.set_title("(a) when each algorithm converges", fontsize=10, loc="left")
    ax.grid(axis="x", color="#dddddd")
    ax.legend(fontsize=7.5, loc="upper center", bbox_to_anchor=(0.5, -0.09), ncol=2, framealpha=0.95)
    bx.set_xlim(0, 1)
    bx.set_xlabel("share of runs that converge")
    bx.set_title("(b) how many runs converge", fontsize=10, loc="left")
    bx.grid(axis="x", color="#dddddd")
    if title:
        fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    return fig


def plot_levels(effects: pd.DataFrame, title: str = "") -> plt.Figure:
    """For each factor of a factorial: the accelerated algorithm's share of runs that converge at
    each level, over every combination of the other factors."""
    factors = list(dict.fromkeys(effects["factor"]))
    fig, axes = plt.subplots(1, len(factors), figsize=(1.7 * len(factors) + 1, 3.2), sharey=True)
    axes = np.atleast_1d(axes)
    for ax, factor in zip(axes, factors):
        part = effects[effects["factor"] == factor]
        ax.bar(range(len(part)), part["share_converged"], color=ALGORITHM_STYLE["aql"]["color"],
               alpha=0.85, hatch="..", edgecolor="white")
        ax.set_xticks(range(len(part)))
        ax.set_xticklabels(["\n".join(textwrap.wrap(str(v), 9)) + ("\n(default)" if d else "")
                            for v, d in zip(part["level"], part["default"])], fontsize=7.5)
        question = part["question"].iloc[0]
        ax.set_title(f"#{question}\n{factor}" if question else factor, fontsize=8)
        ax.set_ylim(0, 1)
        ax.grid(axis="y", color="#dddddd")
    axes[0].set_ylabel("accelerated Q-learning:\nshare of runs that converge")
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig
