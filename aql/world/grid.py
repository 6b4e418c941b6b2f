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

from collections.abc import Callable, Container, Iterable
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


# --- breadth-first search -------------------------------------------------------------

class Search(NamedTuple):
    """What :func:`breadth_first` found; states are 0-based."""

    distance: list[int]
    """Fewest moves from a source to each state, -1 where the search did not reach it."""
    parent: dict[int, int]
    """The state each reached state was first reached from (sources have none)."""
    order: list[int]
    """The states this search reached, in the order it reached them, sources first."""
    reached: int
    """The target the search stopped at, -1 if it took none out of its queue."""

    def path_to(self, state: int) -> list[int]:
        """The states from a source to the reached ``state``, along :attr:`parent`."""
        path = [state]
        while path[-1] in self.parent:
            path.append(self.parent[path[-1]])
        return path[::-1]


def breadth_first(n_states: int, sources: Iterable[int], neighbours: Callable[[int], Iterable[int]],
                  targets: Container[int] = (), distance: list[int] | None = None) -> Search:
    """Breadth-first search from ``sources`` (all at distance 0) along ``neighbours(state)``.

    The one breadth-first search of the package. A state's parent is the first
    state to reach it: ties go to the state taken from the queue first and,
    among one state's neighbours, to the earlier in ``neighbours``' order.
    Stops when it takes a state of ``targets`` out of the queue. ``distance``
    (of ``n_states`` states, filled in place) continues an earlier search: the
    states it reached are not entered again. The loop runs over plain Python
    lists and ints, not numpy scalars: a comparison of numpy scalars can
    swallow the exception a signal's handler raises (Ctrl-C or SIGTERM during
    the check of a large map would be lost), and lists are faster here too.
    """
    distance = [-1] * n_states if distance is None else distance
    parent: dict[int, int] = {}
    order = []
    for source in sources:
        source = int(source)
        if distance[source] < 0:
            distance[source] = 0
            order.append(source)
    head = 0
    while head < len(order):
        state = order[head]
        head += 1
        if state in targets:
            return Search(distance, parent, order, state)
        step = distance[state] + 1
        for nxt in neighbours(state):
            if distance[nxt] < 0:
                distance[nxt] = step
                parent[nxt] = state
                order.append(nxt)
    return Search(distance, parent, order, -1)


def path_neighbours(grid: GridMap, into_terminal: bool = True,
                    banned_pairs: frozenset = frozenset()) -> Callable[[int], list[int]]:
    """The ``neighbours`` of :func:`breadth_first` along paths on the map: the 0-based states one
    move (East, West, South, North, in that order) from a state.

    A path passes only through cells that are neither F nor G. With
    ``into_terminal`` it may end in one (a fail or goal cell is entered, never
    left); without, it enters none, and the only terminal cells a search holds
    are its sources, which are left (the goals, searching backwards from them).
    ``banned_pairs`` holds 0-based (state, action) moves that are never taken.
    """
    kinds = grid.cells.ravel().tolist()  # state = row * width + col
    height, width = grid.height, grid.width
    last_row, last_col = height - 1, width - 1
    terminal = (FAIL, GOAL)
    banned_moves = set()  # (state, the state the banned action leads to)
    for state, action in banned_pairs:
        if state in range(grid.n_states) and action in range(N_ACTIONS):  # else it is no move
            row, col = divmod(int(state), width)
            d_row, d_col = ACTION_MOVES[int(action)]
            if 0 <= row + d_row < height and 0 <= col + d_col < width:
                banned_moves.add((int(state), int(state) + d_row * width + d_col))

    def neighbours(state: int) -> list[int]:
        if into_terminal and kinds[state] in terminal:
            return []
        row, col = divmod(state, width)
        found = []
        if col < last_col:
            found.append(state + 1)
        if col > 0:
            found.append(state - 1)
        if row > 0:
            found.append(state - width)
        if row < last_row:
            found.append(state + width)
        if not into_terminal:
            found = [nxt for nxt in found if kinds[nxt] not in terminal]
        if banned_moves:
            found = [nxt for nxt in found if (state, nxt) not in banned_moves]
        return found

    return neighbours


def shortest_path(grid: GridMap) -> list[int] | None:
    """A fewest-action path from S to a goal that enters no fail cell (:func:`breadth_first`).

    0-based states from S to the goal; ties broken by action order (East,
    West, South, North). None if no goal is reachable.
    """
    cells = grid.cells.ravel().tolist()
    goals = {state for state, kind in enumerate(cells) if kind == GOAL}
    search = breadth_first(grid.n_states, [cells.index(START)], path_neighbours(grid), goals)
    return None if search.reached < 0 else search.path_to(search.reached)


def shortest_path_length(grid: GridMap) -> int | None:
    """Fewest actions from S to a goal without entering a fail cell, or None."""
    path = shortest_path(grid)
    return None if path is None else len(path) - 1


def distance_to_goal(grid: GridMap) -> np.ndarray:
    """Fewest actions from each state into a goal, entering no fail cell (-1: none; 0: a goal).

    :func:`breadth_first` backwards from the goals; 0-based state index.
    """
    search = breadth_first(grid.n_states, grid.states_of_kind(GOAL), path_neighbours(grid, False))
    return np.array(search.distance, dtype=np.int64)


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
    search = breadth_first(grid.n_states, [start], path_neighbours(grid))
    return np.array(search.distance) >= 0
