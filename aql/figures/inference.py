"""The inference notebook's figure: what Q-learning's numbers predict, and where the mass lies."""

from __future__ import annotations

import textwrap

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from . import ALGORITHM_STYLE


def _weights(runs, cells, cell, weight):
    aql = runs[runs["algorithm"] == "aql"].merge(cells[list(cell) + [weight]], on=list(cell))
    w = (aql[weight] / aql.groupby(list(cell))[weight].transform("size")).to_numpy()
    return aql, w / w.sum() if w.sum() > 0 else w


def plot_inference(runs: pd.DataFrame, weighted: pd.DataFrame, cell, obs, marginals: pd.DataFrame,
                   paper: dict, weight: str = "posterior") -> plt.Figure:
    """(a) the accelerated algorithm's convergence episode, predicted from Q-learning's observations
    alone (cells weighted by ``weighted[weight]``), with the paper's 81; (b) its final length, with
    the paper's 33; (c) prior and posterior mass of each reading's levels."""
    fig = plt.figure(figsize=(15, 6.2))
    grid = fig.add_gridspec(1, 3, width_ratios=[1, 1, 1.45], wspace=0.55)
    ax, bx, cx = fig.add_subplot(grid[0]), fig.add_subplot(grid[1]), fig.add_subplot(grid[2])
    style = ALGORITHM_STYLE["aql"]
    aql, w = _weights(runs, weighted, cell, weight)
    if w.sum() > 0:
        episodes = int(aql["episodes"].iloc[0])
        never = episodes + 60
        conv = aql[f"convergence_{obs.convergence_rule}"].fillna(never).to_numpy()
        bins = np.append(np.arange(0, episodes + 1, 20), [never - 10, never + 10])
        ax.hist(conv, bins=bins, weights=w, color=style["color"], alpha=0.8, hatch="..", edgecolor="white")
        ax.axvline(paper["aql"]["convergence_episode"], color="black", linestyle=":", linewidth=1.5,
                   label=f"the paper's {paper['aql']['convergence_episode']}")
        ax.axvspan(paper["aql"]["convergence_episode"] - obs.convergence_tolerance,
                   paper["aql"]["convergence_episode"] + obs.convergence_tolerance, color="#f4d03f", alpha=0.3,
                   label=f"within {obs.convergence_tolerance:g} episodes")
        ax.set_xticks(list(range(0, episodes + 1, 100)) + [never])
        ax.set_xticklabels([str(t) for t in range(0, episodes + 1, 100)] + ["never"])
        final = np.where(aql["final_greedy_end"] == "goal", aql["final_greedy_steps"], 0).astype(int)
        lengths = sorted(set(final[final > 0]))[:25]
        shown = [np.sum(w[final == n]) for n in lengths]
        bx.bar(range(len(lengths)), shown, color=style["color"], alpha=0.8, hatch="..", edgecolor="white")
        bx.bar([len(lengths)], [np.sum(w[final == 0])], color="#888888", alpha=0.8)
        bx.set_xticks(list(range(len(lengths))) + [len(lengths)])
        bx.set_xticklabels([str(n) for n in lengths] + ["no goal"], rotation=90, fontsize=7)
        if paper["aql"]["final_greedy_steps"] in lengths:
            i = lengths.index(paper["aql"]["final_greedy_steps"])
            bx.annotate(f"the paper's {paper['aql']['final_greedy_steps']}", (i, shown[i]),
                        xytext=(i + 2, max(shown) * 0.9), arrowprops={"arrowstyle": "->"}, fontsize=8)
    else:
        for axis in (ax, bx):
            axis.text(0.5, 0.5, "no cell has any weight", ha="center", transform=axis.transAxes)
    ax.set_xlabel("convergence episode of one\naccelerated run (METHOD.md #12)")
    ax.set_ylabel("predictive probability")
    ax.set_title("(a) predicted from Q-learning's observations alone", fontsize=9, loc="left")
    ax.legend(fontsize=8)
    bx.set_xlabel("final greedy length (actions)")
    bx.set_ylabel("predictive probability")
    bx.set_title("(b) its final length", fontsize=9, loc="left")

    factors = [c for c in dict.fromkeys(marginals["column"]) if c not in ("map",)]
    labels, rows = [], []
    for column in factors:
        for row in marginals[marginals["column"] == column].itertuples():
            labels.append("\n".join(textwrap.wrap(f"{column} = {row.value}", 34)))
            rows.append((row.prior, row.given_ql, row.given_aql))
    y = np.arange(len(labels))
    prior, given_ql, given_aql = (np.array(v) for v in zip(*rows))
    cx.barh(y - 0.27, prior, height=0.26, color="#bbbbbb", label="prior")
    cx.barh(y, given_ql, height=0.26, color=ALGORITHM_STYLE["ql"]["color"],
            label="given Q-learning's numbers")
    cx.barh(y + 0.27, given_aql, height=0.26, color=style["color"], hatch="..", edgecolor="white",
            label="given the accelerated algorithm's numbers")
    cx.set_yticks(y)
    cx.set_yticklabels(labels, fontsize=6.5)
    cx.invert_yaxis()
    cx.set_xlim(0, 1)
    cx.set_xlabel("probability mass")
    cx.set_title("(c) the readings and families, weighed\nby each algorithm's numbers", fontsize=9, loc="left")
    cx.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.09), ncol=1)
    fig.subplots_adjust(left=0.05, right=0.98, bottom=0.2, top=0.9)
    return fig
