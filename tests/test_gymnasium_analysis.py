"""aql.analysis.gymnasium_envs: the spec's parts, curves over seeds, convergence per world, the verdict."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from aql.analysis import gymnasium_envs as g
from aql.paths import SWEEPS_DIR
from aql.world.external import cliff_walking_world, frozen_lake_world
from aql.world.transitions import shortest_world_path

DEFAULT, ALT = "default readings", "alt reading"


def make_runs(conv: dict, *, map_name="lake", rollouts=1, episodes=50, optimum=4, success=None,
              fails=None) -> pd.DataFrame:
    """Per-run rows as a sweep's table has them: ``conv[(algorithm, reading)]`` lists each seed's
    convergence episode (NaN: never); a run that converges reaches the goal at the optimum."""
    rows = []
    for (algorithm, reading), episodes_of in conv.items():
        for seed, c in enumerate(episodes_of):
            never = math.isnan(c)
            share = np.full(episodes, 0.0 if never else 1.0) if success is None else success[(algorithm, reading)][seed]
            rows.append({
                "map": map_name, "reading": reading, "algorithm": algorithm, "seed": seed,
                "episodes": episodes, "greedy_rollouts": rollouts, "optimum": optimum,
                "convergence_stable": np.nan if rollouts > 1 else c,
                "convergence_success": c,
                "final_greedy_end": "loop" if never else "goal",
                "final_greedy_steps": 1000 if never else optimum,
                "final_mean_steps": np.nan if never else optimum + 0.5,
                "final_success": float(share[-1]),
                "fail_moves": (fails or {}).get((algorithm, reading), 5),
                "train_steps": 100, "goal_episodes": 3, "first_goal_episode": 2.0,
                "episode_greedy_steps": np.full(episodes, 1000 if never else optimum),
                "episode_greedy_success": np.asarray(share, dtype=float),
                "episode_train_fails": np.ones(episodes),
            })
    return pd.DataFrame(rows)


# --- the spec's parts --------------------------------------------------------------------

def test_the_committed_spec_gives_each_world_its_conventions():
    from aql.runs.spec import load_spec

    spec = load_spec(SWEEPS_DIR / "gymnasium_envs.yaml")
    assert spec.algorithms == ("ql", "aql") and len(spec.seeds) == 100 and spec.root_seed == 2008
    points = spec.points()
    for point in points:
        assert point.config.episodes == 500 and point.config.tau_max == 200.0
        assert point.config.alpha == point.config.gamma == 0.9
    cliff = [p for p in points if p.source.name == "cliff_walking"]
    lakes = [p for p in points if p.source.name.startswith("frozen_lake")]
    assert cliff and {p.config.fail_ends_episode for p in cliff} == {False}
    assert {p.config.fail_ends_episode for p in lakes} == {True}
    slippery = [p for p in lakes if p.source.name == "frozen_lake_8x8_slippery"]
    assert {p.config.greedy_rollouts for p in slippery} == {20}
    assert {p.config.greedy_rollouts for p in lakes if p not in slippery} == {1}

# --- per run ------------------------------------------------------------------------------

def test_with_convergence_takes_each_worlds_rule_and_final_length():
    det = make_runs({("ql", DEFAULT): [3.0, np.nan]})
    sto = make_runs({("ql", DEFAULT): [4.0, np.nan]}, rollouts=20, map_name="slippery")
    out = g.with_convergence(pd.concat([det, sto], ignore_index=True))
    assert out["convergence"].tolist()[:1] == [3.0] and math.isnan(out["convergence"].iloc[1])
    assert out["convergence"].iloc[2] == 4.0
    assert out["rule"].tolist() == ["#12 stable"] * 2 + ["#21 success >= 0.9"] * 2
    assert out["final_length"].iloc[0] == 4 and math.isnan(out["final_length"].iloc[1])
    assert out["final_length"].iloc[2] == 4.5  # the mean length of the successful greedy runs


def test_learning_curves_give_quartiles_per_episode_and_skip_nan():
    runs = pd.DataFrame({"map": "m", "reading": DEFAULT, "algorithm": "ql",
                         "episode_x": [np.array([1.0, np.nan]), np.array([3.0, 2.0]), np.array([5.0, 4.0])]})
    curves = g.learning_curves(runs, "x")
    assert curves["episode"].tolist() == [1, 2]
    assert curves["median"].tolist() == [3.0, 3.0]
    assert curves["q1"].iloc[0] == 2.0 and curves["q3"].iloc[0] == 4.0
    assert curves["runs_counted"].tolist() == [3, 2] and curves["runs"].tolist() == [3, 3]
    assert list(curves.columns[:3]) == ["map", "reading", "algorithm"]
    with pytest.raises(KeyError, match="not recorded"):
        g.learning_curves(runs, "y")


def test_cumulative_and_late_success():
    runs = make_runs({("ql", DEFAULT): [2.0]}, episodes=4,
                     success={("ql", DEFAULT): [np.array([0.0, 0.5, 1.0, 0.5])]})
    assert g.cumulative(runs, "train_fails")["episode_train_fails_so_far"].iloc[0].tolist() == [1, 2, 3, 4]
    assert g.late_success(runs, 2).iloc[0] == 0.75


# --- per world ----------------------------------------------------------------------------

def test_world_summary_counts_a_never_converging_run_as_later_than_any():
    runs = make_runs({("ql", DEFAULT): [2.0, 3.0, 4.0], ("aql", DEFAULT): [1.0, np.nan, np.nan]})
    s = g.world_summary(runs).set_index("algorithm")
    assert s.loc["ql", "convergence_median"] == 3.0
    assert math.isnan(s.loc["aql", "convergence_median"])  # the median run never converges
    assert s.loc["aql", "converged"] == 1 and s.loc["aql", "share_converged"] == pytest.approx(1 / 3)
    assert s.loc["aql", "final_runs"] == 1 and s.loc["aql", "final_at_optimum"] == 1
    assert s.loc["ql", "final_length_median"] == 4 and s.loc["ql", "optimum"] == 4


def test_comparison_pairs_seeds_and_says_whether_it_carries_over():
    n = 12
    runs = make_runs({("ql", DEFAULT): [20.0] * n, ("aql", DEFAULT): [10.0] * n,
                      ("ql", ALT): [20.0] * n, ("aql", ALT): [30.0] * n})
    comp = g.comparison(runs).set_index("reading")
    assert comp.loc[DEFAULT, "faster"] == "aql" and comp.loc[DEFAULT, "aql_first"] == 1.0
    assert comp.loc[DEFAULT, "median_difference"] == 10.0 and comp.loc[DEFAULT, "wilcoxon_p"] < 0.05
    assert g.carries_over(comp.loc[DEFAULT]) == "yes"
    assert comp.loc[ALT, "faster"] == "ql" and g.carries_over(comp.loc[ALT]) == "no, slower"


def test_carries_over_without_a_clear_difference_or_with_neither_converging():
    base = {"faster": "aql", "wilcoxon_p": 0.4, "aql_first": 0.5, "ql_first": 0.4,
            "ql_median": 20.0, "aql_median": 19.0}
    assert g.carries_over(base) == "no clear difference"
    assert g.carries_over({**base, "faster": "neither"}) == "no, neither converges"
    assert g.carries_over({**base, "ql_median": float("nan")}) == "yes"
    assert g.carries_over({**base, "faster": "ql", "aql_median": float("nan")}) == "no, slower"


def test_comparison_needs_both_algorithms():
    with pytest.raises(ValueError, match="needs both algorithms"):
        g.comparison(make_runs({("ql", DEFAULT): [1.0, 2.0]}))


@pytest.mark.parametrize("ql, aql, expected", [
    (10.0, 5.0, "aql"), (5.0, 10.0, "ql"), (5.0, 5.0, "tie"), (math.nan, 5.0, "aql"),
    (5.0, math.nan, "ql"), (math.nan, math.nan, "neither"),
])
def test_faster_of(ql, aql, expected):
    assert g.faster_of(ql, aql) == expected


def test_converged_by_episode_is_the_share_converged_so_far():
    runs = make_runs({("ql", DEFAULT): [2.0, 3.0, np.nan, np.nan]}, episodes=4)
    by = g.converged_by_episode(runs)
    assert by["share_converged"].tolist() == [0.0, 0.25, 0.5, 0.5]


def test_success_spread_against_the_binomial_spread():
    flat = np.full(6, 0.5)
    jumpy = np.array([0.0, 1.0, 0.0, 1.0, 0.0, 1.0])
    runs = make_runs({("ql", DEFAULT): [np.nan, np.nan]}, rollouts=4, episodes=6,
                     success={("ql", DEFAULT): [flat, jumpy]})
    s = g.success_spread(runs, window=4).iloc[0]
    assert s["late_success_mean"] == 0.5
    assert s["seed_spread"] == pytest.approx((0.0 + 0.5) / 2)
    assert s["binomial_spread"] == pytest.approx(math.sqrt(0.25 / 4))
    with pytest.raises(ValueError, match="window"):
        g.success_spread(runs, window=7)


@pytest.mark.parametrize("env_id, kwargs, label", [
    ("FrozenLake-v1", {"map_name": "8x8"}, "FrozenLake 8x8"),
    ("FrozenLake-v1", {"map_name": "8x8", "is_slippery": True}, "FrozenLake 8x8 slippery"),
    ("FrozenLake-v1", {"random_map_seed": 2, "size": 8}, "FrozenLake random 8x8 map (seed 2)"),
    ("CliffWalking-v1", {}, "CliffWalking"),
])
def test_world_label(env_id, kwargs, label):
    assert g.world_label(env_id, kwargs) == label


# --- one run's values ---------------------------------------------------------------------

def test_intended_distance_to_goal_on_cliff_walking_and_frozen_lake():
    cliff = cliff_walking_world().world
    distance = g.intended_distance_to_goal(cliff)
    assert distance[cliff.start] == 13 == shortest_world_path(cliff)
    assert distance[35] == 1  # above the goal
    lake = frozen_lake_world("8x8").world
    assert g.intended_distance_to_goal(lake)[lake.start] == 14


def test_greedy_values_marks_the_cliff_the_shortest_path_and_the_greedy_move():
    external = cliff_walking_world()
    world = external.world
    q_normal = np.zeros((48, 4))
    q_fail = np.zeros((48, 4))
    q_normal[36, 3] = 1.0  # Left at the start: stays put, and is the best
    values = g.greedy_values(q_normal, q_fail, world, [36, 36], g.CLIFF_WALKING_ACTIONS)
    assert values["state"].tolist() == [36] * 4
    by = values.set_index("action_name")
    assert by.loc["Right", "fails"] and not by.loc["Up", "fails"]
    assert by.loc["Up", "on_shortest_path"] and not by.loc["Right", "on_shortest_path"]
    assert by.loc["Left", "stays_put"] and by.loc["Down", "stays_put"]
    assert not by.loc["Right", "stays_put"]  # back to the start, which is here, but by failing
    assert by.loc["Left", "greedy"] and values["greedy"].sum() == 1
    assert by.loc["Left", "q_total"] == 1.0


def test_greedy_values_follows_the_reading_of_10():
    world = cliff_walking_world().world
    q_normal, q_fail = np.zeros((48, 4)), np.zeros((48, 4))
    q_normal[36, 0] = 2.0  # Up has the largest QN
    q_fail[36, 0] = -5.0  # but a blame puts its QT below Left's
    q_normal[36, 3] = 1.0
    total = g.greedy_values(q_normal, q_fail, world, [36], g.CLIFF_WALKING_ACTIONS).set_index("action_name")
    normal = g.greedy_values(q_normal, q_fail, world, [36], g.CLIFF_WALKING_ACTIONS, "normal").set_index("action_name")
    assert total.loc["Left", "greedy"] and normal.loc["Up", "greedy"]  # argmax QT against argmax QN
    with pytest.raises(ValueError, match="greedy_values must be 'total' or 'normal'"):
        g.greedy_values(q_normal, q_fail, world, [36], g.CLIFF_WALKING_ACTIONS, "both")
    assert g.short_reading("METHOD.md #4 and #10 alternatives (QN also updated)") == "#4, #10 alt."
    assert g.short_reading("default readings") == "default readings"


def test_action_names_follow_gymnasium():
    from gymnasium.envs.toy_text import cliffwalking, frozen_lake

    assert g.FROZEN_LAKE_ACTIONS.index("Left") == frozen_lake.LEFT
    assert g.FROZEN_LAKE_ACTIONS.index("Up") == frozen_lake.UP
    assert g.CLIFF_WALKING_ACTIONS.index("Up") == cliffwalking.UP
    assert g.CLIFF_WALKING_ACTIONS.index("Left") == cliffwalking.LEFT


# --- the verdict --------------------------------------------------------------------------

def verdict_inputs(aql_default, aql_alt):
    n = 12
    runs = make_runs({("ql", DEFAULT): [20.0] * n, ("aql", DEFAULT): aql_default,
                      ("ql", ALT): [20.0] * n, ("aql", ALT): aql_alt},
                     fails={("ql", DEFAULT): 9, ("ql", ALT): 9, ("aql", DEFAULT): 12, ("aql", ALT): 4})
    comp = g.comparison(runs)
    comp.insert(1, "label", "Lake")
    comp["carries_over"] = comp.apply(g.carries_over, axis=1)
    once = runs[(runs["algorithm"] == "aql") | (runs["reading"] == DEFAULT)]
    summary = g.world_summary(once)
    summary.insert(1, "label", "Lake")
    spread = pd.DataFrame(columns=["map", "reading", "algorithm"])
    paper = {"ql": {"convergence_episode": 287}, "aql": {"convergence_episode": 81}}
    return comp, summary, spread, paper


def test_verdict_says_plainly_when_the_acceleration_does_not_carry_over():
    comp, summary, spread, paper = verdict_inputs([30.0] * 12, [10.0] * 12)
    result = g.verdict(comp, summary, spread, {}, paper, floor_episode=199, default_reading=DEFAULT)
    assert "**Under METHOD.md's default readings the acceleration does not carry over**" in result.text
    assert f"**Under {ALT} the acceleration carries over to 1 of the 1 worlds**" in result.text
    assert "206 episodes ahead" in result.text
    assert "largest median paired difference in its favour is 10.0 episodes" in result.text
    assert "is below Q-learning's in 1 of 1 worlds (Lake 4 against 9)" in result.text
    facts = result.facts.set_index("fact")["value"]
    assert facts["default|worlds_carried"] == "0" and facts["alt1|worlds_carried"] == "1"
    assert facts["lake|default|carries_over"] == "no, slower"
    assert facts["paper_margin"] == "206"
    assert not result.facts["fact"].duplicated().any()


def test_verdict_when_no_reading_favours_the_accelerated_algorithm():
    comp, summary, spread, paper = verdict_inputs([30.0] * 12, [25.0] * 12)
    text = g.verdict(comp, summary, spread, {}, paper, floor_episode=199, default_reading=DEFAULT).text
    assert f"**Under {ALT} the acceleration does not carry over**" in text
    assert "no world and reading has a median paired difference in its favour" in text
    with pytest.raises(ValueError, match="no rows of the reading"):
        g.verdict(comp, summary, spread, {}, paper, floor_episode=199, default_reading="other")
