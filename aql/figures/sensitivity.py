"""Beyond the paper: how the convergence episode moves with the map and with each open reading."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from . import ALGORITHM_STYLE


def plot_sensitivity(table: pd.DataFrame, paper: dict):
    """One panel per map: convergence episode (median, IQR bar) of each reading.

    ``table`` has columns map, reading, algorithm, seeds, converged,
    convergence_median, convergence_q1, convergence_q3; a reading in which
    no seed converged is drawn at the right edge as 'never'.
    """
    maps = list(dict.fromkeys(table["map"]))
    readings = list(dict.fromkeys(table["reading"]))
    fig, axes = plt.subplots(1, len(maps), figsize=(6.2 * len(maps), 0.5 * len(readings) + 1.8),
                             sharey=True, layout="constrained")
    axes = np.atleast_1d(axes)
    never = 570
    for ax, name in zip(axes, maps):
        rows = table[table["map"] == name]
        for y, reading in enumerate(readings):
            for algorithm, offset in (("ql", -0.15), ("aql", 0.15)):
                row = rows[(rows["reading"] == reading) & (rows["algorithm"] == algorithm)]
                if row.empty:
                    continue
                row = row.iloc[0]
                style = ALGORITHM_STYLE[algorithm]
                if row["converged"] == 0:
                    ax.plot(never, y + offset, marker="x", color=style["color"], markersize=7)
                    continue
                ax.errorbar(row["convergence_median"], y + offset,
                            xerr=[[row["convergence_median"] - row["convergence_q1"]],
                                  [row["convergence_q3"] - row["convergence_median"]]],
                            marker="o", color=style["color"], capsize=3, markersize=5,
                            linestyle="none")
                ax.annotate(f"{row['converged']}/{row['seeds']}", (row["convergence_q3"], y + offset),
                            xytext=(4, -3), textcoords="offset points", fontsize=6.5,
                            color=style["color"])
        for algorithm in ("ql", "aql"):
            ax.axvline(paper[algorithm]["convergence_episode"], color=ALGORITHM_STYLE[algorithm]["color"],
                       linestyle=ALGORITHM_STYLE[algorithm]["linestyle"], linewidth=1, alpha=0.7)
        ax.axvline(535, color="#999999", linewidth=0.5)
        ax.set_xlim(0, never + 25)
        ax.set_xticks([0, 100, 200, 300, 400, 500, never], ["0", "100", "200", "300", "400", "500", "never"])
        ax.set_yticks(range(len(readings)), readings, fontsize=8)
        ax.set_title(name, fontsize=10)
        ax.set_xlabel("convergence episode")
        ax.grid(axis="x", alpha=0.3)
    axes[0].invert_yaxis()  # shared: the first reading on top
    handles = [plt.Line2D([], [], marker="o", color=ALGORITHM_STYLE[a]["color"], linestyle="none",
                          label=ALGORITHM_STYLE[a]["label"]) for a in ("ql", "aql")]
    handles += [plt.Line2D([], [], color=ALGORITHM_STYLE[a]["color"], linestyle=ALGORITHM_STYLE[a]["linestyle"],
                           label=f"paper, {ALGORITHM_STYLE[a]['label']} ({paper[a]['convergence_episode']})")
                for a in ("ql", "aql")]
    handles.append(plt.Line2D([], [], marker="x", color="#555555", linestyle="none", label="no seed converged"))
    fig.legend(handles=handles, loc="outside lower center", ncol=5, fontsize=7.5, frameon=False)
    fig.suptitle("Beyond the paper: the convergence episode under each reading of the open questions\n"
                 "(median and interquartile range over seeds; n/N: seeds whose greedy run converged to a path)",
                 fontsize=10)
    return fig
