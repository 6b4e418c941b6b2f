"""Plotting helpers, one module per figure of the paper; the shared look lives here.

Each ``figN`` module has one ``plot_*`` function that takes computed data
and returns a matplotlib figure, so a figure can be restyled without
rerunning its experiment. Q-learning is drawn solid and the accelerated
algorithm dotted, as in the paper.
"""

from __future__ import annotations

import numpy as np
from matplotlib.colors import ListedColormap

from ..world.grid import FAIL, FREE, GOAL, START, GridMap

ALGORITHM_STYLE = {
    "ql": {"label": "Q-learning", "color": "#1f4e99", "linestyle": "-"},
    "aql": {"label": "accelerated Q-learning", "color": "#c0392b", "linestyle": ":"},
}
CELL_COLORS = {FREE: "#ffffff", START: "#8fd18f", GOAL: "#f4d03f", FAIL: "#4a4a4a"}
CELL_TEXT = {START: "S", GOAL: "G", FAIL: "F"}


def draw_grid(ax, grid: GridMap, letters: bool = True, index_labels: bool = True) -> None:
    """The map on ``ax`` with cell (row, col) centred at (col, row), row 0 at the bottom.

    With ``index_labels``, state indices along the bottom (1..width) and the
    right-hand side (width, 2*width, ...), as the paper's Fig. 3 labels them.
    """
    kinds = list(CELL_COLORS)
    codes = np.vectorize(kinds.index)(grid.cells)
    ax.imshow(codes, origin="lower", cmap=ListedColormap([CELL_COLORS[k] for k in kinds]),
              vmin=0, vmax=len(kinds) - 1, interpolation="nearest")
    ax.set_xticks(np.arange(-0.5, grid.width), minor=True)
    ax.set_yticks(np.arange(-0.5, grid.height), minor=True)
    ax.grid(which="minor", color="#b0b0b0", linewidth=0.5)
    ax.tick_params(which="minor", length=0)
    if letters:
        for (row, col), kind in np.ndenumerate(grid.cells):
            if kind in CELL_TEXT:
                ax.text(col, row, CELL_TEXT[kind], ha="center", va="center", fontsize=7,
                        color="white" if kind == FAIL else "black")
    if index_labels:
        ax.set_xticks(np.arange(grid.width))
        ax.set_xticklabels([str(c + 1) for c in range(grid.width)], fontsize=6)
        ax.yaxis.tick_right()
        ax.set_yticks(np.arange(grid.height))
        ax.set_yticklabels([str((r + 1) * grid.width) for r in range(grid.height)], fontsize=6)
    else:
        ax.set_xticks([])
        ax.set_yticks([])
    ax.set_xlim(-0.5, grid.width - 0.5)
    ax.set_ylim(-0.5, grid.height - 0.5)
