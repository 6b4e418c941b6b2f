"""The paper's most probable world, drawn: what its lost Figs. 4 and 5 most likely looked like,
as one matching run of each algorithm over the band of many seeds (Fig. 6 is drawn by
:func:`aql.figures.fig6.plot_optimal_path`)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from . import ALGORITHM_STYLE

NAMES = {"ql": "conventional Q-learning (solid)", "aql": "accelerated Q-learning (dotted)"}


def plot_curves_and_values(curves: dict, examples: dict, tracked: dict, pairs: list, paper: dict,
                           cap: int, title: str) -> plt.Figure:
    """(a) Fig. 4: greedy actions to the goal after each episode, the example run of each
    algorithm and the median and interquartile band over seeds (``curves[algorithm]``: array
    seeds x episodes); (b) Fig. 5: QN of each tracked pair after each episode in the example runs
    (``tracked[algorithm]``: array episodes x pairs)."""
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(13, 5.2), layout="constrained")
    for algorithm in ("ql", "aql"):
        style = ALGORITHM_STYLE[algorithm]
        steps = curves[algorithm]
        episodes = np.arange(1, steps.shape[1] + 1)
        q1, median, q3 = np.percentile(steps, [25, 50, 75], axis=0)
        ax.fill_between(episodes, q1, q3, color=style["color"], alpha=0.15, linewidth=0)
        ax.plot(episodes, median, color=style["color"], linewidth=0.8, alpha=0.6, linestyle=style["linestyle"])
        ax.plot(episodes, examples[algorithm], color=style["color"], linestyle=style["linestyle"], linewidth=1.6,
                label=f"{NAMES[algorithm]}: the example run")
        conv, final = paper[algorithm]["convergence_episode"], paper[algorithm]["final_greedy_steps"]
        ax.plot([conv], [final], marker="*", markersize=11, color=style["color"], markeredgecolor="black",
                linestyle="none", label=f"the paper: {final} actions after episode {conv}")
    ax.set_yscale("log")
    ax.set_ylim(20, cap * 1.3)
    ax.set_xlabel("episode")
    ax.set_ylabel(f"greedy actions to the goal (log scale; {cap} = no goal)")
    ax.set_title("(a) Fig. 4: the learning graph\n(thin line and band: median and IQR over seeds)", fontsize=10)
    ax.legend(fontsize=7, loc="upper right")
    colors = plt.get_cmap("tab10")
    for j, pair in enumerate(pairs):
        for algorithm in ("ql", "aql"):
            style = ALGORITHM_STYLE[algorithm]
            values = tracked[algorithm][:, j]
            bx.plot(np.arange(1, len(values) + 1), values, color=colors(j), linestyle=style["linestyle"],
                    linewidth=1.3, label=f"Q({pair[0]},{pair[1]})" if algorithm == "ql" else None)
    bx.set_xlabel("episode")
    bx.set_ylabel("QN(s, a)")
    bx.set_title("(b) Fig. 5: the tracked pairs' QN in the example runs\n(solid: Q-learning, dotted: accelerated)",
                 fontsize=10)
    bx.legend(fontsize=7, loc="lower right", title="pair", title_fontsize=7)
    fig.suptitle(title, fontsize=11)
    return fig
