"""The tables a figure notebook computes from runs before it draws them, worked out by hand on a
few seeds (aql.figures.*)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from aql.analysis.q_values import pair_summaries
from aql.learners.record import pair_column

PAIR = (394, 1)


def fig5_runs(q_by_seed, updates_by_seed):
    """One tracked pair: QN and its update count after each episode, per seed."""
    rows = []
    for seed, (q, updates) in enumerate(zip(q_by_seed, updates_by_seed)):
        for episode, (value, count) in enumerate(zip(q, updates), start=1):
            rows.append({"seed": seed, "episode": episode, pair_column("q", PAIR): value,
                         pair_column("updates", PAIR): count})
    return pd.DataFrame(rows).sample(frac=1.0, random_state=0)  # the summary must not rely on row order


PAIRS = pd.DataFrame([{"pair": "Q(394,1)", "state": 394, "action": 1, "optimal": 100.0,
                       "paper: Q-learning never visited": True}])


def test_pair_summaries_count_a_seed_that_never_converges_as_later_than_any():
    # seed 0 settles at 100 from episode 3, seed 1 from episode 2, seed 2 is never updated
    frame = fig5_runs([[0, 50, 100, 100], [0, 100, 100, 100], [0, 0, 0, 0]],
                      [[0, 1, 2, 3], [1, 2, 3, 4], [0, 0, 0, 0]])
    example = np.array([[0.0], [50.0], [100.0], [100.0]])
    table, (summary,) = pair_summaries(frame, "ql", example, PAIRS, tolerance=0.01)
    assert summary["never_updated"] == 1 and summary["paper_never_visited"]
    assert summary["first_update_median_episode"] == 1.5  # seeds 0 and 1: episodes 2 and 1
    assert summary["seeds_converged"] == 2
    assert summary["converged_from_median_episode"] == 2.5  # (3 + 2) / 2, the seeds that converge
    assert summary["converged_from_median_all_episode"] == 3.0  # median of 3, 2 and "later than any"
    assert summary["final_q_median"] == 100.0 and summary["final_q_q1"] == 50.0  # finals 100, 100, 0
    # the per-episode medians, over seeds: episode 2 has 50, 100, 0
    assert table.loc[table["episode"] == 2, "median"].item() == 50.0
    assert list(table["seeds_updated"]) == [1, 2, 2, 2]


def test_pair_summaries_say_never_when_most_seeds_never_converge():
    frame = fig5_runs([[0, 50, 100, 100], [0, 0, 0, 0], [0, 90, 0, 0]], [[0, 1, 2, 3], [0, 0, 0, 0], [0, 1, 2, 3]])
    _, (summary,) = pair_summaries(frame, "aql", np.zeros((4, 1)), PAIRS, tolerance=0.01)
    assert summary["seeds_converged"] == 1 and summary["converged_from_median_episode"] == 3.0
    assert math.isnan(summary["converged_from_median_all_episode"])  # median of 3 and two "never"
    assert not summary["paper_never_visited"]  # the paper's remark is about Q-learning


def test_pair_summaries_say_never_when_exactly_half_never_converge():
    """Two seeds, one settling from episode 2: the median of 2 and "later than any" is no episode."""
    frame = fig5_runs([[0, 100, 100], [0, 0, 0]], [[1, 2, 3], [0, 0, 0]])
    _, (summary,) = pair_summaries(frame, "ql", np.zeros((3, 1)), PAIRS, tolerance=0.01)
    assert summary["converged_from_median_episode"] == 2.0
    assert math.isnan(summary["converged_from_median_all_episode"])


def test_fig5_verdict_compares_every_seed_medians_and_counts_never_as_later():
    """Three pairs: Q(1,1) both converge (300 vs 250: earlier by 50); Q(2,1) Q-learning never, the
    accelerated algorithm 200 (earlier, no margin); Q(3,1) both never (left out). A comparison over the
    converged seeds alone would have Q-learning's Q(2,1) at 100 and call it faster there."""
    from aql.report import verdicts
    from aql.analysis.convergence import PAPER

    nan = float("nan")
    rows = []
    for variant, medians in (("ql", (300.0, nan, nan)), ("aql", (250.0, 200.0, nan))):
        for pair, median, survivors in zip(("Q(1,1)", "Q(2,1)", "Q(3,1)"), medians, (290.0, 100.0, nan)):
            rows.append({"variant": variant, "pair": pair, "seeds": 10, "never_updated": 0,
                         "seeds_converged": 10 if median == median else 2, "converged_from_median_episode": survivors,
                         "converged_from_median_all_episode": median, "optimal": 50.0, "final_q_median": 50.0,
                         "final_updates_median": 3.0})
    never = pd.DataFrame(rows)
    pairs = pd.DataFrame({"pair": ["Q(1,1)", "Q(2,1)", "Q(3,1)"], "optimal": 50.0, "avoiding_path_length": 33})
    frame = pd.DataFrame({"seed": range(10), "episode": 500, "outcome": "goal", "greedy_steps": 33})
    text = verdicts.fig5_q_values(
        never, pairs, {"ql": frame, "aql": frame}, paper_pairs=["Q(1,1)"], goal_entries=["a", "b"],
        beside_fail=[], beside_unreachable=[], fail_under_goals=False, fail_pair=None, one_fail_update=-90.0,
        tau_min=1.0, q_init=0.0, tolerance=0.01, shortest=33, paper=PAPER).text
    assert ("earlier for 2 pair(s): Q(1,1) (250 vs 300; 10 vs 10 seeds), Q(2,1) (200 vs never; 10 vs 2 seeds); "
            "not earlier for 0: none; and 1 pair(s) are left out") in text
    assert "holds here under the default readings, by 50 to 50 episodes where it is earlier and both medians" in text
