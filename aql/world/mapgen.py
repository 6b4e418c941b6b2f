"""Seeded maps drawn from what the paper's text fixes about its lost Fig. 3.

What the text fixes becomes a set of hard constraints (:class:`Constraints`,
:data:`PAPER_CONSTRAINTS` for the paper's 20 x 20 grid), checked on every map
by :func:`check_map`:

- one start S, exactly four goals G, at least one fail cell F;
- the shortest fail-free path from S into a goal has exactly 33 actions (the
  accelerated algorithm's final path);
- states 394, 191 and 67 (paper numbering) are free cells '.', since the paper
  tracks pairs out of them (Fig. 5);
- state 394 has a goal next to it ("located near goal states");
- every goal has a neighbour that is '.' or S, so it can be entered.

What the text leaves open is a prior, one :class:`Family` per way of filling
it in (:data:`FAMILIES`): where S is, how the goals lie, how the fail cells
lie. A map is a draw from its family's prior, kept only if it meets every hard
constraint (rejection sampling: the accepted maps follow the prior conditioned
on the constraints, up to two shortcuts that are part of the prior as
defined). Single fail cells are drawn only among the free cells no constraint
needs free, so their drawn count is never cut down by a rejection; and a
start drawn "anywhere" is drawn last, uniformly among the free cells whose
fail-free distance into a goal is the required path length, the draw being
rejected if there is none (plain rejection of a uniform start would also
favour maps with many such cells; this one does not).

The families (all with the goal layout drawn uniformly from 'block', 'strip'
and 'scattered'):

- ``scattered``: S on state 1, 8-60 single fail cells, no walls;
- ``walls``: S on state 1, one to three straight walls spanning 60-95 % of
  the grid, each with one to three one-cell gaps, plus 0-12 single cells;
- ``mixed``: S on state 1, walls as in ``walls`` plus 8-60 single cells;
- ``anywhere``: as ``mixed``, with S drawn uniformly among the free cells.

The reconstruction ``aql/maps/fig3_reconstruction.txt`` is one member of the
walls family in spirit (three walls with gaps, a goal strip along the top
edge, a dozen single fail cells), not a draw from it: it was written by hand,
and its third wall (row 19 from the bottom, eight cells) is shorter than the
family's walls.

Seeding: map ``index`` of family ``f`` is drawn from
``np.random.default_rng(np.random.SeedSequence(root_seed,
spawn_key=(FAMILY_NUMBER[f], index)))``, so it depends on nothing but
(root seed, family, index), whichever other maps are generated.

Constraints for other sizes, e.g. ``Constraints(height=50, width=50,
path_length=None, free_states=(), goal_next_to=None)``, ask only for a
reachable goal; the goals then lie at the far corner or edge from state 1
(the top-right corner, the top edge).
"""

from __future__ import annotations

import csv
import errno
import io
import math
import os
import re
import shutil
from collections import Counter
from dataclasses import dataclass, fields
from functools import lru_cache
from pathlib import Path
from typing import NamedTuple

import numpy as np

from .. import paper
from ..paths import process_alive, temporary_name, write_atomically
from .features import distance_into_goal, map_features, shortest_path_length
from .grid import FAIL, FREE, GOAL, START, GridMap, paper_state, row_label


class MapGenerationError(ValueError):
    """No map could be drawn: impossible constraints, a bad argument, or every draw rejected.

    The message is one line naming the size, the family and what failed.
    """


# --- what the text fixes -------------------------------------------------------

@dataclass(frozen=True)
class Constraints:
    """The hard constraints every generated map meets (paper numbering for states)."""

    height: int
    """Rows of the grid."""
    width: int
    """Columns of the grid."""
    n_goals: int = paper.N_GOALS
    """Exactly this many goal cells ("one of four goal states")."""
    path_length: int | None = paper.OPTIMAL_PATH
    """The shortest fail-free path from S into a goal has exactly this many actions;
    None: only that some goal is reachable."""
    free_states: tuple[int, ...] = tuple(dict.fromkeys(state for state, _ in paper.TRACKED_PAIRS))
    """States that must be free cells '.' (the paper tracks pairs out of them)."""
    goal_next_to: int | None = paper.STATE_NEAR_GOALS
    """A free state with a goal next to it ("states located near goal states"); None: no such
    state."""
    min_fail_cells: int = 1
    """At least this many fail cells."""
    max_draws: int = 10_000
    """Draws per map before giving up with MapGenerationError."""

    def describe(self) -> str:
        """One line: every field as name=value."""
        return " ".join(f"{f.name}={_text_value(getattr(self, f.name))}" for f in fields(self))


PAPER_CONSTRAINTS = Constraints(height=paper.GRID_HEIGHT, width=paper.GRID_WIDTH)

# The hard checks of check_map, in order.
CHECK_NAMES = ("size", "one_start", "goal_count", "min_fail_cells", "path_length", "free_states",
               "goal_next_to", "goals_enterable")


def check_descriptions(constraints: Constraints) -> dict[str, str]:
    """What each hard check of :func:`check_map` asks, in words, for these constraints."""
    c = constraints
    free = " ".join(str(s) for s in c.free_states)
    return {
        "size": f"{c.height} rows and {c.width} columns",
        "one_start": "exactly one start S",
        "goal_count": f"exactly {c.n_goals} goals G",
        "min_fail_cells": f"at least {c.min_fail_cells} fail cells F",
        "path_length": (f"a shortest fail-free path of exactly {c.path_length} actions from S "
                        "into a goal" if c.path_length is not None
                        else "a goal reachable from S without entering a fail cell"),
        "free_states": f"states {free} are free cells" if free else "no state required free",
        "goal_next_to": (f"state {c.goal_next_to} is free and has a goal next to it"
                         if c.goal_next_to is not None else "no state required next to a goal"),
        "goals_enterable": "every goal has a neighbour that is free or S",
    }


def _neighbour_cells(height: int, width: int, row: int, col: int) -> list[tuple[int, int]]:
    """The cells one move from (row, col) that lie on the grid (East, West, South, North)."""
    return [(r, c) for r, c in ((row, col + 1), (row, col - 1), (row - 1, col), (row + 1, col))
            if 0 <= r < height and 0 <= c < width]


def _evaluate(grid: GridMap, constraints: Constraints) -> tuple[dict[str, bool], int | None]:
    """The hard checks of :func:`check_map` and the shortest fail-free path length (None if
    there is no single S or no reachable goal)."""
    c = constraints
    cells = grid.cells
    n_cells = grid.n_states
    one_start = int((cells == START).sum()) == 1
    length = shortest_path_length(grid) if one_start else None
    if c.path_length is None:
        path_ok = length is not None
    else:
        path_ok = length == c.path_length

    def kind_of(state_number: int) -> str | None:
        return grid.kind(state_number - 1) if 1 <= state_number <= n_cells else None

    def kinds_next_to(row: int, col: int) -> list[str]:
        return [cells[r, k] for r, k in _neighbour_cells(grid.height, grid.width, row, col)]

    goal_next_ok = True
    if c.goal_next_to is not None:
        goal_next_ok = (kind_of(c.goal_next_to) == FREE
                        and GOAL in kinds_next_to(*grid.cell_of(c.goal_next_to - 1)))
    goals_enterable = all(FREE in kinds_next_to(row, col) or START in kinds_next_to(row, col)
                          for row, col in np.argwhere(cells == GOAL))
    checks = {
        "size": (grid.height, grid.width) == (c.height, c.width),
        "one_start": one_start,
        "goal_count": int((cells == GOAL).sum()) == c.n_goals,
        "min_fail_cells": int((cells == FAIL).sum()) >= c.min_fail_cells,
        "path_length": path_ok,
        "free_states": all(kind_of(s) == FREE for s in c.free_states),
        "goal_next_to": goal_next_ok,
        "goals_enterable": goals_enterable,
    }
    return checks, length


def check_map(grid: GridMap, constraints: Constraints = PAPER_CONSTRAINTS) -> dict[str, bool]:
    """Every hard constraint of ``constraints`` on ``grid``, by name (:data:`CHECK_NAMES`):
    True where it holds. The words of each: :func:`check_descriptions`."""
    return _evaluate(grid, constraints)[0]


# --- what the text leaves open: the prior ---------------------------------------

START_RULES = ("state1", "anywhere")
GOAL_LAYOUTS = ("block", "strip", "scattered")


@dataclass(frozen=True)
class Family:
    """One prior over what the text leaves open. Every range is inclusive and drawn uniformly.

    Goal layouts (one drawn uniformly per map from ``goal_layouts``), with an *anchor*: the
    cell of ``Constraints.goal_next_to``, or if that is None the top-right corner (the far
    corner from state 1):

    - 'block': the goals fill a compact rectangle (2 x 2 for four goals; for n goals
      ceil(sqrt(n)) wide, filled row by row), placed uniformly among the positions that hold
      a neighbour of goal_next_to but not goal_next_to itself (no goal_next_to: at the
      top-right corner);
    - 'strip': the goals in a line of n cells along the edge that holds goal_next_to (its
      row if it is in the top or bottom row, else its column if it is in the left or right
      column, else its own row), ending just before or starting just after it, drawn
      uniformly (no goal_next_to: anywhere along the top edge);
    - 'scattered': one goal on a neighbour of goal_next_to drawn uniformly (no goal_next_to:
      anywhere in the region), the others drawn one by one uniformly among the cells within
      Manhattan distance ``goal_spread`` of the anchor that are not next to a goal already
      placed (so no two goals touch).

    No goal is placed on S (when S is drawn first), on goal_next_to or on a free state.

    Fail cells: ``wall_count`` walls, each horizontal or vertical with equal chance, on an
    interior row (resp. column) drawn uniformly (the outer rows and columns are never a
    wall's line), its length the fraction ``wall_span`` of the grid's side (rounded, at least
    1), its first cell drawn uniformly among the positions where it fits, and
    ``wall_gaps`` distinct one-cell gaps drawn uniformly among its cells (at most length - 1);
    a wall never overwrites S or a goal. Then ``single_fails`` single fail cells drawn
    uniformly among the free cells that no constraint needs free.

    Start: 'state1' puts S on state 1 (bottom-left; the figure's numbering starts there);
    'anywhere' draws S uniformly among the free cells after the goals and fail cells.
    """

    name: str
    """The family's name, a key of :data:`FAMILIES`."""
    description: str
    """One line for help texts and map headers."""
    start: str = "state1"
    """'state1' or 'anywhere' (see the class docstring)."""
    goal_layouts: tuple[str, ...] = GOAL_LAYOUTS
    """The goal layouts drawn from, uniformly."""
    goal_spread: int = 4
    """Scattered goals lie within this Manhattan distance of the anchor."""
    wall_count: tuple[int, int] = (0, 0)
    """How many walls (inclusive range)."""
    wall_span: tuple[float, float] = (0.6, 0.95)
    """A wall's length as a fraction of the grid's side (range)."""
    wall_gaps: tuple[int, int] = (1, 3)
    """One-cell gaps per wall (inclusive range)."""
    single_fails: tuple[int, int] = (8, 60)
    """Single fail cells (inclusive range)."""


FAMILIES: dict[str, Family] = {
    "scattered": Family(
        "scattered", "S on state 1, 8-60 single fail cells, no walls",
        single_fails=(8, 60)),
    "walls": Family(
        "walls", "S on state 1, 1-3 walls with 1-3 gaps each, 0-12 single fail cells",
        wall_count=(1, 3), single_fails=(0, 12)),
    "mixed": Family(
        "mixed", "S on state 1, 1-3 walls with 1-3 gaps each, 8-60 single fail cells",
        wall_count=(1, 3), single_fails=(8, 60)),
    "anywhere": Family(
        "anywhere", "S anywhere, 1-3 walls with 1-3 gaps each, 8-60 single fail cells",
        start="anywhere", wall_count=(1, 3), single_fails=(8, 60)),
}
# Fixed per family: the first part of each map's seed spawn key.
FAMILY_NUMBER = {"scattered": 1, "walls": 2, "mixed": 3, "anywhere": 4}


def family_named(name: str) -> Family:
    """The family called ``name``; MapGenerationError naming the known ones otherwise."""
    if name not in FAMILIES:
        raise MapGenerationError(
            f"unknown map family {name!r}; known: {', '.join(FAMILIES)}")
    return FAMILIES[name]


# --- plainly impossible constraints -----------------------------------------------

# The largest grid drawn (a 500 x 500 map takes seconds; larger ones would seem to hang).
MAX_CELLS = 250_000


def _count(n: int, thing: str) -> str:
    """'1 goal', '3 goals'."""
    return f"{n} {thing}{'' if n == 1 else 's'}"


def _is_int(value) -> bool:
    return isinstance(value, (int, np.integer)) and not isinstance(value, bool)


def _reserved_cells(constraints: Constraints) -> frozenset[tuple[int, int]]:
    """(row, col) of every state the constraints need free: free_states and goal_next_to."""
    states = set(constraints.free_states)
    if constraints.goal_next_to is not None:
        states.add(constraints.goal_next_to)
    return frozenset(divmod(s - 1, constraints.width) for s in states)


def _anchor(constraints: Constraints) -> tuple[tuple[int, int], bool]:
    """(row, col) the goal layouts gather around, and whether it is goal_next_to's cell (else
    the top-right corner)."""
    if constraints.goal_next_to is not None:
        return divmod(constraints.goal_next_to - 1, constraints.width), True
    return (constraints.height - 1, constraints.width - 1), False


def _family_problems(family: Family) -> list[str]:
    """What is wrong with a family's parameters (empty if nothing)."""
    problems = []
    if family.start not in START_RULES:
        problems.append(f"start must be one of {', '.join(START_RULES)}, got {family.start!r}")
    if not family.goal_layouts or any(g not in GOAL_LAYOUTS for g in family.goal_layouts):
        problems.append(f"goal_layouts must be some of {', '.join(GOAL_LAYOUTS)}, "
                        f"got {family.goal_layouts!r}")
    for name in ("wall_count", "wall_gaps", "single_fails"):
        low, high = getattr(family, name)
        if not (_is_int(low) and _is_int(high) and 0 <= low <= high):
            problems.append(f"{name} must be a range 0 <= low <= high, got {(low, high)}")
    low, high = family.wall_span
    if not 0.0 < low <= high <= 1.0:
        problems.append(f"wall_span must satisfy 0 < low <= high <= 1, got {(low, high)}")
    if not (_is_int(family.goal_spread) and family.goal_spread >= 1):
        problems.append(f"goal_spread must be an integer >= 1, got {family.goal_spread!r}")
    return problems


def constraint_problems(constraints: Constraints, family: Family) -> list[str]:
    """Why no map of ``family`` can meet ``constraints``, found without drawing (empty if no
    plain reason): bad values, states off the grid, too few cells, no room for a goal layout."""
    c = constraints
    if not (_is_int(c.height) and _is_int(c.width) and c.height >= 1 and c.width >= 1):
        return [f"height and width must be integers >= 1, got {c.height!r} x {c.width!r}"]
    n_cells = c.height * c.width
    if n_cells > MAX_CELLS:
        return [f"{n_cells} cells is more than this generator handles ({MAX_CELLS})"]
    problems = _family_problems(family)
    if not isinstance(c.free_states, (tuple, list)):
        return problems + [f"free_states must be a tuple of states, got {c.free_states!r}"]
    if not (_is_int(c.n_goals) and c.n_goals >= 1):
        return problems + [f"n_goals must be an integer >= 1, got {c.n_goals!r}"]
    if not (_is_int(c.min_fail_cells) and c.min_fail_cells >= 0):
        return problems + [f"min_fail_cells must be an integer >= 0, got {c.min_fail_cells!r}"]
    if not (_is_int(c.max_draws) and c.max_draws >= 1):
        problems.append(f"max_draws must be an integer >= 1, got {c.max_draws!r}")
    if c.path_length is not None and not (_is_int(c.path_length) and c.path_length >= 1):
        return problems + [f"path_length must be an integer >= 1 or None, got {c.path_length!r}"]
    states = list(dict.fromkeys(
        [*c.free_states, *([] if c.goal_next_to is None else [c.goal_next_to])]))
    needed = 1 + c.n_goals + c.min_fail_cells + len(states)
    if needed > n_cells:
        problems.append(f"S, {_count(c.n_goals, 'goal')}, {_count(c.min_fail_cells, 'fail cell')} "
                        f"and {_count(len(states), 'required free cell')} need {needed} cells, "
                        f"the grid has {n_cells}")
    if c.path_length is not None:
        needed = c.path_length + 1 + (c.n_goals - 1) + c.min_fail_cells
        if needed > n_cells:
            problems.append(f"a shortest path of {c.path_length} actions needs at least "
                            f"{needed} cells ({c.path_length + 1} on the path, "
                            f"{_count(c.n_goals - 1, 'more goal')}, "
                            f"{_count(c.min_fail_cells, 'fail cell')}), "
                            f"the grid has {n_cells}")
    outside = [str(s) for s in states if not (_is_int(s) and 1 <= s <= n_cells)]
    if outside:
        return problems + [f"state{'s' if len(outside) > 1 else ''} {', '.join(outside)} "
                           f"{'are' if len(outside) > 1 else 'is'} outside 1..{n_cells}"]
    reserved = _reserved_cells(c)
    if c.goal_next_to is not None and n_cells < 2:
        problems.append(f"state {c.goal_next_to} has no neighbour for a goal")
    if family.start == "state1" and (0, 0) in reserved:
        problems.append("S on state 1, but state 1 must be a free cell")
    if problems:
        return problems
    blocked = reserved | ({(0, 0)} if family.start == "state1" else frozenset())
    anchor, anchored = _anchor(c)
    for layout in family.goal_layouts:
        if layout != "scattered" and not _goal_placements(
                layout, c.height, c.width, c.n_goals, anchor, anchored, blocked):
            where = (f"next to state {c.goal_next_to}" if anchored
                     else "at the top-right corner" if layout == "block" else "along the top edge")
            problems.append(f"goal layout {layout!r} has no room for {c.n_goals} goals {where}")
    return problems


def raise_if_impossible(constraints: Constraints, family: Family) -> None:
    """MapGenerationError, one line, if :func:`constraint_problems` finds any problem."""
    problems = constraint_problems(constraints, family)
    if problems:
        size = f"{constraints.height}x{constraints.width}"
        raise MapGenerationError(
            f"impossible constraints for a {size} map of family '{family.name}': "
            + "; ".join(problems))


# --- drawing one proposal -----------------------------------------------------------

def _block_shape(n_goals: int) -> list[tuple[int, int]]:
    """(row, col) offsets of a compact block of n goals: ceil(sqrt(n)) wide, filled row by row."""
    width = math.ceil(math.sqrt(n_goals))
    return [divmod(k, width) for k in range(n_goals)]


@lru_cache(maxsize=256)
def _goal_placements(layout: str, height: int, width: int, n_goals: int,
                     anchor: tuple[int, int], anchored: bool,
                     blocked: frozenset) -> tuple[tuple[tuple[int, int], ...], ...]:
    """Every allowed set of goal cells of a 'block' or 'strip' layout (see :class:`Family`),
    in a fixed order; none holds a blocked cell."""
    row, col = anchor
    if layout == "block":
        shape = _block_shape(n_goals)
        rows = 1 + max(r for r, _ in shape)
        cols = 1 + max(c for _, c in shape)
        if anchored:
            corners = [(r0, c0) for r0 in range(height - rows + 1)
                       for c0 in range(width - cols + 1)]
        else:
            corners = [(height - rows, width - cols)] if rows <= height and cols <= width else []
        candidates = [tuple((r0 + r, c0 + c) for r, c in shape) for r0, c0 in corners]
        if anchored:
            near = set(_neighbour_cells(height, width, row, col))
            candidates = [p for p in candidates if anchor not in p and near & set(p)]
    else:  # strip
        if not anchored:
            lines = [tuple((height - 1, c0 + k) for k in range(n_goals))
                     for c0 in range(width - n_goals + 1)]
        elif row in (0, height - 1) or col not in (0, width - 1):  # along the row
            lines = [tuple((row, c0 + k) for k in range(n_goals)) for c0 in (col + 1, col - n_goals)
                     if 0 <= c0 and c0 + n_goals <= width]
        else:  # along the left or right column
            lines = [tuple((r0 + k, col) for k in range(n_goals)) for r0 in (row + 1, row - n_goals)
                     if 0 <= r0 and r0 + n_goals <= height]
        candidates = lines
    return tuple(p for p in candidates if not blocked & set(p))


def _scattered_goals(rng: np.random.Generator, constraints: Constraints, spread: int,
                     blocked: frozenset) -> list[tuple[int, int]] | None:
    """Goal cells of the 'scattered' layout (see :class:`Family`), or None if they do not fit."""
    height, width, n_goals = constraints.height, constraints.width, constraints.n_goals
    anchor, anchored = _anchor(constraints)
    region = [(r, c) for r in range(height) for c in range(width)
              if abs(r - anchor[0]) + abs(c - anchor[1]) <= spread and (r, c) not in blocked
              and not (anchored and (r, c) == anchor)]
    if anchored:
        first = [cell for cell in _neighbour_cells(height, width, *anchor) if cell not in blocked]
    else:
        first = region
    if not first:
        return None
    goals = [first[int(rng.integers(len(first)))]]
    for _ in range(n_goals - 1):
        taken = set(goals) | {n for g in goals for n in _neighbour_cells(height, width, *g)}
        allowed = [cell for cell in region if cell not in taken]
        if not allowed:
            return None
        goals.append(allowed[int(rng.integers(len(allowed)))])
    return goals


def _state_numbers(cells: list[tuple[int, int]], width: int) -> str:
    """Paper state numbers of (row, col) cells, ascending, separated by blanks."""
    return " ".join(str(n) for n in sorted(r * width + c + 1 for r, c in cells))


def _draw_wall(rng: np.random.Generator, family: Family, height: int, width: int):
    """One wall (see :class:`Family`): its fail cells and a one-line description."""
    horizontal = int(rng.integers(2)) == 0
    across, along = (height, width) if horizontal else (width, height)
    line = int(rng.integers(1, across - 1)) if across >= 3 else int(rng.integers(across))
    span = float(rng.uniform(*family.wall_span))
    length = min(along, max(1, round(span * along)))
    first = int(rng.integers(0, along - length + 1))
    n_gaps = min(int(rng.integers(family.wall_gaps[0], family.wall_gaps[1] + 1)), length - 1)
    gaps = sorted(first + int(k) for k in rng.choice(length, size=n_gaps, replace=False))
    positions = [p for p in range(first, first + length) if p not in gaps]
    if horizontal:
        cells = [(line, p) for p in positions]
        ends = (line * width + first + 1, line * width + first + length)
        gap_states = [line * width + g + 1 for g in gaps]
        where = f"horizontal {row_label(line)}"
    else:
        cells = [(p, line) for p in positions]
        ends = (first * width + line + 1, (first + length - 1) * width + line + 1)
        gap_states = [g * width + line + 1 for g in gaps]
        where = f"vertical column {line + 1}"
    gap_text = " ".join(str(s) for s in gap_states) if gap_states else "none"
    return cells, f"{where} states {ends[0]}-{ends[1]} gaps {gap_text}"


class Proposal(NamedTuple):
    """One draw from a family's prior: the cells (None if it could not be completed), what
    was drawn, and why it could not be completed ('' if it was)."""

    cells: np.ndarray | None
    parameters: dict
    failure: str


def propose(rng: np.random.Generator, family: Family, constraints: Constraints) -> Proposal:
    """Draw one map from ``family``'s prior (:class:`Family`), before any hard check."""
    c = constraints
    height, width = c.height, c.width
    cells = np.full((height, width), FREE, dtype="<U1")
    reserved = _reserved_cells(c)
    parameters: dict = {"start_rule": family.start}
    if family.start == "state1":
        cells[0, 0] = START
    blocked = reserved | ({(0, 0)} if family.start == "state1" else frozenset())

    layout = family.goal_layouts[int(rng.integers(len(family.goal_layouts)))]
    parameters["goal_layout"] = layout
    anchor, anchored = _anchor(c)
    if layout == "scattered":
        goals = _scattered_goals(rng, c, family.goal_spread, blocked)
    else:
        placements = _goal_placements(layout, height, width, c.n_goals, anchor, anchored, blocked)
        goals = list(placements[int(rng.integers(len(placements)))]) if placements else None
    if goals is None:
        return Proposal(None, parameters, "goal_layout")
    for cell in goals:
        cells[cell] = GOAL
    parameters["goal_states"] = _state_numbers(goals, width)

    n_walls = int(rng.integers(family.wall_count[0], family.wall_count[1] + 1))
    descriptions = []
    for _ in range(n_walls):
        wall, description = _draw_wall(rng, family, height, width)
        for cell in wall:
            if cells[cell] == FREE:
                cells[cell] = FAIL
        descriptions.append(description)
    parameters["wall_count"] = n_walls
    parameters["walls"] = "; ".join(descriptions) if descriptions else "none"

    reserved_states = {r * width + col for r, col in reserved}
    open_states = [int(s) for s in np.flatnonzero(cells.ravel() == FREE)
                   if int(s) not in reserved_states]
    wanted = int(rng.integers(family.single_fails[0], family.single_fails[1] + 1))
    n_single = min(wanted, len(open_states))
    flat = cells.reshape(-1)
    for state in rng.choice(np.array(open_states, dtype=np.int64), size=n_single, replace=False):
        flat[state] = FAIL
    parameters["single_fail_count"] = n_single

    if family.start == "anywhere":
        start = _draw_start(rng, cells, c, reserved_states)
        if start is None:
            return Proposal(None, parameters, "start")
        flat[start] = START
    parameters["start_state"] = paper_state(int(np.flatnonzero(flat == START)[0]))
    parameters["fail_cells"] = int((cells == FAIL).sum())
    return Proposal(cells, parameters, "")


def _draw_start(rng: np.random.Generator, cells: np.ndarray, constraints: Constraints,
                reserved_states: set[int]) -> int | None:
    """A 0-based start state for the 'anywhere' rule: uniform among the free cells that no
    constraint needs free and whose fail-free distance into a goal is the required path
    length (any reachable one if path_length is None). If there is none the draw will be
    rejected; the start then goes to a cell whose distance is nearest the requirement (so the
    rejection reports how close it came). None if no free cell is left at all."""
    candidates = [int(s) for s in np.flatnonzero(cells.ravel() == FREE)
                  if int(s) not in reserved_states]
    if not candidates:
        return None
    distance = distance_into_goal(GridMap(cells, "<proposal>"))
    reachable = [s for s in candidates if distance[s] > 0]
    if not reachable:
        return candidates[int(rng.integers(len(candidates)))]
    if constraints.path_length is None:
        pool = reachable
    else:
        gap = min(abs(int(distance[s]) - constraints.path_length) for s in reachable)
        pool = [s for s in reachable if abs(int(distance[s]) - constraints.path_length) == gap]
    return pool[int(rng.integers(len(pool)))]


# --- drawing maps ---------------------------------------------------------------------

class GeneratedMap(NamedTuple):
    """A generated map and everything needed to tell how it was drawn."""

    grid: GridMap
    family: str
    index: int
    root_seed: int
    draws: int
    """Proposals drawn until this one met every hard constraint (this one included)."""
    parameters: dict
    """What was drawn: start rule and state, goal layout and states, walls, single fail cells."""
    checks: dict
    """Every hard check (:data:`CHECK_NAMES`) -> True."""
    features: dict
    """:func:`aql.world.features.map_features` of the map."""
    constraints: Constraints = PAPER_CONSTRAINTS
    """The hard constraints it was drawn under."""


def map_rng(family: str, index: int, root_seed: int) -> np.random.Generator:
    """The random stream of map ``index`` of ``family`` under ``root_seed``."""
    return np.random.default_rng(
        np.random.SeedSequence(root_seed, spawn_key=(FAMILY_NUMBER[family], index)))


def _check_seed_and_index(index, root_seed) -> None:
    if not (_is_int(index) and index >= 0):
        raise MapGenerationError(f"map index must be an integer >= 0, got {index!r}")
    if not (_is_int(root_seed) and root_seed >= 0):
        raise MapGenerationError(f"root seed must be an integer >= 0, got {root_seed!r}")


def _rejection_reason(failures: Counter, draws: int, closest: int | None,
                      constraints: Constraints) -> str:
    """Words for the constraint that failed most often over ``draws`` rejected draws."""
    name, count = failures.most_common(1)[0]
    if name == "path_length" and constraints.path_length is not None:
        near = "no goal was ever reachable" if closest is None else f"closest: {closest}"
        if count == draws:
            return f"shortest path {constraints.path_length} was never met ({near})"
        return (f"shortest path {constraints.path_length} failed in {count} of {draws} "
                f"draws ({near})")
    if name == "goal_layout":
        return f"the goal layout found no room in {count} of {draws} draws"
    if name == "start":
        return f"no free cell was left for S in {count} of {draws} draws"
    return f"{check_descriptions(constraints)[name]}: failed in {count} of {draws} draws"


def generate_map(family: str, index: int, root_seed: int,
                 constraints: Constraints = PAPER_CONSTRAINTS) -> GeneratedMap:
    """Map ``index`` of ``family``: the first of its seeded draws (:func:`map_rng`) that meets
    every hard constraint (:func:`check_map`).

    Raises MapGenerationError at once for a plainly impossible constraint set
    (:func:`constraint_problems`), and after ``constraints.max_draws`` rejected draws,
    naming the constraint that failed most often.
    """
    spec = family_named(family)
    _check_seed_and_index(index, root_seed)
    raise_if_impossible(constraints, spec)
    rng = map_rng(family, int(index), int(root_seed))
    failures: Counter = Counter()
    closest = None
    for draw in range(1, constraints.max_draws + 1):
        proposal = propose(rng, spec, constraints)
        if proposal.failure:
            failures[proposal.failure] += 1
            continue
        grid = GridMap(proposal.cells, f"<{family} map {index}, root seed {root_seed}>")
        checks, length = _evaluate(grid, constraints)
        if all(checks.values()):
            return GeneratedMap(grid, family, int(index), int(root_seed), draw,
                                proposal.parameters, checks, map_features(grid), constraints)
        failures.update(name for name, ok in checks.items() if not ok)
        wanted = constraints.path_length
        if not checks["path_length"] and length is not None and wanted is not None:
            if closest is None or abs(length - wanted) < abs(closest - wanted):
                closest = length
    size = f"{constraints.height}x{constraints.width}"
    raise MapGenerationError(
        f"no {size} map of family '{family}' met the constraints in {constraints.max_draws} "
        f"draws: {_rejection_reason(failures, constraints.max_draws, closest, constraints)}")


# --- writing maps -----------------------------------------------------------------

def _text_value(value) -> str:
    """A value as the map header writes it (None -> 'none', a tuple -> its items)."""
    if value is None:
        return "none"
    if isinstance(value, tuple):
        return " ".join(str(v) for v in value) if value else "none"
    return str(value)


SOFT_FACTS = ("avoiding_path_length", "avoids_paper_pairs_within_35", "enterable_goals",
              "fail_cells")


def map_text(generated: GeneratedMap) -> str:
    """The map in the project's file format (aql.world.grid), with a '#' header saying what it
    is, how it was drawn (family, index, root seed, draws, every parameter), every hard check
    and every feature; :func:`aql.world.grid.parse_map` reads back the same cells."""
    g = generated
    spec = FAMILIES[g.family]
    descriptions = check_descriptions(g.constraints)
    lines = [
        f"A {g.grid.height}x{g.grid.width} grid world drawn by aql.world.mapgen from what the "
        "paper's text fixes about Fig. 3",
        "(not the paper's map, which is lost: one draw from a prior over what the text leaves "
        "open).",
        f"family: {g.family} ({spec.description})",
        f"index: {g.index}",
        f"root seed: {g.root_seed}",
        f"draws: {g.draws} (proposals until one met every hard constraint)",
        f"constraints: {g.constraints.describe()}",
        "drawn (rows counted from 1 at the bottom, columns from 1 at the left, states in the "
        "paper's numbering):",
        *(f"  {name}: {_text_value(value)}" for name, value in g.parameters.items()),
        "hard checks:",
        *(f"  {name} ({descriptions[name]}): {g.checks[name]}" for name in CHECK_NAMES),
        "soft facts of the text (not required; see aql.world.features):",
        *(f"  {name}: {_text_value(g.features[name])}" for name in SOFT_FACTS),
        "other features (aql.world.features):",
        *(f"  {name}: {_text_value(value)}" for name, value in g.features.items()
          if name not in SOFT_FACTS),
        "One line per row, top row first: . free  S start  G goal (+100)  F fail (-100).",
    ]
    return "".join(f"# {line}\n" for line in lines) + g.grid.to_text()


def map_file_name(generated: GeneratedMap) -> str:
    """'<family>_<index:03d>.txt'."""
    return f"{generated.family}_{generated.index:03d}.txt"


INDEX_COLUMNS = ("file", "family", "index", "root_seed", "draws", "start_state", "goal_layout")


def index_rows(maps: list[GeneratedMap]) -> tuple[list[str], list[list]]:
    """The columns and rows of index.csv: one row per map, the features after the drawing
    facts (None written as an empty cell)."""
    feature_names = [n for n in maps[0].features if n not in INDEX_COLUMNS] if maps else []
    columns = [*INDEX_COLUMNS, *feature_names]
    rows = []
    for g in maps:
        row = [map_file_name(g), g.family, g.index, g.root_seed, g.draws,
               g.features["start_state"], g.parameters["goal_layout"]]
        row += ["" if g.features[n] is None else g.features[n] for n in feature_names]
        rows.append(row)
    return columns, rows


def index_text(maps: list[GeneratedMap]) -> str:
    """index.csv's text (:func:`index_rows`; '\\n' line ends)."""
    columns, rows = index_rows(maps)
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(columns)
    writer.writerows(rows)
    return buffer.getvalue()


# Writing is undone on failure. Every output file goes through a temporary beside it,
# '.<name>.tmp-<pid>', renamed over the file; a file that is already there is first kept
# under a second name, '.<name>.tmp-<pid>.old' (a hard link: no copy, no space), so that a
# failure can put it back. Both names start with '.<name>.tmp', the names a later run removes
# when the process of the pid in them is gone (a kill -9 leaves them behind).

class RolledBack(NamedTuple):
    """What :func:`write_maps` (or :func:`generate` with out_dir) left after a failure,
    attached to the exception it re-raises as its ``rolled_back`` attribute: nothing of the
    call is left in ``out_dir``; ``removed_folders`` (outermost first) are the folders it had
    made, and removed again."""

    out_dir: Path
    removed_folders: tuple[Path, ...]


class CleanupFailed(OSError):
    """Cleaning up after a write of maps failed: ``left`` names each path of the run still
    there, with the reason. Raised from the exception that ended the write, if any."""

    def __init__(self, out_dir: Path, left: list[str]):
        super().__init__(f"could not clean up after this run in {out_dir}: {'; '.join(left)}")
        self.out_dir = out_dir
        self.left = left


def _kept_name(path: Path) -> Path:
    """Where the file ``path`` held before this run is kept until the run is done: its
    temporary's name (:func:`aql.paths.temporary_name`) plus '.old'."""
    temporary = temporary_name(path)
    return temporary.with_name(f"{temporary.name}.old")


# '.<name>.tmp' (the name before the pid was part of it), '.<name>.tmp-<pid>' and
# '.<name>.tmp-<pid>.old'.
_TEMPORARY = re.compile(r"\.(?P<name>.+)\.tmp(?:-(?P<pid>[0-9]+)(?:\.old)?)?")


def _remove_stale_temporaries(out_dir: Path, names) -> None:
    """Remove the temporaries of ``names`` in ``out_dir`` that earlier runs left behind: every
    '.<name>.tmp*' of :data:`_TEMPORARY`'s form whose pid is no running process (those of a
    run still writing are left alone). Other files are never touched."""
    with os.scandir(out_dir) as entries:
        stale = [entry.name for entry in entries
                 if (match := _TEMPORARY.fullmatch(entry.name)) and match["name"] in names
                 and not entry.is_dir(follow_symlinks=False)
                 and not (match["pid"] and process_alive(int(match["pid"])))]
    for name in stale:
        (out_dir / name).unlink(missing_ok=True)


def missing_folders(folder: str | Path) -> list[Path]:
    """``folder`` and those of its parents that do not exist, outermost first: the folders
    writing into ``folder`` makes."""
    missing = []
    folder = Path(folder)
    while not folder.exists() and folder.parent != folder:
        missing.append(folder)
        folder = folder.parent
    return missing[::-1]


def _write_atomically(path: Path, text: str) -> None:
    """Write ``text`` (UTF-8, '\\n' line ends) to a temporary name beside ``path``, then rename
    it over ``path``, so that ``path`` is never half-written: it is either what it was or the
    whole new text. The temporary never outlives the call. An OSError while writing it names
    ``path``, the file asked for (the temporary is gone by then)."""
    with write_atomically(path) as temporary:
        try:
            temporary.write_text(text, encoding="utf-8", newline="\n")
        except OSError as error:
            if error.filename == str(temporary):
                error.filename = str(path)
            raise


def _keep(path: Path, kept: Path) -> None:
    """Keep the file (or symlink) ``path`` as ``kept`` too: a hard link, or a copy where the
    file system has none."""
    kept.unlink(missing_ok=True)  # a leftover of this pid's, from an earlier process
    try:
        os.link(path, kept, follow_symlinks=False)
    except NotImplementedError:
        shutil.copy2(path, kept, follow_symlinks=False)
    except OSError as error:
        if error.errno not in _NO_HARD_LINK:
            raise
        shutil.copy2(path, kept, follow_symlinks=False)


# What link() says where a file system has no hard links (or none for this file).
_NO_HARD_LINK = frozenset(getattr(errno, name) for name in
                          ("EPERM", "ENOTSUP", "EOPNOTSUPP", "EXDEV", "EMLINK", "ENOSYS")
                          if hasattr(errno, name))


def _undo_once(out_dir: Path, made: list[Path], existed: dict[str, bool], kept: dict[str, None],
               removed: list[Path]) -> list[str]:
    """One pass of undoing a failed write (see :func:`write_maps`); it can be repeated, each
    pass doing what the ones before left. Returns 'path: reason' for each thing it could not
    undo; adds each folder it removed to ``removed``."""
    left = []

    def attempt(path: Path, action) -> None:
        try:
            action()
        except OSError as error:
            left.append(f"{path}: {error.strerror or error}")

    for name, was_there in existed.items():  # the files the run started on
        path = out_dir / name
        temporary, old = temporary_name(path), _kept_name(path)
        attempt(temporary, lambda: temporary.unlink(missing_ok=True))
        if name in kept:  # put the old file back (a no-op but for the name if not yet replaced)
            def put_back():
                if os.path.lexists(old):
                    os.replace(old, path)
                    old.unlink(missing_ok=True)  # rename(a, b) of two links to one file keeps a
            attempt(path, put_back)
        elif was_there:  # not replaced yet: drop a link or copy that may have been started
            attempt(old, lambda: old.unlink(missing_ok=True))
        else:  # a file this run made anew
            attempt(path, lambda: path.unlink(missing_ok=True))
    for folder in reversed(made):
        try:
            folder.rmdir()
        except FileNotFoundError:  # never made, or removed by a pass before
            pass
        except OSError as error:
            left.append(f"{folder}: {error.strerror or error}")
        else:
            removed.append(folder)
    return left


def _undo(out_dir: Path, made: list[Path], existed: dict[str, bool], kept: dict[str, None],
          removed: list[Path]) -> list[str]:
    """Undo a failed write; a Ctrl-C or SIGTERM meanwhile does not cut it short (the pass is
    repeated). What could not be undone, as 'path: reason'."""
    while True:
        try:
            return _undo_once(out_dir, made, existed, kept, removed)
        except KeyboardInterrupt:
            continue


def _drop_kept(out_dir: Path, kept: dict[str, None]) -> tuple[list[str], KeyboardInterrupt | None]:
    """Remove the old files kept while a write was under way, once every new file is in place;
    a Ctrl-C or SIGTERM meanwhile does not cut it short but is returned, for the caller to
    raise. What could not be removed, as 'path: reason', and the interrupt (None if none)."""
    stop = None
    while True:
        left = []
        try:
            for name in kept:
                old = _kept_name(out_dir / name)
                try:
                    old.unlink(missing_ok=True)
                except OSError as error:
                    left.append(f"{old}: {error.strerror or error}")
            return left, stop
        except KeyboardInterrupt as again:
            stop = again


def write_maps(maps: list[GeneratedMap], out_dir: str | Path) -> Path:
    """Write every map to out_dir/<family>_<index:03d>.txt and out_dir/index.csv; return the
    folder. out_dir and any missing parents are made.

    Each file is written to a temporary '.<name>.tmp-<pid>' beside it and renamed into place,
    so it is never half-written. Temporaries of these names that earlier runs left behind
    (a kill -9) are removed first, unless their pid is a running process.

    All or nothing: if anything fails before the last file is renamed into place — an OSError
    such as a full disk, a Ctrl-C or SIGTERM (KeyboardInterrupt), any other exception — what
    the call did is undone before the exception propagates: no temporary is left, each file it
    made anew is removed, each file it overwrote is put back as it was (it is kept under a
    second name, a hard link, until the last file is in place), and each folder it made is
    removed. Files that were there before are never removed. The exception then carries
    ``rolled_back`` (:class:`RolledBack`). A failure after the last rename (while the kept
    old files are removed) finishes removing them and propagates without ``rolled_back``:
    every new file is in place. If cleaning up fails itself, :class:`CleanupFailed` (an
    OSError naming what is left) is raised from the exception instead. A second Ctrl-C or
    SIGTERM while cleaning up does not cut it short.
    """
    out_dir = Path(out_dir)
    made: list[Path] = []  # the folders to make (all are removed again on failure)
    existed: dict[str, bool] = {}  # output -> whether it was there, set before it is touched
    kept: dict[str, None] = {}  # outputs whose old file is kept (set once it is), in order
    removed: list[Path] = []
    done = False  # every new file in place: from here on a failure finishes instead of undoing
    try:
        made[:] = missing_folders(out_dir)
        outputs = [(map_file_name(g), g) for g in maps] + [("index.csv", None)]
        for folder in made:
            folder.mkdir(exist_ok=True)
        if not made:
            _remove_stale_temporaries(out_dir, {name for name, _ in outputs})
        for name, g in outputs:
            path = out_dir / name
            text = index_text(maps) if g is None else map_text(g)
            existed[name] = os.path.lexists(path)
            if existed[name]:
                _keep(path, _kept_name(path))
                kept[name] = None
            _write_atomically(path, text)
        done = True
        left, stop = _drop_kept(out_dir, kept)
    except BaseException as error:
        if done:
            left, _ = _drop_kept(out_dir, kept)
            if left:
                raise CleanupFailed(out_dir, left) from error
            raise
        left = _undo(out_dir, made, existed, kept, removed)
        if left:
            raise CleanupFailed(out_dir, left) from error
        error.rolled_back = RolledBack(out_dir, tuple(reversed(removed)))
        raise
    if left:
        raise CleanupFailed(out_dir, left) from stop
    if stop is not None:  # came too late to stop anything: every new file is in place
        raise stop
    return out_dir


def generate(count: int, root_seed: int, families: list[str] | None = None,
             constraints: Constraints = PAPER_CONSTRAINTS,
             out_dir: str | Path | None = None) -> list[GeneratedMap]:
    """``count`` maps of each family (default: every family of :data:`FAMILIES`), indices 0 to
    count - 1, in family order; written to ``out_dir`` (:func:`write_maps`: all or nothing) if
    given, after every map is drawn.

    Every argument and every family's constraints are checked before the first draw. With
    ``out_dir``, an exception before the writing (a bad argument, a Ctrl-C while drawing)
    carries ``rolled_back`` (nothing was written) as one from :func:`write_maps` does.
    """
    try:
        if not (_is_int(count) and count >= 1):
            raise MapGenerationError(f"count must be an integer >= 1, got {count!r}")
        names = list(dict.fromkeys(FAMILIES if families is None else families))
        if not names:
            raise MapGenerationError(f"no family given; known: {', '.join(FAMILIES)}")
        for name in names:
            raise_if_impossible(constraints, family_named(name))
        _check_seed_and_index(0, root_seed)
        maps = [generate_map(name, index, root_seed, constraints)
                for name in names for index in range(count)]
    except BaseException as error:
        if out_dir is not None:
            error.rolled_back = RolledBack(Path(out_dir), ())
        raise
    if out_dir is not None:
        write_maps(maps, out_dir)
    return maps
