"""The map against the paper's text: the constraints it sets (Fig. 3, Figs. 5 and 6), what the paper's
pairs decide about paths, which goals an episode can enter; and the map's identity for a sidecar."""

from __future__ import annotations

import hashlib
from pathlib import Path

import pandas as pd

from .. import paper
from ..config import PAPER_TRACKED_PAIRS
from ..paths import ROOT
from ..world import features
from ..world.grid import FAIL, FREE, GOAL, START, GridMap, reachable_states, shortest_path_length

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


def path_length_avoiding_pair(grid: GridMap, state: int, action: int) -> int | None:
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
        avoiding = path_length_avoiding_pair(grid, state, action) if pair in on_map else None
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
