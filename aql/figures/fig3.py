"""Fig. 3: the 20 x 20 grid world, S, F and G, state indices on the bottom and right-hand side.

:func:`map_checks` holds a map to the constraints the paper's text sets,
:func:`map_identity` names the map file for a sidecar without a machine's
paths, :func:`plot_map` draws it.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from ..analysis.convergence import PAPER
from ..world.grid import FAIL, FREE, GOAL, START, GridMap, reachable_states, shortest_path, shortest_path_length
from ..paths import ROOT
from . import draw_grid

PAPER_SIZE = (20, 20)
PAPER_GOALS = 4
PAPER_SHORTEST = PAPER["aql"]["final_greedy_steps"]  # the accelerated algorithm's final path (Fig. 6)


def map_identity(map_path: str | Path, grid: GridMap) -> dict:
    """``{"map": ..., "map_sha256": ...}`` for a sidecar: the path relative to the repository when
    the file is inside it (else the file name alone), and the first 12 hex digits of the sha256 of
    :meth:`GridMap.to_text` (the cells, comments left out)."""
    path = Path(map_path).resolve()
    try:
        name = path.relative_to(ROOT.resolve()).as_posix()
    except ValueError:
        name = path.name
    return {"map": name, "map_sha256": hashlib.sha256(grid.to_text().encode("utf-8")).hexdigest()[:12]}


def map_checks(grid: GridMap) -> pd.DataFrame:
    """One row per constraint the text sets on the map: what this map has, what the paper says,
    and whether it holds (states in the paper's numbering)."""
    reachable = reachable_states(grid)

    def kind_of(state):
        return grid.kind(state - 1) if state <= grid.n_states else "not on this map"

    def neighbours(state):
        row, col = grid.cell_of(state - 1)
        cells = [(row, col + 1), (row, col - 1), (row - 1, col), (row + 1, col)]
        return [grid.state_of(r, c) + 1 for r, c in cells if 0 <= r < grid.height and 0 <= c < grid.width]

    def ordinary(state):
        return kind_of(state) == FREE and bool(reachable[state - 1])

    goals = [int(s) + 1 for s in grid.states_of_kind(GOAL)]
    starts = len(grid.states_of_kind(START))
    fails = len(grid.states_of_kind(FAIL))
    shortest = shortest_path_length(grid)
    near_goal = 394 <= grid.n_states and any(kind_of(n) == GOAL for n in neighbours(394))
    rows = [
        ("size", f"{grid.height} x {grid.width}", f"{PAPER_SIZE[0]} x {PAPER_SIZE[1]}",
         (grid.height, grid.width) == PAPER_SIZE),
        ("start states", str(starts), "1", starts == 1),
        ("goal states", f"{len(goals)}: {goals}", str(PAPER_GOALS), len(goals) == PAPER_GOALS),
        ("fail states", str(fails), "some", fails > 0),
        ("shortest fail-free path", "none" if shortest is None else f"{shortest} actions",
         f"{PAPER_SHORTEST} actions (Fig. 6)", shortest == PAPER_SHORTEST),
    ]
    for state, paper, ok in (
        (394, "near a goal (Fig. 5a)", ordinary(394) and near_goal),
        (191, "ordinary cell (Fig. 5b)", ordinary(191)),
        (67, "ordinary cell (Fig. 5b)", ordinary(67)),
    ):
        this = repr(kind_of(state))
        if state <= grid.n_states:
            this += f", reachable: {bool(reachable[state - 1])}"
            if state == 394:
                this += f", next to a goal: {near_goal}"
        rows.append((f"state {state}", this, paper, bool(ok)))
    return pd.DataFrame(rows, columns=["constraint", "this map", "the paper", "holds"])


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
