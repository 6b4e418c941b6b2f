"""The grid world: the paper map, numbering, transition table, the Gymnasium-style env, map errors."""

from __future__ import annotations

import re
from collections import deque

import numpy as np
import pytest

import aql
from aql import MapError, build_world, load_map, parse_map
from aql.world.grid import (
    EAST,
    NORTH,
    SOUTH,
    WEST,
    action_index,
    paper_action,
    paper_state,
    shortest_path_length,
    state_index,
)
from aql.paths import PAPER_MAP


@pytest.fixture(scope="module")
def paper():
    return load_map()


def paper_cell(grid, n):
    """Kind of the paper's state n, computed here: row (n-1)//20 from the bottom, column (n-1)%20."""
    row, col = divmod(n - 1, 20)
    return str(grid.cells[row, col])


def file_rows(path):
    """The grid rows of a map file, top row first, read here without aql."""
    return [line.rstrip("\n") for line in open(path, encoding="utf-8")
            if line.strip() and not line.startswith("#")]


# --- the paper map -------------------------------------------------------------

def test_paper_map_shape_and_cells(paper):
    assert paper.cells.shape == (20, 20)
    assert (paper.height, paper.width, paper.n_states) == (20, 20, 400)
    assert set(np.unique(paper.cells)) <= set(".SGF")
    starts = [n for n in range(1, 401) if paper_cell(paper, n) == "S"]
    assert starts == [1]
    goals = [n for n in range(1, 401) if paper_cell(paper, n) == "G"]
    assert goals == [395, 396, 397, 398]
    assert paper_cell(paper, 394) == "."
    assert paper_cell(paper, 191) == "."
    assert paper_cell(paper, 67) == "."
    # 394 is next to goal 395: its East neighbour, in the same (top) row
    assert (394 - 1) // 20 == (395 - 1) // 20 == 19
    assert paper_cell(paper, 394 + 1) == "G"
    assert (paper.cells == "F").sum() > 0


def test_paper_map_file_orientation(paper):
    """The first grid line of the file is the top row (row 19 from the bottom)."""
    rows = file_rows(PAPER_MAP)
    assert len(rows) == 20 and all(len(r) == 20 for r in rows)
    assert rows[-1][0] == "S"  # bottom-left = state 1
    assert rows[0][14:18] == "GGGG"  # top row, columns 14..17 = states 395..398
    for r in range(20):
        assert "".join(paper.cells[19 - r]) == rows[r]


def test_paper_map_shortest_path_is_33(paper, shortest):
    assert shortest_path_length(paper) == 33
    assert shortest(PAPER_MAP.read_text()) == 33


def test_paper_map_shortest_path_own_bfs(paper):
    """A second, self-contained BFS over paper state numbers 1..400."""
    kind = {n: paper_cell(paper, n) for n in range(1, 401)}

    def neighbours(n):
        row, col = divmod(n - 1, 20)
        if col < 19:
            yield n + 1
        if col > 0:
            yield n - 1
        if row > 0:
            yield n - 20
        if row < 19:
            yield n + 20

    distance = {1: 0}
    queue = deque([1])
    found = None
    while queue:
        n = queue.popleft()
        if kind[n] == "G":
            found = distance[n]
            break
        for k in neighbours(n):
            if k not in distance and kind[k] != "F":
                distance[k] = distance[n] + 1
                queue.append(k)
    assert found == 33
    # the nearest goal is 395, via 394 (METHOD.md / the map's rationale)
    assert distance.get(394) == 32


def test_shortest_path_paper_map(paper):
    """aql.world.grid.shortest_path: a walk of 33 valid moves from S into a goal, no fail cell."""
    from aql.world.grid import shortest_path

    path = shortest_path(paper)
    assert len(path) == 34 and path[0] == 0 and paper_cell(paper, path[-1] + 1) == "G"
    for a, b in zip(path, path[1:]):
        (ra, ca), (rb, cb) = divmod(a, 20), divmod(b, 20)
        assert abs(ra - rb) + abs(ca - cb) == 1
        assert paper_cell(paper, b + 1) != "F"
    assert len(set(path)) == len(path)


def test_shortest_path_length_small_maps(shortest):
    for text in ["SG\n", "S.G\n", "S\n.\nG\n", "...\nSFG\n", "G.F\n.F.\nS..\n"]:
        assert shortest_path_length(parse_map(text)) == shortest(text)
    assert shortest_path_length(parse_map("...\nSFG\n")) == 4


# --- numbering -------------------------------------------------------------------

def test_state_numbering_round_trip():
    for n in (1, 2, 20, 21, 191, 394, 400):
        assert state_index(n) == n - 1
        assert paper_state(state_index(n)) == n
    for i in range(400):
        assert state_index(paper_state(i)) == i
    assert state_index(12, n_states=12) == 11


def test_action_numbering_round_trip():
    assert [action_index(a) for a in (1, 2, 3, 4)] == [EAST, WEST, SOUTH, NORTH] == [0, 1, 2, 3]
    for a in range(4):
        assert action_index(paper_action(a)) == a


@pytest.mark.parametrize("bad", [0, -1, 401])
def test_state_out_of_range(bad):
    with pytest.raises(ValueError):
        state_index(bad)


def test_state_out_of_range_small_map():
    with pytest.raises(ValueError):
        state_index(13, n_states=12)


@pytest.mark.parametrize("bad", [0, 5, -1])
def test_action_out_of_range(bad):
    with pytest.raises(ValueError):
        action_index(bad)


# --- build_world -------------------------------------------------------------------

def mask(*actions):
    m = np.zeros(4, dtype=bool)
    m[list(actions)] = True
    return m


def test_build_world_masks_3x4(tiny_grid):
    world = build_world(tiny_grid)  # 3 rows x 4 columns, state = row * 4 + col
    assert world.valid.shape == (12, 4) and world.next_state.shape == (12, 4, 1)
    corners = {
        0: mask(EAST, NORTH),  # bottom-left
        3: mask(WEST, NORTH),  # bottom-right
        8: mask(EAST, SOUTH),  # top-left
        11: mask(WEST, SOUTH),  # top-right
    }
    for s, expected in corners.items():
        assert np.array_equal(world.valid[s], expected), s
        assert world.valid[s].sum() == 2
    assert np.array_equal(world.valid[1], mask(EAST, WEST, NORTH))  # bottom edge
    assert np.array_equal(world.valid[4], mask(EAST, SOUTH, NORTH))  # left edge
    assert np.array_equal(world.valid[7], mask(WEST, SOUTH, NORTH))  # right edge
    assert np.array_equal(world.valid[9], mask(EAST, WEST, SOUTH))  # top edge
    assert world.valid[5].sum() == 4 and world.valid[6].sum() == 4  # interior


def test_build_world_paper_map_action_counts(paper):
    world = build_world(paper)
    counts = world.valid.sum(axis=1)
    for n in (1, 20, 381, 400):
        assert counts[n - 1] == 2
    assert np.array_equal(world.valid[0], mask(EAST, NORTH))  # state 1
    assert np.array_equal(world.valid[19], mask(WEST, NORTH))  # state 20
    assert np.array_equal(world.valid[380], mask(EAST, SOUTH))  # state 381
    assert np.array_equal(world.valid[399], mask(WEST, SOUTH))  # state 400
    assert counts[10 - 1] == 3 and counts[21 - 1] == 3 and counts[394 - 1] == 3
    assert counts[191 - 1] == 4
    # 4 corners with 2, 4*18 edge cells with 3, 18*18 interior cells with 4
    assert np.bincount(counts).tolist() == [0, 0, 4, 72, 324]


def test_build_world_next_state(tiny_grid, paper):
    world = build_world(tiny_grid)
    assert np.array_equal(world.intended(), world.next_state[:, :, 0])
    assert not world.stochastic and (world.n_outcomes == 1).all() and (world.cum_prob == 1.0).all()
    # interior cell 5 = (row 1, col 1): E 6, W 4, S 1, N 9
    assert world.intended()[5].tolist() == [6, 4, 1, 9]
    # corner 0: E 1, N 4; invalid moves stay put
    assert world.intended()[0, EAST] == 1 and world.intended()[0, NORTH] == 4
    assert world.intended()[0, WEST] == 0 and world.intended()[0, SOUTH] == 0
    # corner 11: W 10, S 7
    assert world.intended()[11, WEST] == 10 and world.intended()[11, SOUTH] == 7
    pw = build_world(paper)
    n = 191  # paper numbering: E n+1, W n-1, S n-20, N n+20
    assert (pw.intended()[n - 1] + 1).tolist() == [192, 190, 171, 211]
    assert pw.intended()[394 - 1, EAST] + 1 == 395


def test_build_world_rewards(tiny_grid, paper):
    """A move's reward and kind come from the cell it enters: +100 into G, -100 into F, else 0."""
    from aql.world.transitions import INTO_FAIL, INTO_GOAL, PLAIN

    for grid in (tiny_grid, paper):
        world = build_world(grid)
        flat = grid.cells.ravel()
        entered = flat[world.intended()]
        moved = world.valid
        expected_reward = np.where(moved & (entered == "G"), 100.0,
                                   np.where(moved & (entered == "F"), -100.0, 0.0))
        assert np.array_equal(world.reward[:, :, 0], expected_reward)
        expected_kind = np.where(moved & (entered == "G"), INTO_GOAL,
                                 np.where(moved & (entered == "F"), INTO_FAIL, PLAIN))
        assert np.array_equal(world.kind[:, :, 0], expected_kind)
        assert np.array_equal(world.is_goal, flat == "G")
        assert np.array_equal(world.is_fail, flat == "F")
    world = build_world(tiny_grid)
    assert world.start == 0
    # state 7 North enters the goal 11; state 1 North enters the fail cell 5
    assert world.reward[7, NORTH, 0] == 100.0 and world.kind[7, NORTH, 0] == INTO_GOAL
    assert world.reward[1, NORTH, 0] == -100.0 and world.kind[1, NORTH, 0] == INTO_FAIL
    assert build_world(paper).start == 0


# --- map errors ----------------------------------------------------------------------

def loads(tmp_path, text, name="bad.txt"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_parse_map_accepts_comments_and_trailing_blank():
    grid = parse_map("# c\n\n# d\nS.\n.G\n\n\n", "x")
    assert grid.cells.shape == (2, 2)
    assert grid.cells[0, 0] == "." and grid.cells[1, 0] == "S"  # top line is the top row
    assert grid.to_text() == "S.\n.G\n"


def test_error_ragged(tmp_path):
    path = loads(tmp_path, "# comment\nS..\n..\n..G\n")
    with pytest.raises(MapError, match=re.escape(f"{path}:3:") + ".*ragged"):
        load_map(path)
    with pytest.raises(MapError, match=r"^src\.txt:3: ragged"):
        parse_map("# comment\nS..\n..\n..G\n", "src.txt")


def test_error_unknown_character(tmp_path):
    text = "# one\n# two\nS.\n.X\n.G\n"
    path = loads(tmp_path, text)
    # line 4, column 2 of the file (comments count)
    with pytest.raises(MapError, match=re.escape(f"{path}:4:2:") + r".*unknown.*'X'"):
        load_map(path)
    with pytest.raises(MapError, match=r"^m:1:2: a blank inside a row"):
        parse_map("S .\n.G.\n", "m")


def test_map_accepts_a_byte_order_mark_trailing_blanks_and_indented_comments(tmp_path):
    plain = parse_map("S.\n.G\n", "m")
    path = tmp_path / "bom.txt"
    path.write_bytes("\ufeff# written by an editor\r\n   # an indented comment\r\nS.  \r\n.G\t\r\n".encode())
    loaded = load_map(path)
    assert np.array_equal(loaded.cells, plain.cells)


def test_inline_comment_is_named_as_such():
    with pytest.raises(MapError, match=r"^m:2:5: a comment after a row of cells"):
        parse_map("S..\n.G. # the goal row\n", "m")


def test_error_blank_line_inside_grid():
    with pytest.raises(MapError, match=r"^m:2: blank line"):
        parse_map("S.\n\n.G\n", "m")


def test_error_no_start(tmp_path):
    path = loads(tmp_path, "..\n.G\n")
    with pytest.raises(MapError, match=re.escape(str(path)) + r".*no start"):
        load_map(path)


def test_error_two_starts(tmp_path):
    path = loads(tmp_path, "# c\nS.\n.G\nS.\n")
    # the two S sit on file lines 2 and 4, column 1
    with pytest.raises(MapError, match=re.escape(str(path)) + r": 2 start cells") as info:
        load_map(path)
    assert "line 2, column 1" in str(info.value) and "line 4, column 1" in str(info.value)


def test_error_no_goal(tmp_path):
    path = loads(tmp_path, "S.\n..\n")
    with pytest.raises(MapError, match=re.escape(str(path)) + r".*no goal"):
        load_map(path)


def test_error_goal_unreachable(tmp_path):
    path = loads(tmp_path, "# walled\n..FG\n.F.F\nS...\n")
    with pytest.raises(MapError, match=re.escape(str(path)) + r".*no goal is reachable") as info:
        load_map(path)
    assert "line 4, column 1" in str(info.value)  # where S is


@pytest.mark.parametrize("text", ["", "\n\n", "# only\n# comments\n"])
def test_error_empty(tmp_path, text):
    path = loads(tmp_path, text)
    with pytest.raises(MapError, match=re.escape(str(path)) + r".*empty"):
        load_map(path)


def test_error_missing_file(tmp_path):
    path = tmp_path / "nowhere.txt"
    with pytest.raises(MapError, match=re.escape(str(path)) + r".*no such"):
        load_map(path)


def test_error_directory_and_binary(tmp_path):
    with pytest.raises(MapError, match=re.escape(str(tmp_path))):
        load_map(tmp_path)
    path = tmp_path / "bin.txt"
    path.write_bytes(b"S\xff\xfeG\n")
    with pytest.raises(MapError, match=re.escape(str(path))):
        load_map(path)


def test_map_error_is_value_error():
    assert issubclass(aql.MapError, ValueError)


# --- distances and reachability --------------------------------------------------------------

def test_distance_to_goal_matches_bfs_from_every_start():
    from aql.world.grid import GridMap, distance_to_goal, shortest_path_length

    grid = load_map()
    distance = distance_to_goal(grid)
    for state in (0, 66, 190, 210, 392, 393, 250):
        cells = grid.cells.copy()
        cells[cells == "S"] = "."
        cells[grid.cell_of(state)] = "S"
        assert distance[state] == shortest_path_length(GridMap(cells, "moved")), state
    assert distance[0] == 33
    assert (distance[grid.states_of_kind("G")] == 0).all()
    assert (distance[grid.states_of_kind("F")] == -1).all()


def test_reachable_states_stop_at_terminal_cells():
    from aql.world.grid import reachable_states

    grid = parse_map("S.G.\n", "<one row>")
    # S and the free cell are visited, G is entered, the cell behind G cannot be reached
    assert reachable_states(grid).tolist() == [True, True, True, False]
    unreachable = np.flatnonzero(~reachable_states(load_map())) + 1  # paper numbering
    # behind the goal strip's first cell 395: the other goals, the top-right corner, and
    # fail cell 378, boxed in by fail cells and goal 398
    assert unreachable.tolist() == [378, 396, 397, 398, 399, 400]


def test_wall_cells_are_the_three_fail_walls():
    from aql.world.grid import wall_cells

    grid = load_map()
    rows = sorted({grid.cell_of(int(s))[0] for s in np.flatnonzero(wall_cells(grid))})
    assert rows == [4, 10, 18]  # rows from the bottom, as the map file's comments say
    assert wall_cells(grid).sum() == 15 + 15 + 8
    # bottom row FF.F: the pair is a wall, the lone F is not; the top row S..G has none
    assert wall_cells(parse_map("S..G\nFF.F\n", "<pairs>")).tolist() == [
        True, True, False, False, False, False, False, False]
