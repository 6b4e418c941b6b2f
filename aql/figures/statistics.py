"""The statistics notebook's figure: distributions over 1,000 seeds, per world."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from ..analysis.summaries import convergence_or_never
from . import ALGORITHM_STYLE


def plot_statistics(runs: pd.DataFrame, table: pd.DataFrame, paper: dict) -> plt.Figure:
    """One panel per world: histograms of each algorithm's convergence episode (a run that never
    converges in the 'never' bin), its median with the 95% bootstrap interval, the paper's run."""
    worlds = list(table["world"])
    fig, axes = plt.subplots(1, len(worlds), figsize=(4.3 * len(worlds), 3.8), squeeze=False)
    for ax, world in zip(axes[0], worlds):
        group = runs[runs["world"] == world]
        episodes = int(group["episodes"].iloc[0])
        never = episodes + 60
        bins = np.append(np.arange(0, episodes + 1, 20), [never - 10, never + 10])
        row = table[table["world"] == world].iloc[0]
        for algorithm, style in ALGORITHM_STYLE.items():
            conv = convergence_or_never(group[group["algorithm"] == algorithm])
            conv = np.where(conv > episodes, never, conv)
            ax.hist(conv, bins=bins, histtype="step", linewidth=1.8, color=style["color"],
                    linestyle=style["linestyle"], label=style["label"])
            if not np.isnan(row[f"{algorithm}_median"]):
                ax.axvspan(row[f"{algorithm}_ci_low"], row[f"{algorithm}_ci_high"], color=style["color"], alpha=0.25)
            ax.axvline(paper[algorithm]["convergence_episode"], color=style["color"],
                       linestyle=style["linestyle"], linewidth=0.9)
        ax.set_xticks(list(range(0, episodes + 1, 100)) + [never])
        ax.set_xticklabels([str(t) for t in range(0, episodes + 1, 100)] + ["never"])
        ax.set_xlabel("convergence episode (METHOD.md #12)")
        ax.set_ylabel("runs")
        ax.set_title(world, fontsize=8.5)
        ax.legend(fontsize=7, loc="upper center")
    fig.suptitle("Convergence over the seeds (shaded: 95% interval of each median; thin lines: the "
                 "paper's single runs, 287 and 81)", fontsize=10)
    fig.tight_layout()
    return fig
