"""Figures of the map-ensemble notebook: both algorithms over 240 maps drawn from the text."""

from __future__ import annotations

import textwrap

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from . import ALGORITHM_STYLE

NEVER = 580  # where "never" is drawn on an episode axis (apart from episode 500)


def plot_ensemble(per_map: pd.DataFrame, by_family: pd.DataFrame, reading: str,
                  reconstruction: dict | None = None, paper: dict | None = None) -> plt.Figure:
    """(a) the distribution over maps of each algorithm's median convergence episode under one
    reading (a map where fewer than half the runs converge at 'never'); (b) per map, Q-learning's
    median against the accelerated one's; (c) the share of maps on which the accelerated algorithm
    converges first, per family and reading."""
    fig = plt.figure(figsize=(14, 4.8))
    ax, bx, cx = fig.add_subplot(1, 3, 1), fig.add_subplot(1, 3, 2), fig.add_subplot(1, 3, 3)
    part = per_map[per_map["reading"] == reading]
    for algorithm, column in (("ql", "ql_median"), ("aql", "convergence_median")):
        style = ALGORITHM_STYLE[algorithm]
        values = np.sort(part[column].fillna(NEVER).to_numpy())
        share = np.arange(1, len(values) + 1) / len(values)
        ax.step(values, share, where="post", color=style["color"], linestyle=style["linestyle"],
                linewidth=2, label=style["label"])
        if paper:
            ax.axvline(paper[algorithm]["convergence_episode"], color=style["color"],
                       linestyle=style["linestyle"], linewidth=0.9, alpha=0.7)
    ax.set_xlim(0, NEVER + 10)
    ax.set_xticks([0, 100, 200, 300, 400, 500, NEVER])
    ax.set_xticklabels(["0", "100", "200", "300", "400", "500", "never"])
    ax.set_xlabel("median convergence episode on a map (METHOD.md #12)")
    ax.set_ylabel("share of maps at or below")
    ax.set_title(f"(a) over {len(part)} maps, {reading}", fontsize=9, loc="left")
    ax.legend(fontsize=8, loc="upper left")
    ax.grid(color="#e5e5e5")

    x = part["ql_median"].fillna(NEVER).to_numpy()
    y = part["convergence_median"].fillna(NEVER).to_numpy()
    families = list(dict.fromkeys(part["family"]))
    markers = dict(zip(families, "osD^v<>"))
    for family in families:
        sel = (part["family"] == family).to_numpy()
        bx.scatter(x[sel], y[sel], s=18, marker=markers[family], alpha=0.7, label=family)
    if reconstruction:  # its medians, NaN for never
        star = {a: NEVER if np.isnan(v) else v for a, v in reconstruction.items()}
        bx.scatter([star["ql"]], [star["aql"]], s=120, marker="*",
                   color="black", label="the reconstruction", zorder=5)
    if paper:
        bx.scatter([paper["ql"]["convergence_episode"]], [paper["aql"]["convergence_episode"]],
                   s=120, marker="X", color="#c0392b", label="the paper (one run each)", zorder=5)
    bx.plot([0, NEVER], [0, NEVER], color="#888888", linewidth=0.8)
    bx.text(NEVER * 0.62, NEVER * 0.18, "below the line:\naccelerated first", fontsize=8, color="#555555")
    bx.set_xlim(0, NEVER + 10)
    bx.set_ylim(0, NEVER + 10)
    for axis in (bx.set_xticks, bx.set_yticks):
        axis([0, 100, 200, 300, 400, 500, NEVER])
    bx.set_xticklabels(["0", "100", "200", "300", "400", "500", "never"])
    bx.set_yticklabels(["0", "100", "200", "300", "400", "500", "never"])
    bx.set_xlabel("Q-learning's median convergence episode")
    bx.set_ylabel("accelerated Q-learning's median")
    bx.set_title("(b) each map (one point)", fontsize=9, loc="left")
    bx.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=3)
    bx.grid(color="#e5e5e5")

    readings = list(dict.fromkeys(by_family["reading"]))
    fams = list(dict.fromkeys(by_family["family"]))
    width = 0.8 / len(fams)
    for j, family in enumerate(fams):
        sub = by_family[by_family["family"] == family].set_index("reading").reindex(readings)
        cx.barh(np.arange(len(readings)) + j * width, sub["share_aql_first"], height=width,
                label=family)
    for i, reading in enumerate(readings):
        if (by_family[by_family["reading"] == reading]["share_aql_first"] == 0).all():
            cx.text(0.01, i + 0.4 - width / 2, "no map of any family", va="center", fontsize=7,
                    color="#555555")
    cx.set_yticks(np.arange(len(readings)) + 0.4 - width / 2)
    cx.set_yticklabels(["\n".join(textwrap.wrap(r, 28)) for r in readings], fontsize=7.5)
    cx.invert_yaxis()
    cx.set_xlim(0, 1)
    cx.set_xlabel("share of the family's maps where the accelerated\nalgorithm converges first")
    cx.set_title("(c) by family and reading", fontsize=9, loc="left")
    cx.legend(fontsize=7, loc="lower right")
    cx.grid(axis="x", color="#e5e5e5")
    fig.tight_layout()
    return fig
