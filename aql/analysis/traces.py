"""Fig. 2's numbers: the window of episodes n-3 .. n+1 like the paper's, and where a run's fail moves end.

The traces are real: :func:`aql.run` with ``trace_window=(n - 3, n + 1)``
records every step of those episodes and the pF each pair was given when its
episode failed. :func:`choose_n` picks the window and :func:`window_episodes`
summarises it per episode; :func:`aql.world.grid.wall_cells` and
:func:`wall_summary` measure, over a run's whole trace, where its fail moves end
(a cell of a fail wall or a single fail cell) and how far up the map its episodes get.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import pandas as pd

from .. import paper
from ..learners.equations import trace_length
from ..world.grid import GridMap, wall_cells
from ..world.transitions import build_world

# The paper's Fig. 2: episodes n-3 .. n+1 end fail, goal, fail, fail, goal.
PAPER_PATTERN = paper.FIG2_PATTERN
OFFSETS = (-3, -2, -1, 0, 1)


def choose_n(outcomes: Sequence[str], pattern: Sequence[str] = PAPER_PATTERN) -> tuple[int, int]:
    """The episode n whose window n-3 .. n+1 best matches ``pattern``, and its number of mismatches.

    ``outcomes[k]`` is the outcome ('goal', 'fail', 'truncated') of episode
    k + 1. The rule: the first n (4 <= n <= episodes - 1) whose window has
    the fewest episodes whose outcome differs from ``pattern``; 0 mismatches
    is the paper's pattern itself.
    """
    outcomes = np.asarray(outcomes, dtype=object)
    target = np.asarray(pattern, dtype=object)
    if len(outcomes) < len(target):
        raise ValueError(f"need at least {len(target)} episodes, got {len(outcomes)}")
    best_n, best_miss = -1, len(target) + 1
    for n in range(4, len(outcomes)):
        miss = int((outcomes[n - 4 : n + 1] != target).sum())
        if miss < best_miss:
            best_n, best_miss = n, miss
            if miss == 0:
                break
    return best_n, best_miss


def window_episodes(trace: pd.DataFrame, outcomes: Sequence[str], n: int, grid: GridMap,
                    c: int = 3) -> pd.DataFrame:
    """One row per episode n-3 .. n+1 of a recorded ``trace`` (paper numbering).

    Columns: episode, label ('n-3' ...), outcome, m (pairs in the episode),
    l (eq. (4) for a fail episode, else -1), end_state (the state the last
    pair entered), blamed (pairs given a pF),
    first_blamed / last_blamed (their 1-based positions i in the episode).
    """
    rows = []
    for offset in OFFSETS:
        episode = n + offset
        steps = trace[trace["episode"] == episode].sort_values("step")
        if steps.empty:
            raise ValueError(f"episode {episode} is not in the trace")
        last = steps.iloc[-1]
        end_state = int(last["next_state"])
        blamed = steps[steps["p_fail"].notna()]
        rows.append({
            "episode": episode,
            "label": "n" if offset == 0 else f"n{offset:+d}",
            "outcome": str(outcomes[episode - 1]),
            "m": len(steps),
            "l": int(trace_length(len(steps), c)) if str(outcomes[episode - 1]) == "fail" else -1,
            "end_state": end_state,
            "blamed": len(blamed),
            "first_blamed": int(blamed["step"].min()) if len(blamed) else 0,
            "last_blamed": int(blamed["step"].max()) if len(blamed) else 0,
        })
    return pd.DataFrame(rows)


def wall_rows(grid: GridMap) -> list[int]:
    """The rows (0-based, from the bottom) that hold wall cells, bottom first."""
    return sorted({int(grid.cell_of(int(s))[0]) for s in np.flatnonzero(wall_cells(grid))})


def wall_summary(trace: pd.DataFrame, grid: GridMap) -> dict:
    """Where the fail moves of a recorded ``trace`` (paper numbering, any episodes) end, and how high
    its episodes get.

    Returns: ``fail_moves`` (steps entering a fail cell), ``into_wall`` and
    ``into_single`` (of those, into a wall cell / a single fail cell),
    ``into_wall_row`` ({row: moves into that row's wall cells}), ``episodes``,
    ``episodes_above`` ({row: episodes that visit a row above that wall's row}),
    ``highest_row`` (the highest row any episode visits), rows 0-based from the bottom.
    """
    world = build_world(grid)
    walls = wall_cells(grid)
    rows_of_walls = wall_rows(grid)
    state = trace["state"].to_numpy() - 1
    entered = trace["next_state"].to_numpy() - 1
    into_fail = world.is_fail[entered]
    into_wall = into_fail & walls[entered]
    entered_row = entered // grid.width
    row = np.maximum(state // grid.width, entered_row)  # the highest row a step touches
    highest = pd.Series(row).groupby(trace["episode"].to_numpy()).max()
    return {
        "fail_moves": int(into_fail.sum()),
        "into_wall": int(into_wall.sum()),
        "into_single": int((into_fail & ~into_wall).sum()),
        "into_wall_row": {r: int((into_wall & (entered_row == r)).sum()) for r in rows_of_walls},
        "episodes": int(len(highest)),
        "episodes_above": {r: int((highest > r).sum()) for r in rows_of_walls},
        "highest_row": int(highest.max()) if len(highest) else -1,
    }
