"""Inference (ABC over maps and readings), summaries and statistics: hand-worked cases, and a
synthetic case whose answer is known."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from aql.analysis import inference, statistics, summaries
from aql.analysis.inference import Observations

PAIRS = ("updates_394_1", "updates_394_2", "updates_191_4", "updates_67_1")


def runs_table(rows):
    """A per-run table with the columns the analysis reads; ``rows`` give the varying ones."""
    base = {"map": "m", "family": "walls", "reading": "r", "algorithm": "ql", "seed": 0,
            "episodes": 500, "optimum": 33, "convergence_stable": np.nan,
            "convergence_first_goal": np.nan, "final_greedy_end": "goal", "final_greedy_steps": 35,
            "final_sum_q_normal": 975.0, "goal_episodes": 100, "first_goal_episode": 50.0,
            **{p: 0 for p in PAIRS}}
    return pd.DataFrame([{**base, **r} for r in rows])


def test_observation_matches_by_hand():
    obs = Observations()
    table = runs_table([
        {"convergence_stable": 290.0},  # all match
        {"convergence_stable": 330.0},  # 43 episodes late
        {"convergence_stable": 290.0, "final_greedy_steps": 37, "final_sum_q_normal": 978.5},
        {"convergence_stable": 290.0, "updates_191_4": 3},  # visited one of the four pairs
        {"convergence_stable": 290.0, "first_goal_episode": 12.0},  # a goal early
        {"convergence_stable": np.nan, "final_greedy_end": "loop", "final_greedy_steps": 1000},
    ])
    m = inference.observation_matches(table, obs, "ql")
    assert m.all(axis=1).tolist() == [True, False, False, False, False, False]
    assert m["convergence"].tolist() == [True, False, True, True, True, False]
    assert m["final"].tolist() == [True, True, False, True, True, False]
    assert m["reward"].tolist() == [True, True, False, True, True, False]  # 978.5 is 2.8 away
    assert m["never_visited"].tolist() == [True, True, True, False, True, True]
    assert m["early_fails"].tolist() == [True, True, True, True, False, True]
    loose = Observations(never_visited_min=3, use_reward=False)
    assert "reward" not in inference.observation_matches(table, loose, "ql")
    assert inference.observation_matches(table, loose, "ql")["never_visited"].iloc[3]


def test_a_run_that_never_converges_matches_no_convergence():
    table = runs_table([{"convergence_stable": np.nan, "algorithm": "aql"}])
    m = inference.observation_matches(table, Observations(aql_convergence=500, convergence_tolerance=5), "aql")
    assert not m["convergence"].iloc[0]  # a run that never converges matches no episode, 500 included
    m = inference.observation_matches(table, Observations(aql_convergence=490, convergence_tolerance=5), "aql")
    assert not m["convergence"].iloc[0]


def test_prior_weighs_families_equally():
    cells = pd.DataFrame({"map": ["a", "a", "b", "c", "c"], "family": ["f", "f", "f", "g", "g"],
                          "reading": ["x", "y", "x", "x", "y"]})
    prior = inference.prior(cells)
    # family f: maps a, b (1/4 each); a has two readings (1/8 each); family g: map c (1/2), two readings
    assert prior.tolist() == pytest.approx([1 / 8, 1 / 8, 1 / 4, 1 / 4, 1 / 4])


def test_posterior_and_marginals():
    cells = pd.DataFrame({"map": ["a", "a", "b"], "family": ["f", "f", "g"],
                          "reading": ["x", "y", "x"], "l": [0.2, 0.0, 0.1]})
    post = inference.posterior(cells)
    # prior: a,x 1/4; a,y 1/4; b,x 1/2 -> mass 0.05, 0, 0.05
    assert post["posterior"].tolist() == pytest.approx([0.5, 0.0, 0.5])
    by_reading = inference.marginal(post, "reading").set_index("reading")["posterior"]
    assert by_reading["x"] == pytest.approx(1.0) and by_reading["y"] == pytest.approx(0.0)
    none = inference.posterior(cells.assign(l=0.0))
    assert (none["posterior"] == 0).all()


def test_predictive_by_hand():
    runs = pd.concat([
        runs_table([{"algorithm": "aql", "map": "a", "reading": "x", "seed": s,
                     "convergence_stable": c, "final_greedy_steps": 33}
                    for s, c in enumerate([80.0, 100.0])]),
        runs_table([{"algorithm": "aql", "map": "b", "reading": "x", "seed": s,
                     "convergence_stable": np.nan, "final_greedy_end": "loop",
                     "final_greedy_steps": 1000} for s in range(2)]),
    ], ignore_index=True)
    cells = pd.DataFrame({"map": ["a", "b"], "reading": ["x", "x"], "posterior": [0.75, 0.25]})
    p = inference.predictive(runs, cells, ["map", "reading"], Observations())
    assert p["p_converges"] == pytest.approx(0.75)
    assert p["p_convergence_at_most_observed"] == pytest.approx(0.375)  # only the run at 80
    assert p["p_final_matches"] == pytest.approx(0.75)
    assert p["convergence_median"] == 100.0


def test_synthetic_world_its_own_numbers_point_back_to_its_reading():
    """Simulate one generated map under three readings; take one run of each algorithm under one
    of them as "the paper's" observations; the posterior must put that reading first."""
    from aql.runs.engine import run_sweep
    from aql.runs.spec import make_spec
    from aql.world import mapgen

    source = mapgen.generate(1, 2008, ["scattered"])[0]
    readings = [("default", {}), ("#3", {"fail_ends_episode": False}),
                ("#4", {"q_normal_on_fail": True})]
    spec = make_spec([source.grid], ["ql", "aql"], range(24), readings=[
        (name, dict(changes, episodes=200)) for name, changes in readings])
    runs = run_sweep(spec, jobs=2).table()
    runs["map"], runs["family"] = "synthetic", "scattered"
    truth = "#3"
    for seed in (3, 7):
        one = runs[(runs["reading"] == truth) & (runs["seed"] == seed)].set_index("algorithm")
        if one["convergence_stable"].isna().any():
            continue
        obs = Observations(
            ql_convergence=one.loc["ql", "convergence_stable"], ql_final=int(one.loc["ql", "final_greedy_steps"]),
            ql_reward=one.loc["ql", "final_sum_q_normal"],
            aql_convergence=one.loc["aql", "convergence_stable"], aql_final=int(one.loc["aql", "final_greedy_steps"]),
            aql_reward=one.loc["aql", "final_sum_q_normal"], convergence_tolerance=15,
            final_tolerance=2, never_visited_min=0, early_episodes=0)
        cells = inference.posterior(inference.likelihoods(runs, obs, ["map", "family", "reading"]))
        ranking = inference.marginal(cells, "reading")
        assert ranking["reading"].iloc[0] == truth, ranking
        assert ranking["posterior"].iloc[0] > 0.5
        return
    pytest.fail("no converged run to take observations from")


def test_summaries_count_never_as_later_than_any():
    table = runs_table([{"convergence_stable": c, "algorithm": a, "seed": s}
                        for s, (a, c) in enumerate([("ql", 100.0), ("ql", 120.0), ("ql", np.nan),
                                                     ("aql", np.nan), ("aql", np.nan), ("aql", 50.0)])])
    summary = summaries.summarize(table, ["algorithm"]).set_index("algorithm")
    assert summary.loc["ql", "convergence_median"] == 120.0  # 100, 120, 501
    assert np.isnan(summary.loc["aql", "convergence_median"])  # 50, 501, 501: never
    assert summary.loc["aql", "converged_median"] == 50.0
    versus = summaries.faster(summary.reset_index().assign(map="m"), ["map"])
    assert versus["faster"].iloc[0] == "ql"


def test_margin_probability_by_hand():
    table = runs_table([{"algorithm": "ql", "seed": s, "convergence_stable": c}
                        for s, c in enumerate([300.0, 250.0, np.nan])]
                       + [{"algorithm": "aql", "seed": s, "convergence_stable": c}
                          for s, c in enumerate([80.0, 60.0, np.nan])])
    result = statistics.margin_probability(table, margin=206)
    # independent pairs (ql, aql) with ql - aql >= 206: (300,80) (501,80) (300,60) (501,60) of 9
    assert result["independent_pairs"] == pytest.approx(4 / 9)
    # same seed: (300,80) yes, (250,60) no, (501,501) the accelerated run never converges
    assert result["same_seed"] == pytest.approx(1 / 3)


def test_median_interval_holds_the_median():
    values = np.random.default_rng(1).integers(250, 350, size=300)
    median, low, high = statistics.median_interval(values)
    assert low <= median <= high and high - low < 30
    assert statistics.median_interval([5, 5, 5]) == (5.0, 5.0, 5.0)
