"""The one breadth-first search (aql.world.grid.breadth_first) and the searches built on it,
on tiny maps whose numbers are worked out by hand. Maps are drawn top row first; states are
0-based, counted from the bottom-left cell, left to right, rows upward."""

from __future__ import annotations

import numpy as np
import pytest

from aql.analysis.gymnasium_envs import intended_distance_to_goal
from aql.world import features
from aql.world.grid import (EAST, GridMap, breadth_first, distance_to_goal, reachable_states,
                            shortest_path, shortest_path_length)
from aql.world.transitions import build_world, shortest_world_path


def drawn(text: str) -> GridMap:
    """A map as drawn (top row first), not checked: it may have no reachable goal."""
    rows = text.split()
    return GridMap(np.array([list(row) for row in rows[::-1]], dtype="<U1"), "<drawn>")


# --- the search itself, on adjacency lists ----------------------------------------------------

# 0 -> 1, 2; 1 -> 3; 2 -> 3; 4 -> 0 (nothing leads to 4)
GRAPH = [[1, 2], [3], [3], [], [0]]


@pytest.mark.parametrize("sources, distance, parent_of_3, order", [
    ([0], [0, 1, 1, 2, -1], 1, [0, 1, 2, 3]),    # 1 and 2 tie for 3: 1 is taken first
    ([2], [-1, -1, 0, 1, -1], 2, [2, 3]),        # 0, 1 and 4 are never reached
    ([2, 4], [1, 2, 0, 1, 0], 2, [2, 4, 3, 0, 1]),
    ([4, 2], [1, 2, 0, 1, 0], 2, [4, 2, 0, 3, 1]),  # the sources' order decides the visits'
    ([0, 0], [0, 1, 1, 2, -1], 1, [0, 1, 2, 3]),  # a source given twice counts once
])
def test_distances_parents_and_order(sources, distance, parent_of_3, order):
    search = breadth_first(5, sources, GRAPH.__getitem__)
    assert search.distance == distance
    assert search.parent[3] == parent_of_3
    assert search.order == order
    assert search.reached == -1
    assert all(s not in search.parent for s in sources)


@pytest.mark.parametrize("targets, reached, path", [
    ({3}, 3, [0, 1, 3]),
    ({2, 3}, 2, [0, 2]),  # the first target taken from the queue
    ({0}, 0, [0]),        # a source is a target too
    ({4}, -1, None),      # never reached: the search runs to its end
])
def test_targets_stop_the_search(targets, reached, path):
    search = breadth_first(5, [0], GRAPH.__getitem__, targets)
    assert search.reached == reached
    if path is not None:
        assert search.path_to(reached) == path


def test_a_search_continues_an_earlier_one():
    seen = breadth_first(5, [0], GRAPH.__getitem__).distance
    later = breadth_first(5, [4, 1], GRAPH.__getitem__, distance=seen)
    assert later.order == [4]  # 1 and everything 4 leads to were reached before
    assert seen == [0, 1, 1, 2, 0]


# --- on maps ------------------------------------------------------------------------------------

OPEN = """
..G
...
S..
"""
OPEN_REVERSED = """
..S
...
G..
"""
FAIL_IN_THE_MIDDLE = """
S.G
.F.
...
"""
BLOCKED = "S.F.G"
TWO_ROWS = """
...
S.G
"""


@pytest.mark.parametrize("text, to_goal, reachable, path", [
    # every tie goes East before West before South before North
    (OPEN, [4, 3, 2, 3, 2, 1, 2, 1, 0], [True] * 9, [0, 1, 2, 5, 8]),
    (OPEN_REVERSED, [0, 1, 2, 1, 2, 3, 2, 3, 4], [True] * 9, [8, 7, 6, 3, 0]),
    # the fail cell 4 is entered (reachable) but never passed through
    (FAIL_IN_THE_MIDDLE, [4, 3, 2, 3, -1, 1, 2, 1, 0], [True] * 9, [6, 7, 8]),
    # no goal behind the fail cell: S and 1 have no distance, the goal's neighbour 3 has
    (BLOCKED, [-1, -1, -1, 1, 0], [True, True, True, False, False], None),
    (TWO_ROWS, [2, 1, 0, 3, 2, 1], [True] * 6, [0, 1, 2]),
])
def test_searches_on_drawn_maps(text, to_goal, reachable, path):
    grid = drawn(text)
    assert distance_to_goal(grid).tolist() == to_goal
    assert features.distance_into_goal(grid).tolist() == to_goal
    assert reachable_states(grid).tolist() == reachable
    assert shortest_path(grid) == path
    assert shortest_path_length(grid) == (None if path is None else len(path) - 1)
    assert features.shortest_path_length is shortest_path_length  # one name, one meaning


@pytest.mark.parametrize("text, banned, from_start", [
    (TWO_ROWS, frozenset(), [0, 1, 2, 1, 2, 3]),  # the goal 2 is entered, not passed through
    (TWO_ROWS, frozenset({(1, EAST)}), [0, 1, 4, 1, 2, 3]),  # round by 4, 5
    ("S..G", frozenset({(1, EAST)}), [0, 1, -1, -1]),
    ("S..G", frozenset({(0, EAST), (3, EAST)}), [0, -1, -1, -1]),  # (3, East) leaves the grid
])
def test_distance_from_start_with_banned_pairs(text, banned, from_start):
    assert features.distance_from_start(drawn(text), banned).tolist() == from_start


@pytest.mark.parametrize("text, components", [
    ("FF.\n..F\nF.F", [[0], [2, 5], [6, 7]]),
    ("...\n.S.\n..G", []),
    ("FFF\nF.F\nFFF", [[0, 1, 2, 3, 5, 6, 7, 8]]),
])
def test_fail_components(text, components):
    assert features.fail_components(drawn(text)) == components


def test_world_searches_count_actions_into_the_goal():
    """On the world's table a goal is one action past the states next to it, and a fail or goal
    state, which a move can leave, has a distance too: intended_distance_to_goal is not
    grid.distance_to_goal."""
    world = build_world(drawn(FAIL_IN_THE_MIDDLE))
    assert shortest_world_path(world) == 2
    assert intended_distance_to_goal(world).tolist() == [4, 3, 2, 3, 2, 1, 2, 1, 2]
    assert shortest_world_path(build_world(drawn(BLOCKED))) == -1
    assert intended_distance_to_goal(build_world(drawn(BLOCKED))).tolist() == [-1, -1, 2, 1, 2]
