"""Fig. 3: the 20 x 20 grid world, S, F and G, state indices on the bottom and right-hand side.

:func:`plot_map` draws the map and :func:`map_alt_text` says what it draws; the map's checks
against the text are :mod:`aql.analysis.map_checks`'s.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from ..world.grid import FAIL, FREE, GOAL, START, GridMap, row_label, shortest_path, shortest_path_length, wall_cells
from . import draw_grid


def _runs(values: list[int]) -> str:
    """'1-7, 9-16' for sorted 0-based columns, written 1-based."""
    runs, start = [], None
    for i, v in enumerate(values):
        if start is None:
            start = v
        if i + 1 == len(values) or values[i + 1] != v + 1:
            runs.append(f"{start + 1}" if start == v else f"{start + 1}-{v + 1}")
            start = None
    return ", ".join(runs)


def wall_description(grid: GridMap) -> list[str]:
    """One phrase per row holding wall cells (:func:`aql.world.grid.wall_cells`), bottom first:
    'row 5, columns 1-7, 9-16' (1-based rows and columns)."""
    walls = wall_cells(grid).reshape(grid.height, grid.width)
    return [f"{row_label(row)}, columns {_runs(list(np.flatnonzero(walls[row])))}"
            for row in range(grid.height) if walls[row].any()]


def map_alt_text(grid: GridMap, named_states=(394, 191, 67)) -> str:
    """What :func:`plot_map` draws, in words, from the map itself."""
    start = int(grid.states_of_kind(START)[0])
    goals = [int(g) + 1 for g in grid.states_of_kind(GOAL)]
    n_fail = len(grid.states_of_kind(FAIL))
    n_wall = int(wall_cells(grid).sum())
    shortest = shortest_path_length(grid)
    walls = wall_description(grid)
    row, col = grid.cell_of(start)
    text = (f"The {grid.height} x {grid.width} grid world, state indices along the bottom and the right-hand "
            f"side. S is state {start + 1} ({row_label(row)}, column {col + 1}); the goals are states "
            f"{', '.join(map(str, goals))}; {n_fail} fail cells")
    if walls:
        text += (f", {n_wall} of them in walls of fail cells ({'; '.join(walls)}) and {n_fail - n_wall} "
                 "single ones")
    text += "."
    if shortest is not None:
        text += f" A shortest fail-free path from S to a goal, {shortest} actions, is drawn as a blue line."
    shown = [n for n in named_states if n <= grid.n_states]
    if shown:
        text += f" The states the paper names, {', '.join(map(str, shown))}, are circled in red."
    return text


def plot_map(grid: GridMap, named_states=(394, 191, 67), show_path: bool = True):
    """The map, the states the paper names (circled, paper numbering) and a shortest safe path."""
    fig, ax = plt.subplots(figsize=(6.4, 6.4), layout="constrained")
    draw_grid(ax, grid)
    on_path = set()
    if show_path:
        path = shortest_path(grid)
        on_path = set(path)
        rows, cols = np.divmod(np.array(path), grid.width)
        ax.plot(cols, rows, color="#2e86c1", linewidth=1.5, alpha=0.8,
                label=f"a shortest fail-free path ({len(path) - 1} actions)")
    # each label in a neighbouring free cell, off the path where one is (above, below, left, right)
    sides = (((1, 0), (0, 10), "center"), ((-1, 0), (0, -12), "center"), ((0, -1), (-10, -3), "right"),
             ((0, 1), (10, -3), "left"))
    for number in [n for n in named_states if n <= grid.n_states]:
        row, col = grid.cell_of(number - 1)
        free = [(offset, ha, (row + dr, col + dc)) for (dr, dc), offset, ha in sides
                if 0 <= row + dr < grid.height and 0 <= col + dc < grid.width
                and grid.cells[row + dr, col + dc] == FREE]
        clear = [s for s in free if grid.state_of(*s[2]) not in on_path]
        offset, ha, _ = (clear or free or [(sides[0][1], "center", None)])[0]
        ax.plot(col, row, marker="o", markersize=11, markerfacecolor="none",
                markeredgecolor="#c0392b", markeredgewidth=1.4)
        ax.annotate(str(number), (col, row), xytext=offset, textcoords="offset points",
                    ha=ha, va="center", fontsize=7, color="#c0392b", weight="bold",
                    bbox=dict(boxstyle="round,pad=0.1", facecolor="white", edgecolor="none", alpha=0.8))
    ax.plot([], [], marker="o", linestyle="none", markerfacecolor="none",
            markeredgecolor="#c0392b", label="states the paper names")
    ax.set_title("Fig. 3 (reconstructed): 20 x 20 grid world having fail states", fontsize=10)
    ax.set_xlabel("state index (bottom row)")
    ax.yaxis.set_label_position("right")
    ax.set_ylabel("state index (right-hand column)")
    ax.legend(loc="upper left", bbox_to_anchor=(0, -0.07), fontsize=7, ncol=2, frameon=False)
    return fig
