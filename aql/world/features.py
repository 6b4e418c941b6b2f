"""Facts about a map, each a small function of a :class:`~aql.world.grid.GridMap`.

They describe a map by what might decide whether the accelerated algorithm
beats Q-learning on it: how many fail cells there are and how close they lie
to the shortest paths, how many shortest paths there are, whether a walk can
reach a goal without the four state-action pairs the paper says Q-learning
"never visited", and so on. :func:`map_features` collects them in one dict
(stable key order; values are ints, bools, strings, or None where a
definition says so). The functions that rest on the breadth-first searches
from S and from the goals take an optional ``d`` (:class:`Distances`), so that
:func:`map_features` runs each search once; without it they run their own.

Conventions, as in :mod:`aql.world.grid`: states are 0-based in code and in
the paper's numbering (1-based) wherever a feature names one; a path is a
sequence of moves East, West, South, North that stays on the grid; a path is
*fail-free* when it enters no fail cell; an episode ends on entering a goal
or a fail cell, so a path passes only through cells that are neither F nor G
(it may end in one). "Neighbour" means one of the up to four cells one move
away.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .. import paper
from ..config import PAPER_TRACKED_PAIRS
from .grid import (
    ACTION_MOVES,
    FAIL,
    FREE,
    GOAL,
    START,
    GridMap,
    breadth_first,
    distance_to_goal,
    paper_state,
    path_neighbours,
)
from .grid import shortest_path_length  # noqa: F401  (the feature of that name is the grid's)

# A wall is a 4-connected group of fail cells with at least this many cells.
WALL_MIN_CELLS = 4
PAPER_QL_PATH_LENGTH = paper.QL_FINAL_STEPS  # Q-learning's final greedy path in the paper


def neighbours(grid: GridMap, state: int) -> list[int]:
    """The 0-based states one move (East, West, South, North, in that order) from ``state``."""
    row, col = grid.cell_of(state)
    found = []
    for d_row, d_col in ACTION_MOVES:
        r, c = row + d_row, col + d_col
        if 0 <= r < grid.height and 0 <= c < grid.width:
            found.append(grid.state_of(r, c))
    return found


def start_index(grid: GridMap) -> int:
    """The 0-based state of the start cell S (the first one, in state order)."""
    return int(grid.states_of_kind(START)[0])


def distance_from_start(grid: GridMap, banned_pairs: frozenset = frozenset()) -> np.ndarray:
    """Fewest actions from S into each 0-based state along a path an episode can take (-1: none).

    :func:`~aql.world.grid.breadth_first` from S; a path passes only through
    cells that are neither F nor G, so a fail or goal cell gets a distance (it
    can be entered) but nothing beyond it is reached through it. ``banned_pairs`` holds 0-based
    (state, action) pairs the path may never take. The states with a distance
    are those of :func:`aql.world.grid.reachable_states`.
    """
    moves = path_neighbours(grid, True, banned_pairs)
    search = breadth_first(grid.n_states, [start_index(grid)], moves)
    return np.array(search.distance, dtype=np.int64)


def distance_into_goal(grid: GridMap) -> np.ndarray:
    """Fewest actions from each 0-based state into a goal, entering no fail cell (-1: none;
    0: a goal): :func:`aql.world.grid.distance_to_goal`, under this module's name."""
    return distance_to_goal(grid)


class Distances(NamedTuple):
    """The breadth-first searches most features share, computed once by :func:`distances`."""

    from_start: np.ndarray
    """:func:`distance_from_start` of every 0-based state."""
    into_goal: np.ndarray
    """:func:`distance_into_goal` of every 0-based state."""
    length: int | None
    """Fewest actions of a fail-free path from S into a goal, None if no goal is reachable."""


def _nearest_goal_distance(grid: GridMap, from_start: np.ndarray) -> int | None:
    """The smallest distance from S (``from_start``) of a goal, None if no goal has one."""
    goals = from_start[grid.states_of_kind(GOAL)]
    goals = goals[goals >= 0]
    return int(goals.min()) if goals.size else None


def distances(grid: GridMap) -> Distances:
    """Both searches of a map and the shortest path length they give."""
    from_start = distance_from_start(grid)
    return Distances(from_start, distance_into_goal(grid),
                     _nearest_goal_distance(grid, from_start))


def reachable(grid: GridMap, d: Distances | None = None) -> np.ndarray:
    """Per 0-based state: an episode can visit it (reached from S through cells that are neither
    F nor G; terminal cells included), as :func:`aql.world.grid.reachable_states`."""
    from_start = distance_from_start(grid) if d is None else d.from_start
    return from_start >= 0


def fail_cells(grid: GridMap) -> int:
    """How many cells are fail cells F."""
    return int((grid.cells == FAIL).sum())


def free_cells(grid: GridMap) -> int:
    """How many cells are free '.' (neither S, G nor F)."""
    return int((grid.cells == FREE).sum())


def reachable_cells(grid: GridMap, d: Distances | None = None) -> int:
    """How many non-terminal cells ('.' or S) an episode can visit, S included."""
    kinds = grid.cells.ravel()
    return int((reachable(grid, d) & ((kinds == FREE) | (kinds == START))).sum())


def reachable_fail_cells(grid: GridMap, d: Distances | None = None) -> int:
    """How many fail cells an episode can enter: a neighbour of theirs is reachable from S
    through cells that are neither F nor G."""
    return int((reachable(grid, d) & (grid.cells.ravel() == FAIL)).sum())


def nearest_goals(grid: GridMap, d: Distances | None = None) -> list[int]:
    """The 0-based goal states at the shortest fail-free distance from S (empty if none is
    reachable)."""
    d = distances(grid) if d is None else d
    if d.length is None:
        return []
    return [int(g) for g in grid.states_of_kind(GOAL) if d.from_start[g] == d.length]


def detour(grid: GridMap, d: Distances | None = None) -> int | None:
    """How many actions the fail cells add on the way to the goal a shortest path reaches:
    the shortest path length minus the Manhattan distance from S to the nearest goals (the
    goals at that length; the smallest Manhattan distance among them). None if no goal is
    reachable. Always even, since a path and the Manhattan distance to the same cell have
    the same parity on a grid.
    """
    d = distances(grid) if d is None else d
    goals = nearest_goals(grid, d)
    if not goals:
        return None
    s_row, s_col = grid.cell_of(start_index(grid))
    manhattan = min(abs(r - s_row) + abs(c - s_col) for r, c in map(grid.cell_of, goals))
    return d.length - manhattan


def paper_pairs_on_map(grid: GridMap) -> list[tuple[int, int]]:
    """The paper's four pairs Q(394,1), Q(394,2), Q(191,4), Q(67,1) (aql.config.PAPER_TRACKED_PAIRS)
    that exist on this map, as 0-based (state, action): the state is inside the grid and the
    action does not leave it. Only on a 20 x 20 map are they the paper's own cells."""
    pairs = []
    for state_number, action_number in PAPER_TRACKED_PAIRS:
        state, action = state_number - 1, action_number - 1
        if state >= grid.n_states:
            continue
        row, col = grid.cell_of(state)
        d_row, d_col = ACTION_MOVES[action]
        if 0 <= row + d_row < grid.height and 0 <= col + d_col < grid.width:
            pairs.append((state, action))
    return pairs


def avoiding_path_length(grid: GridMap) -> int | None:
    """Fewest actions of a fail-free path from S into any goal that never takes one of the
    paper's four pairs Q(394,1), Q(394,2), Q(191,4), Q(67,1) (those of them that exist on the
    map, :func:`paper_pairs_on_map`); None if every path into a goal takes one.

    The paper says Q-learning "never visited" those pairs and ended on a 35-action path: on
    the paper's map such a path existed if both statements hold of the final greedy path.
    """
    banned = frozenset(paper_pairs_on_map(grid))
    return _nearest_goal_distance(grid, distance_from_start(grid, banned))


def avoids_paper_pairs_within_35(grid: GridMap, length: int | None = None) -> bool:
    """Whether :func:`avoiding_path_length` exists and is at most 35, the length of Q-learning's
    final path in the paper (``length``: that value if already known)."""
    length = avoiding_path_length(grid) if length is None else length
    return length is not None and length <= PAPER_QL_PATH_LENGTH


def enterable_goals(grid: GridMap, d: Distances | None = None) -> int:
    """How many goals an episode can enter: goals with a neighbour that is reachable from S
    through cells that are neither F nor G (that neighbour is then '.' or S)."""
    seen = reachable(grid, d)
    kinds = grid.cells.ravel()
    count = 0
    for goal in grid.states_of_kind(GOAL):
        if any(seen[n] and kinds[n] in (FREE, START) for n in neighbours(grid, int(goal))):
            count += 1
    return count


def route_mask(grid: GridMap, d: Distances | None = None) -> np.ndarray:
    """Per 0-based state: on some shortest fail-free path from S into a goal, that is
    d_S(v) + d_goal(v) == shortest length, with d_S from :func:`distance_from_start` and
    d_goal from :func:`distance_into_goal`; S and the nearest goals included.
    All False if no goal is reachable."""
    d = distances(grid) if d is None else d
    if d.length is None:
        return np.zeros(grid.n_states, dtype=bool)
    return (d.from_start >= 0) & (d.into_goal >= 0) & (d.from_start + d.into_goal == d.length)


def route_cells(grid: GridMap, d: Distances | None = None) -> int:
    """How many cells lie on some shortest fail-free path from S into a goal
    (:func:`route_mask`)."""
    return int(route_mask(grid, d).sum())


def shortest_path_count(grid: GridMap, d: Distances | None = None) -> int:
    """How many distinct shortest fail-free paths lead from S into a goal (0 if none).

    Dynamic programming over the route cells in order of distance from S: S has
    one path; a route cell at distance k has the sum of the counts of its route
    neighbours at distance k - 1 that are not terminal; the answer sums the counts
    of the nearest goals. An exact Python int (it can be very large on open maps).
    """
    d = distances(grid) if d is None else d
    on_route = route_mask(grid, d).tolist()
    if d.length is None:
        return 0
    from_start = d.from_start.tolist()
    kinds = grid.cells.ravel().tolist()
    count = {start_index(grid): 1}
    for state in sorted(np.flatnonzero(d.from_start >= 0).tolist(), key=from_start.__getitem__):
        if not on_route[state] or from_start[state] == 0:
            continue
        count[state] = sum(
            count.get(n, 0) for n in neighbours(grid, state)
            if on_route[n] and from_start[n] == from_start[state] - 1
            and kinds[n] not in (FAIL, GOAL)
        )
    return sum(count[g] for g in nearest_goals(grid, d))


def fail_next_to_route(grid: GridMap, d: Distances | None = None) -> int:
    """How many fail cells have a neighbour on some shortest fail-free path (:func:`route_mask`)."""
    on_route = route_mask(grid, d)
    return sum(1 for f in grid.states_of_kind(FAIL)
               if any(on_route[n] for n in neighbours(grid, int(f))))


def fail_components(grid: GridMap) -> list[list[int]]:
    """The 4-connected groups of fail cells, each a sorted list of 0-based states, in order of
    their first state (one :func:`~aql.world.grid.breadth_first` per group)."""
    kinds = grid.cells.ravel().tolist()

    def fail_neighbours(state: int) -> list[int]:
        return [n for n in neighbours(grid, state) if kinds[n] == FAIL]

    seen = [-1] * grid.n_states  # the distances of the searches so far: -1 in no group yet
    components = []
    for first in grid.states_of_kind(FAIL).tolist():
        if seen[first] < 0:
            search = breadth_first(grid.n_states, [first], fail_neighbours, distance=seen)
            components.append(sorted(search.order))
    return components


def walls(grid: GridMap) -> list[list[int]]:
    """The walls: 4-connected groups of fail cells with at least WALL_MIN_CELLS (4) cells.

    A straight wall with a gap is two groups, hence two walls, if both halves are long enough.
    """
    return [c for c in fail_components(grid) if len(c) >= WALL_MIN_CELLS]


def wall_count(grid: GridMap) -> int:
    """How many walls (:func:`walls`) the map has."""
    return len(walls(grid))


def wall_cells(grid: GridMap) -> int:
    """How many fail cells belong to a wall (:func:`walls`)."""
    return sum(len(w) for w in walls(grid))


def route_rectangle(grid: GridMap, d: Distances | None = None) -> tuple[int, int, int, int]:
    """(lowest row, highest row, leftmost column, rightmost column), 0-based, of the smallest
    rectangle holding S and the nearest goals (:func:`nearest_goals`; all goals if none is
    reachable)."""
    goals = nearest_goals(grid, d) or [int(g) for g in grid.states_of_kind(GOAL)]
    cells = [grid.cell_of(s) for s in [start_index(grid), *goals]]
    rows = [r for r, _ in cells]
    cols = [c for _, c in cells]
    return min(rows), max(rows), min(cols), max(cols)


def walls_across_route(grid: GridMap, d: Distances | None = None) -> int:
    """How many walls (:func:`walls`) have a cell inside :func:`route_rectangle`, the rectangle
    spanned by S and the nearest goals (edges included)."""
    low, high, left, right = route_rectangle(grid, d)
    count = 0
    for wall in walls(grid):
        if any(low <= r <= high and left <= c <= right for r, c in map(grid.cell_of, wall)):
            count += 1
    return count


def start_state(grid: GridMap) -> int:
    """The start state S in the paper's numbering (1-based)."""
    return paper_state(start_index(grid))


def goal_states(grid: GridMap) -> str:
    """The goal states in the paper's numbering, ascending, separated by blanks
    ("395 396 397 398")."""
    return " ".join(str(paper_state(g)) for g in grid.states_of_kind(GOAL))


def pairs_updatable(grid: GridMap, d: Distances | None = None) -> str:
    """Which of the paper's four pairs an episode can take at all, as "STATE:ACTION" in the
    paper's numbering separated by blanks ("none" if no one): the pair exists on the map
    (:func:`paper_pairs_on_map`) and its state is '.' or S and reachable from S through cells
    that are neither F nor G."""
    seen = reachable(grid, d)
    kinds = grid.cells.ravel()
    taken = [f"{paper_state(s)}:{a + 1}" for s, a in paper_pairs_on_map(grid)
             if seen[s] and kinds[s] in (FREE, START)]
    return " ".join(taken) if taken else "none"


def map_features(grid: GridMap) -> dict:
    """Every feature of this module by name, in a fixed order (see each function's docstring).

    shortest_path_length, detour and avoiding_path_length are None when there is no such
    path (a map read by :func:`aql.world.grid.parse_map` always has a shortest path).
    """
    d = distances(grid)
    avoiding = avoiding_path_length(grid)
    return {
        "start_state": start_state(grid),
        "goal_states": goal_states(grid),
        "height": int(grid.height),
        "width": int(grid.width),
        "fail_cells": fail_cells(grid),
        "free_cells": free_cells(grid),
        "reachable_cells": reachable_cells(grid, d),
        "reachable_fail_cells": reachable_fail_cells(grid, d),
        "shortest_path_length": d.length,
        "detour": detour(grid, d),
        "avoiding_path_length": avoiding,
        "avoids_paper_pairs_within_35": avoids_paper_pairs_within_35(grid, avoiding),
        "enterable_goals": enterable_goals(grid, d),
        "route_cells": route_cells(grid, d),
        "shortest_path_count": shortest_path_count(grid, d),
        "fail_next_to_route": fail_next_to_route(grid, d),
        "wall_count": wall_count(grid),
        "wall_cells": wall_cells(grid),
        "walls_across_route": walls_across_route(grid, d),
        "pairs_updatable": pairs_updatable(grid, d),
    }
