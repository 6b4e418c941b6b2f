"""What a run leaves in a sweep's table: one row of numbers per run.

:func:`run_row` condenses a :class:`~aql.learners.record.RunRecord` into the
numbers the paper reports and the ones its claims need (the columns are
listed in :data:`ROW_COLUMNS` with what each means). The chosen per-episode
records (the greedy length of every episode, say) are
:func:`aql.learners.record.episode_arrays`, stored as list columns.
"""

from __future__ import annotations

from ..config import PAPER_TRACKED_PAIRS
from ..learners.convergence import (
    convergence_episode,
    first_episode_where,
    last_episode_where,
    success_convergence_episode,
)
from ..learners.protocol import FAIL, GOAL, GREEDY_ENDS, TRUNCATED
from ..learners.record import RunRecord, pair_column

# Every column of a run's row: name -> what it is.
ROW_COLUMNS = {
    "seed": "the run's seed (its random streams: aql.learners.record.generators)",
    "convergence_stable": "first episode from which the greedy length stays at its final value "
                          "(METHOD.md #12 'stable'); NaN if the last greedy run fails",
    "convergence_first_goal": "first episode whose greedy run reaches a goal (#12 'first_goal')",
    "convergence_success": "first episode from which the greedy runs' success rate stays >= 0.9 "
                           "(METHOD.md #21; the stochastic world's rule)",
    "final_greedy_steps": "greedy length after the last episode (greedy_cap if it does not "
                          "reach a goal, METHOD.md #11)",
    "final_greedy_end": "how the last greedy run ended: goal, fail, loop or cap",
    "final_sum_q_normal": "sum of QN along the last greedy path (METHOD.md #13), NaN if no goal",
    "final_sum_q_total": "sum of QT along the last greedy path, NaN if no goal",
    "final_success": "share of the last episode's greedy runs reaching a goal",
    "final_mean_steps": "their mean length (NaN if none did)",
    "train_steps": "training steps over all episodes",
    "fail_moves": "moves into a fail state over all episodes",
    "goal_episodes": "training episodes ending at a goal",
    "fail_episodes": "training episodes ending in failure",
    "truncated_episodes": "training episodes cut at max_steps without failure",
    "first_goal_episode": "first training episode reaching a goal (NaN if none)",
    "last_fail_episode": "last training episode ending in failure (NaN if none)",
    "pairs_visited": "distinct state-action pairs taken in training",
    "states_visited": "distinct states left in training",
    "pairs_updated": "distinct pairs whose QN eq. (1) updated",
    "fails_foreseen": "fail moves whose pair was already blamed (pF > 0) when taken",
    "fails_feared": "fail moves whose pair already had QN < 0 when taken",
}
SUCCESS_THRESHOLD = 0.9  # METHOD.md #21


def pair_columns(pairs=PAPER_TRACKED_PAIRS) -> dict[str, str]:
    """The columns of the tracked pairs: eq. (1) updates in the run, episode of the first."""
    columns = {}
    for pair in pairs:
        label = f"Q({pair[0]},{pair[1]})"
        columns[pair_column("updates", pair)] = f"eq. (1) updates of {label} in the whole run"
        columns[pair_column("first_update", pair)] = (
            f"episode of the first update of {label} (NaN if never)")
    return columns


def run_row(record: RunRecord) -> dict:
    """The row of one run (see :data:`ROW_COLUMNS` and :func:`pair_columns`)."""
    cap = record.config.greedy_cap
    outcome = record.outcome
    last = len(outcome) - 1
    row = {
        "seed": record.seed,
        "convergence_stable": convergence_episode(record.greedy_steps, cap, "stable"),
        "convergence_first_goal": convergence_episode(record.greedy_steps, cap, "first_goal"),
        "convergence_success": success_convergence_episode(record.greedy_success,
                                                           SUCCESS_THRESHOLD),
        "final_greedy_steps": int(record.greedy_steps[last]),
        "final_greedy_end": GREEDY_ENDS[int(record.greedy_end[last])],
        "final_sum_q_normal": float(record.greedy_sum_q_normal[last]),
        "final_sum_q_total": float(record.greedy_sum_q_total[last]),
        "final_success": float(record.greedy_success[last]),
        "final_mean_steps": float(record.greedy_mean_steps[last]),
        "train_steps": int(record.train_steps.sum()),
        "fail_moves": int(record.train_fails.sum()),
        "goal_episodes": int((outcome == GOAL).sum()),
        "fail_episodes": int((outcome == FAIL).sum()),
        "truncated_episodes": int((outcome == TRUNCATED).sum()),
        "first_goal_episode": first_episode_where(outcome == GOAL),
        "last_fail_episode": last_episode_where(outcome == FAIL),
        "pairs_visited": int((record.visits > 0).sum()),
        "states_visited": int((record.visits.sum(axis=1) > 0).sum()),
        "pairs_updated": int((record.updates > 0).sum()),
        "fails_foreseen": int(record.fails_foreseen.sum()),
        "fails_feared": int(record.fails_feared.sum()),
    }
    for j, pair in enumerate(record.tracked_pairs):
        updates = record.tracked_updates[:, j]
        row[pair_column("updates", pair)] = int(updates[last])
        row[pair_column("first_update", pair)] = first_episode_where(updates > 0)
    return row
