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

from .. import paper
from ..config import PAPER_TRACKED_PAIRS
from ..world import features
from ..world.grid import (FAIL, FREE, GOAL, START, GridMap, reachable_states, row_label, shortest_path,
                          shortest_path_length, wall_cells)
from ..paths import ROOT
from . import draw_grid

PAPER_SIZE = (paper.GRID_HEIGHT, paper.GRID_WIDTH)
PAPER_GOALS = paper.N_GOALS
PAPER_SHORTEST = paper.OPTIMAL_PATH  # the accelerated algorithm's final path (Fig. 6)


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


def avoiding_path_length(grid: GridMap, state: int, action: int) -> int | None:
    """Fewest actions of a fail-free path from S into a goal that never takes the pair
    Q(state, action) (paper numbering), None if every such path takes it: a breadth-first
    search with the pair banned (:func:`aql.world.features.distance_from_start`)."""
    distance = features.distance_from_start(grid, frozenset([(state - 1, action - 1)]))
    goals = distance[grid.states_of_kind(GOAL)]
    goals = goals[goals >= 0]
    return int(goals.min()) if goals.size else None


def paper_pair_avoidance(grid: GridMap) -> pd.DataFrame:
    """Per pair the paper says Q-learning never visited (Q(394,1), Q(394,2), Q(191,4), Q(67,1)):
    the fewest actions of a fail-free path from S into a goal that never takes it.

    Columns: ``pair``, ``state``, ``action`` (paper numbering), ``on_map`` (the pair exists:
    its move stays on the grid), ``avoiding_path_length`` (None if every path into a goal
    takes the pair), ``shortest_path_length`` (with the pair allowed) and
    ``unavoidable_up_to``: every fail-free path into a goal of at most this many actions takes
    the pair (``avoiding_path_length - 1``; None when no path avoids it, so every path takes it).
    Uses :func:`aql.world.features.distance_from_start` with the pair banned.
    """
    on_map = set(features.paper_pairs_on_map(grid))
    shortest = shortest_path_length(grid)
    rows = []
    for state, action in PAPER_TRACKED_PAIRS:
        pair = (state - 1, action - 1)
        avoiding = avoiding_path_length(grid, state, action) if pair in on_map else None
        rows.append({
            "pair": f"Q({state},{action})", "state": state, "action": action,
            "on_map": pair in on_map,
            "avoiding_path_length": avoiding,
            "shortest_path_length": shortest,
            "unavoidable_up_to": None if avoiding is None else avoiding - 1,
        })
    table = pd.DataFrame(rows)
    return table.astype({"avoiding_path_length": "Int64", "unavoidable_up_to": "Int64"})


def enterable_goal_states(grid: GridMap) -> list[int]:
    """The goals an episode can enter (paper numbering): a neighbour of theirs is a '.' or S cell
    reachable from S (the goals :func:`aql.world.features.enterable_goals` counts)."""
    seen = features.reachable(grid)
    kinds = grid.cells.ravel()
    found = [int(g) + 1 for g in grid.states_of_kind(GOAL)
             if any(seen[n] and kinds[n] in (FREE, START) for n in features.neighbours(grid, int(g)))]
    assert len(found) == features.enterable_goals(grid)
    return found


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
