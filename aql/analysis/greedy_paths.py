"""The final greedy path of a run, one row per action, and the values the greedy rule follows (Fig. 6).

The path is the protocol's own last greedy run (:attr:`aql.learners.record.RunRecord.final_path`,
ended as :attr:`~aql.learners.record.RunRecord.greedy_end` says), laid out one row per
action by :func:`path_table`; :func:`check_greedy_path` holds it to
:func:`aql.learners.protocol.greedy_path` run again on the final tables with the run's
Config. :func:`value_map` gives, per state, the value the greedy rule follows
and its greedy action; :func:`failure_facts` the counts a note on a failed panel
may state.

Two words for the values along a path. They have *settled* when each equals
goal_reward * gamma**k, k the actions still to take on this path after it: the
values eq. (1) reaches when the run keeps following this path. They have
*converged* when each equals its optimal value, goal_reward * gamma**k with k
the fewest actions from the state the move leads to into a goal: on a path
longer than the shortest, values settle without converging.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..learners.protocol import GOAL as OUTCOME_GOAL
from ..learners.protocol import GREEDY_ENDS, greedy_path
from ..world.grid import FAIL, GOAL, REWARD_FAIL, REWARD_GOAL, GridMap, distance_to_goal
from ..world.transitions import build_world

ENDS = GREEDY_ENDS
PATH_COLUMNS = ["step", "state", "action", "next_state", "q_normal", "q_fail", "q_total", "p_fail",
                "ties"]


def followed_values(q_normal: np.ndarray, q_fail: np.ndarray, config) -> np.ndarray:
    """The table the greedy run takes its argmax of: QT = QN + QF, or QN (``config.greedy_values``)."""
    return q_normal + q_fail if config.greedy_values == "total" else q_normal


def path_table(record, grid: GridMap) -> tuple[pd.DataFrame, str]:
    """The protocol's last greedy run of ``record`` as one row per action (paper numbering).

    Columns: step, state, action, next_state, q_normal, q_fail, q_total,
    p_fail of the pair taken, ``ties`` (how many valid actions of the state
    share the largest followed value), ``optimal_q`` (the pair's optimal value: the goal reward
    into a goal, the fail reward into a fail state, else goal_reward * gamma**d with d the
    fewest actions from the next state into a goal) and, when the run ends at a goal, k =
    actions still to take after this one and ``settled_q`` = goal_reward * gamma**k, the
    value along this path. Returns the table and how the run ended ('goal',
    'fail', 'loop', 'cap'). A greedy run that restarts from S after a fail
    state (``greedy_on_fail='restart'``) takes its next action from S.
    """
    config = record.config
    world = build_world(grid)
    table = followed_values(record.q_normal, record.q_fail, config)
    states = [int(s) for s in record.final_path]
    rows = []
    for i in range(len(states) - 1):
        s = states[i] if (i == 0 or not world.is_fail[states[i]]) else world.start
        s_next = states[i + 1]
        moves = np.flatnonzero(world.valid[s] & (world.intended()[s] == s_next))
        if len(moves) != 1:
            raise ValueError(f"greedy path step {i + 1}: state {s + 1} -> {s_next + 1} is not one move")
        a = int(moves[0])
        valid = np.flatnonzero(world.valid[s])
        rows.append({"step": i + 1, "state": s + 1, "action": a + 1, "next_state": s_next + 1,
                     "q_normal": record.q_normal[s, a], "q_fail": record.q_fail[s, a],
                     "q_total": record.q_normal[s, a] + record.q_fail[s, a],
                     "p_fail": record.p_fail[s, a],
                     "ties": int((table[s, valid] == table[s, valid].max()).sum())})
    path = pd.DataFrame(rows, columns=PATH_COLUMNS)
    distance = distance_to_goal(grid)
    nxt = path["next_state"].to_numpy(dtype=int) - 1
    kinds = grid.cells.ravel()[nxt] if len(path) else np.array([], dtype="<U1")
    path["optimal_q"] = np.where(kinds == GOAL, REWARD_GOAL, np.where(
        kinds == FAIL, REWARD_FAIL, np.where(distance[nxt] >= 0,
                                             REWARD_GOAL * config.gamma ** distance[nxt].astype(float), np.nan)))
    end = GREEDY_ENDS[int(record.greedy_end[-1])]
    if end == "goal":
        path["k"] = len(path) - path["step"]
        path["settled_q"] = REWARD_GOAL * config.gamma ** path["k"].astype(float)
    else:
        path["k"] = np.nan
        path["settled_q"] = np.nan
    return path, end


def check_greedy_path(record, grid: GridMap) -> bool:
    """Hold the recorded last greedy run to :func:`aql.learners.protocol.greedy_path` on the final tables.

    With ``greedy_ties='lowest'`` the rule is deterministic, so the states and
    the end must be the same (raises AssertionError otherwise) and it returns
    True; with random ties a rerun draws other ties, so it checks nothing and
    returns False. Either way the recorded length must be the path's when it
    reached a goal, and the cap (METHOD.md #11) when it did not.
    """
    config = record.config
    end = GREEDY_ENDS[int(record.greedy_end[-1])]
    actions = len(record.final_path) - 1
    recorded = int(record.greedy_steps[-1])
    assert recorded == (actions if end == "goal" else config.greedy_cap), (recorded, actions, end)
    if config.greedy_ties != "lowest":
        return False
    settings = config.settings(accelerated=record.algorithm == "aql")
    states, again = greedy_path(build_world(grid), record.q_normal, record.q_fail, settings)
    assert again == end and np.array_equal(states, record.final_path), (again, end)
    return True


def failure_facts(record) -> dict:
    """What a note on a run whose greedy run fails may state, counted from the run."""
    return {
        "training_goals": int((record.outcome == OUTCOME_GOAL).sum()),
        "episodes": int(len(record.outcome)),
        "q_normal_zero": int((record.q_normal == 0).sum()),
        "pairs": int(record.q_normal.size),
        "q_normal_all_zero": bool((record.q_normal == 0).all()),
        "blamed": int((record.p_fail > 0).sum()),
    }


def value_map(q_normal: np.ndarray, q_fail: np.ndarray, grid: GridMap, config) -> pd.DataFrame:
    """Per state (paper numbering): max QT over valid actions, the greedy action of ``config``'s
    rule (argmax of the followed values, the lowest action number among ties), whether all valid
    actions tie on the followed values."""
    world = build_world(grid)
    q_total = np.where(world.valid, q_normal + q_fail, -np.inf)
    followed = np.where(world.valid, followed_values(q_normal, q_fail, config), -np.inf)
    best = np.argmax(followed, axis=1)
    top = followed[np.arange(grid.n_states), best]
    n_valid = world.valid.sum(axis=1)
    n_top = (followed == top[:, None]).sum(axis=1)
    return pd.DataFrame({
        "state": np.arange(grid.n_states) + 1,
        "kind": [grid.kind(s) for s in range(grid.n_states)],
        "max_q_total": q_total.max(axis=1),
        "greedy_action": best + 1,
        "all_tie": n_top == n_valid,
    })
