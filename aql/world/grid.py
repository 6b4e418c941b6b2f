"""The grid world of Section IV-A: map files, the paper's numbering, paths on the map.

A map file is plain text, one line per row, top row first::

    .  free cell          S  the start (exactly one)
    G  goal: +100, ends   F  fail: -100, ends the episode (METHOD.md #3)

A line whose first non-blank character is ``#`` is a comment. Any
rectangular map is accepted; a UTF-8 byte-order mark and trailing blanks
are ignored.

Numbering (METHOD.md #2). The paper numbers states 1..400 from the
bottom-left cell, left to right, rows upward, and actions 1 East, 2 West,
3 South, 4 North. The code uses 0-based indices: ``state = paper_state - 1``
and ``action = paper_action - 1``; :func:`state_index`, :func:`paper_state`,
:func:`action_index` and :func:`paper_action` convert. Rows are counted
from the bottom as the paper's numbering runs: in code ``row`` is 0-based
(``GridMap.cells[row, col]``); in prose, tables and figures a row is
"row r" with r = row + 1, 1..20 from the bottom (:func:`row_label`).

The arrays the learners run on (transitions, slips) are built from a map by
:func:`aql.world.transitions.build_world`.
"""

from __future__ import annotations

from collections import deque
from pathlib import Path
from typing import NamedTuple

import numpy as np

from .. import paper
from ..paths import PAPER_MAP, UnreadableFile, read_text_file

MAP_FILE_LIMIT = 64 * 2**20  # bytes: a 5,000 x 5,000 map is 25 MB

EAST, WEST, SOUTH, NORTH = 0, 1, 2, 3
ACTION_NAMES = ("East", "West", "South", "North")
N_ACTIONS = 4
# (row change, column change) of each action, rows counted from the bottom.
ACTION_MOVES = ((0, 1), (0, -1), (-1, 0), (1, 0))

FREE, START, GOAL, FAIL = ".", "S", "G", "F"
CELL_KINDS = FREE + START + GOAL + FAIL

REWARD_GOAL = paper.REWARD_GOAL
REWARD_FAIL = paper.REWARD_FAIL


class MapError(ValueError):
    """A map file that cannot be a grid world; the message names file, line and column."""


class GridMap(NamedTuple):
    """A parsed map: ``cells[row, col]`` with row 0 the *bottom* row, as the paper numbers."""

    cells: np.ndarray  # dtype '<U1'
    source: str

    @property
    def height(self) -> int:
        return self.cells.shape[0]

    @property
    def width(self) -> int:
        return self.cells.shape[1]

    @property
    def n_states(self) -> int:
        return self.cells.size

    def state_of(self, row: int, col: int) -> int:
        """0-based state index of the cell at ``row`` (from the bottom), ``col``."""
        return row * self.width + col

    def cell_of(self, state: int) -> tuple[int, int]:
        """``(row from the bottom, col)`` of a 0-based state index."""
        return divmod(state, self.width)

    def kind(self, state: int) -> str:
        return str(self.cells[self.cell_of(state)])

    def states_of_kind(self, kind: str) -> np.ndarray:
        return np.flatnonzero(self.cells.ravel() == kind)

    def to_text(self) -> str:
        """The map in the file format, top row first (no comments)."""
        return "\n".join("".join(row) for row in self.cells[::-1]) + "\n"


# --- the paper's numbering --------------------------------------------------

def state_index(paper_state: int, n_states: int = 400) -> int:
    """0-based index of the paper's state number (1..n_states)."""
    if not 1 <= int(paper_state) <= n_states:
        raise ValueError(f"state {paper_state} is outside 1..{n_states}")
    return int(paper_state) - 1


def paper_state(index: int) -> int:
    """The paper's state number (1-based) of a 0-based index."""
    return int(index) + 1


def action_index(paper_action: int) -> int:
    """0-based index of the paper's action number (1 East, 2 West, 3 South, 4 North)."""
    if not 1 <= int(paper_action) <= N_ACTIONS:
        raise ValueError(f"action {paper_action} is outside 1..4 (1 East, 2 West, 3 South, 4 North)")
    return int(paper_action) - 1


def paper_action(index: int) -> int:
    """The paper's action number of a 0-based action index."""
    return int(index) + 1


def row_label(row: int) -> str:
    """How prose, tables and figures name a 0-based ``row``: 'row r', r = row + 1 from the bottom."""
    return f"row {int(row) + 1}"


# --- map files ---------------------------------------------------------------

def parse_map(text: str, source: str = "<string>") -> GridMap:
    """Parse map text (format in the module docstring); raise :class:`MapError` on a bad map."""
    text = text.removeprefix("\ufeff")  # a UTF-8 byte-order mark, as some editors write
    rows: list[tuple[int, str]] = []  # (line number, row text), top row first
    blank_after_grid = None
    for number, line in enumerate(text.splitlines(), start=1):
        line = line.rstrip()
        if line.lstrip().startswith("#"):
            continue
        if not line:
            if rows and blank_after_grid is None:
                blank_after_grid = number
            continue
        if blank_after_grid is not None:
            raise MapError(f"{source}:{blank_after_grid}: blank line inside the grid")
        rows.append((number, line))
    if not rows:
        raise MapError(f"{source}: empty map (no grid rows)")

    for number, line in rows:
        if "#" in line:
            col = line.index("#") + 1
            raise MapError(
                f"{source}:{number}:{col}: a comment after a row of cells; a comment must be "
                "a line of its own (its first non-blank character '#')"
            )
    width = len(rows[0][1])
    for number, line in rows:
        if len(line) != width:
            raise MapError(
                f"{source}:{number}: ragged row: {len(line)} cells, the first row has {width}"
            )
        for col, ch in enumerate(line, start=1):
            if ch not in CELL_KINDS:
                what = "a blank inside a row" if ch.isspace() else f"unknown cell {ch!r}"
                raise MapError(f"{source}:{number}:{col}: {what} (expected one of . S G F)")

    cells = np.array([list(line) for _, line in rows], dtype="<U1")[::-1].copy()
    starts = np.argwhere(cells == START)
    if len(starts) == 0:
        raise MapError(f"{source}: no start cell 'S'")
    if len(starts) > 1:
        where = ", ".join(_where(rows, cells, r, c) for r, c in starts)
        raise MapError(f"{source}: {len(starts)} start cells 'S' (one expected), at {where}")
    if not (cells == GOAL).any():
        raise MapError(f"{source}: no goal cell 'G'")
    grid = GridMap(cells, source)
    if shortest_path_length(grid) is None:
        r, c = starts[0]
        raise MapError(
            f"{source}: no goal is reachable from the start at {_where(rows, cells, r, c)} "
            "without entering a fail cell"
        )
    return grid


def _where(rows: list[tuple[int, str]], cells: np.ndarray, row: int, col: int) -> str:
    """'line L, column C' of a cell, rows counted from the bottom."""
    line_number = rows[cells.shape[0] - 1 - row][0]
    return f"line {line_number}, column {col + 1}"


def load_map(path: str | Path | None = None) -> GridMap:
    """Load a map file; the default is the reconstruction of the paper's Fig. 3."""
    path = Path(path) if path is not None else PAPER_MAP
    try:
        text = read_text_file(path, MAP_FILE_LIMIT, "map file")
    except UnreadableFile as error:
        raise MapError(str(error)) from None
    except FileNotFoundError:
        raise MapError(f"{path}: no such map file") from None
    except (OSError, UnicodeDecodeError) as error:
        raise MapError(f"{path}: cannot read as a text map ({error.__class__.__name__})") from None
    return parse_map(text, str(path))


def shortest_path(grid: GridMap) -> list[int] | None:
    """A fewest-action path from S to a goal that enters no fail cell (breadth-first).

    0-based states from S to the goal; ties broken by action order (East,
    West, South, North). None if no goal is reachable. The search runs over
    plain Python lists, not numpy scalars: a comparison of numpy scalars can
    swallow the exception a signal's handler raises (Ctrl-C or SIGTERM during
    the check of a large map would be lost), and lists are faster here too.
    """
    height, width = grid.height, grid.width
    cells = grid.cells.ravel().tolist()  # state = row * width + col
    start = cells.index(START)
    parent = {start: -1}
    queue = deque([start])
    while queue:
        state = queue.popleft()
        if cells[state] == GOAL:
            path = [state]
            while parent[path[-1]] >= 0:
                path.append(parent[path[-1]])
            return path[::-1]
        row, col = divmod(state, width)
        for d_row, d_col in ACTION_MOVES:
            r, c = row + d_row, col + d_col
            if 0 <= r < height and 0 <= c < width:
                nxt = r * width + c
                if nxt not in parent and cells[nxt] != FAIL:
                    parent[nxt] = state
                    queue.append(nxt)
    return None


def shortest_path_length(grid: GridMap) -> int | None:
    """Fewest actions from S to a goal without entering a fail cell, or None."""
    path = shortest_path(grid)
    return None if path is None else len(path) - 1


def distance_to_goal(grid: GridMap) -> np.ndarray:
    """Fewest actions from each state into a goal, entering no fail cell (-1: none; 0: a goal).

    One breadth-first search backwards from the goals; 0-based state index.
    """
    distance = np.full(grid.n_states, -1, dtype=np.int64)
    queue = deque()
    for state in grid.states_of_kind(GOAL):
        distance[state] = 0
        queue.append(int(state))
    while queue:
        state = queue.popleft()
        row, col = grid.cell_of(state)
        for d_row, d_col in ACTION_MOVES:  # a neighbour that moves into this state
            r, c = row - d_row, col - d_col
            if 0 <= r < grid.height and 0 <= c < grid.width:
                neighbour = grid.state_of(r, c)
                if distance[neighbour] < 0 and grid.cells[r, c] not in (FAIL, GOAL):
                    distance[neighbour] = distance[state] + 1
                    queue.append(neighbour)
    return distance


def wall_cells(grid: GridMap) -> np.ndarray:
    """Per 0-based state: a fail cell with a fail neighbour to its left or right (part of a wall)."""
    fail = grid.cells == FAIL
    beside = np.zeros_like(fail)
    beside[:, 1:] |= fail[:, :-1]
    beside[:, :-1] |= fail[:, 1:]
    return (fail & beside).ravel()


def reachable_states(grid: GridMap) -> np.ndarray:
    """Which states an episode can visit: reached from S through cells that are neither F nor G.

    The terminal cells themselves are included (they can be entered, not left).
    """
    start = int(grid.states_of_kind(START)[0])
    seen = np.zeros(grid.n_states, dtype=bool)
    seen[start] = True
    queue = deque([start])
    while queue:
        state = queue.popleft()
        if grid.kind(state) in (FAIL, GOAL):
            continue
        row, col = grid.cell_of(state)
        for d_row, d_col in ACTION_MOVES:
            r, c = row + d_row, col + d_col
            if 0 <= r < grid.height and 0 <= c < grid.width and not seen[grid.state_of(r, c)]:
                seen[grid.state_of(r, c)] = True
                queue.append(grid.state_of(r, c))
    return seen
