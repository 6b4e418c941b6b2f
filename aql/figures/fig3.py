"""Fig. 3: the 20 x 20 grid world, S, F and G, state indices on the bottom and right-hand side."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from ..gridworld import GridMap, shortest_path
from . import draw_grid


def plot_map(grid: GridMap, named_states=(394, 191, 67), show_path: bool = True):
    """The map, the states the paper names (circled, paper numbering) and a shortest safe path."""
    fig, ax = plt.subplots(figsize=(6.4, 6.4), layout="constrained")
    draw_grid(ax, grid)
    if show_path:
        path = shortest_path(grid)
        rows, cols = np.divmod(np.array(path), grid.width)
        ax.plot(cols, rows, color="#2e86c1", linewidth=1.5, alpha=0.8,
                label=f"a shortest fail-free path ({len(path) - 1} actions)")
    for number in [n for n in named_states if n <= grid.n_states]:
        row, col = grid.cell_of(number - 1)
        ax.plot(col, row, marker="o", markersize=11, markerfacecolor="none",
                markeredgecolor="#c0392b", markeredgewidth=1.4)
        ax.annotate(str(number), (col, row), xytext=(0, 9), textcoords="offset points",
                    ha="center", fontsize=7, color="#c0392b", weight="bold")
    ax.plot([], [], marker="o", linestyle="none", markerfacecolor="none",
            markeredgecolor="#c0392b", label="states the paper names")
    ax.set_title("Fig. 3 (reconstructed): 20 x 20 grid world having fail states", fontsize=10)
    ax.set_xlabel("state index (bottom row)")
    ax.yaxis.set_label_position("right")
    ax.set_ylabel("state index (right-hand column)")
    ax.legend(loc="upper left", bbox_to_anchor=(0, -0.07), fontsize=7, ncol=2, frameon=False)
    return fig
