"""Inference (ABC over maps and readings), summaries and statistics: every number worked out by
hand on tiny tables, where a wrong join, sort or weight would show."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from aql.analysis import inference, statistics, summaries
from aql.analysis.inference import InferenceError, Observations

PAIRS = ((394, 1), (394, 2), (191, 4), (67, 1))
NEVER = np.nan


def runs_table(rows):
    """A per-run table with the columns the analysis reads; ``rows`` give the varying ones."""
    base = {"map": "m", "family": "walls", "reading": "r", "algorithm": "ql", "seed": 0,
            "episodes": 500, "optimum": 33, "greedy_cap": 1000, "convergence_stable": np.nan,
            "convergence_first_goal": np.nan, "final_greedy_end": "goal", "final_greedy_steps": 35,
            "final_sum_q_normal": 975.0, "goal_episodes": 100, "first_goal_episode": 50.0,
            "fail_ends_episode": True, "max_steps_is_failure": False, "max_steps": 10000,
            "q_normal_on_fail": False,
            **{f"updates_{s}_{a}": 0 for s, a in PAIRS}, **{f"first_update_{s}_{a}": np.nan for s, a in PAIRS}}
    return pd.DataFrame([{**base, **r} for r in rows])


def test_observation_matches_by_hand():
    obs = Observations(early_failures=True, never_visited="literal", reward="sum_q_normal")
    table = runs_table([
        {"convergence_stable": 290.0},  # all match
        {"convergence_stable": 330.0},  # 43 episodes late
        {"convergence_stable": 290.0, "final_greedy_steps": 37, "final_sum_q_normal": 978.5},
        {"convergence_stable": 290.0, "updates_191_4": 3, "first_update_191_4": 400.0},  # visited late
        {"convergence_stable": 290.0, "first_goal_episode": 12.0},  # a goal early
        {"convergence_stable": np.nan, "final_greedy_end": "loop", "final_greedy_steps": 1000},
    ])
    m = inference.observation_matches(table, obs, "ql")
    assert m.all(axis=1).tolist() == [True, False, False, False, False, False]
    assert m["convergence"].tolist() == [True, False, True, True, True, False]
    assert m["final"].tolist() == [True, True, False, True, True, False]
    assert m["reward"].tolist() == [True, True, False, True, True, False]  # 978.5 is 2.8 away
    assert m["never_visited"].tolist() == [True, True, True, False, True, True]
    assert m["early_failures"].tolist() == [True, True, True, True, False, True]
    # the early-stage reading: updated first in episode 400 is not "in the early stage"
    early = inference.observation_matches(table, Observations(never_visited="early", early_stage=20), "ql")
    assert early["never_visited"].tolist() == [True] * 6
    soon = table.assign(first_update_67_1=[np.nan, 20.0, 21.0, np.nan, np.nan, np.nan])
    assert inference.observation_matches(soon, Observations(never_visited="early"), "ql")[
        "never_visited"].tolist() == [True, False, True, True, True, True]
    # the default set uses neither the reward nor the pairs
    plain = inference.observation_matches(table, inference.CONVERGENCE_AND_LENGTH, "ql")
    assert list(plain.columns) == ["convergence", "final"]


def test_a_run_that_never_converges_matches_no_convergence():
    table = runs_table([{"convergence_stable": np.nan, "algorithm": "aql"}])
    m = inference.observation_matches(table, Observations(aql_convergence=500, convergence_tolerance=5), "aql")
    assert not m["convergence"].iloc[0]  # a run that never converges matches no episode, 500 included
    m = inference.observation_matches(table, Observations(aql_convergence=490, convergence_tolerance=15), "aql")
    assert not m["convergence"].iloc[0]  # 501 is within 15 of 490, but 501 means never


def test_observation_sets_are_named_readings_with_clear_errors():
    assert inference.DEFAULT_SET in inference.OBSERVATION_SETS
    assert "convergence and length" in inference.OBSERVATION_SETS
    the_text = inference.OBSERVATION_SETS[inference.DEFAULT_SET]
    assert the_text.reward == "unused" and the_text.never_visited == "early" and the_text.early_failures
    with pytest.raises(InferenceError, match="never_visited must be one of"):
        Observations(never_visited="always")
    with pytest.raises(InferenceError, match="convergence_tolerance must be a number >= 0"):
        Observations(convergence_tolerance=-1)
    with pytest.raises(InferenceError, match="reward must be one of"):
        Observations(reward="discounted")


def test_smooth_kernel_by_hand():
    table = runs_table([{"convergence_stable": 287.0}, {"convergence_stable": 317.0},
                        {"convergence_stable": 287.0, "final_greedy_steps": 36},
                        {"convergence_stable": np.nan, "final_greedy_end": "loop", "final_greedy_steps": 1000}])
    k = inference.smooth_kernel(table, Observations(), "ql")
    assert k[0] == pytest.approx(1.0)
    assert k[1] == pytest.approx(np.exp(-0.5))  # one tolerance away
    assert k[2] == pytest.approx(np.exp(-0.5))  # one action away
    assert k[3] == pytest.approx(np.exp(-(((501 - 287) / 30) ** 2 + (1000 - 35) ** 2) / 2))
    gated = inference.smooth_kernel(table.assign(first_goal_episode=5.0), Observations(early_failures=True), "ql")
    assert (gated == 0).all()


def test_prior_of_maps_by_hand():
    maps = pd.DataFrame({"map": ["a", "b", "c"], "family": ["f", "f", "g"]})
    assert inference.prior_of_maps(maps).tolist() == pytest.approx([0.25, 0.25, 0.5])
    # resampled: a drawn twice, b not at all
    assert inference.prior_of_maps(maps, [2, 0, 1]).tolist() == pytest.approx([0.5, 0.0, 0.5])


def hand_world():
    """Three maps (m1, m2 of family A; m3 of family B), two Q-learning readings (#3 true/false),
    two runs per cell; the accelerated algorithm under #4 false/true on the cells Q-learning's
    numbers allow. Every number below is worked out in the tests' comments."""
    ql = []
    for name, family, hits in (("m1", "A", 1), ("m2", "A", 2), ("m3", "B", 1)):
        for fe in (True, False):
            for seed in range(2):
                ok = fe and seed < hits
                ql.append({"map": name, "family": family, "fail_ends_episode": fe, "seed": seed,
                           "convergence_stable": 290.0 if ok else 20.0})
    aql_runs = {("m1", False): [(90, 33), (NEVER, None)], ("m1", True): [(70, 33), (60, 33)],
                ("m2", False): [(NEVER, None), (NEVER, None)], ("m2", True): [(200, 33), (81, 35)],
                ("m3", False): [(100, 33), (110, 33)], ("m3", True): [(NEVER, None), (NEVER, None)]}
    aql = []
    for (name, q_normal), runs in aql_runs.items():
        family = "B" if name == "m3" else "A"
        for seed, (conv, final) in enumerate(runs):
            aql.append({"map": name, "family": family, "algorithm": "aql", "seed": seed, "q_normal_on_fail": q_normal,
                        "convergence_stable": conv, "final_greedy_steps": final or 1000,
                        "final_greedy_end": "goal" if final else "loop"})
    return runs_table(ql), runs_table(aql)


def test_likelihoods_and_posterior_given_q_learning_by_hand():
    ql, aql = hand_world()
    ev = inference.evidence(ql, aql, Observations())
    est = inference.estimates(ev)
    by_cell = dict(zip(zip(ev.ql_cells["map"], ev.ql_cells["fail_ends_episode"]), est.l_ql))
    assert by_cell == {("m1", True): 0.5, ("m1", False): 0.0, ("m2", True): 1.0, ("m2", False): 0.0,
                       ("m3", True): 0.5, ("m3", False): 0.0}
    # prior: m1 1/4, m2 1/4, m3 1/2, each split over two Q-learning readings
    prior = dict(zip(zip(ev.ql_cells["map"], ev.ql_cells["fail_ends_episode"]), est.prior_ql))
    assert prior[("m3", True)] == pytest.approx(0.25) and prior[("m1", False)] == pytest.approx(0.125)
    # posterior: .125 x .5, .125 x 1, .25 x .5 = .0625, .125, .125 of .3125
    post = dict(zip(zip(ev.ql_cells["map"], ev.ql_cells["fail_ends_episode"]),
                    inference.posterior_given_ql(ev, est)))
    assert post[("m1", True)] == pytest.approx(0.2)
    assert post[("m2", True)] == pytest.approx(0.4)
    assert post[("m3", True)] == pytest.approx(0.4)
    assert inference.uncovered_mass(ev, est) == 0.0


def test_predictive_by_hand():
    ql, aql = hand_world()
    ev = inference.evidence(ql, aql, Observations())
    est = inference.estimates(ev)
    # per accelerated cell, the share converging within 30 of 81:
    # m1: #4 false .5 (90 yes, never no), true 1 (70, 60); m2: 0, .5 (81 yes, 200 no); m3: 1 (100, 110), 0
    overall = inference.predictive(ev, est)
    # .2 x (.5 + 1)/2 + .4 x (0 + .5)/2 + .4 x (1 + 0)/2 = .15 + .1 + .2
    assert overall["p_convergence_matches"] == pytest.approx(0.45)
    by = inference.predictive_by_reading(ev, est).set_index("q_normal_on_fail")
    assert by.loc[False, "p_convergence_matches"] == pytest.approx(0.2 * 0.5 + 0.4 * 0 + 0.4 * 1)
    assert by.loc[True, "p_convergence_matches"] == pytest.approx(0.2 * 1 + 0.4 * 0.5 + 0.4 * 0)
    assert by.loc[True, "p_at_most_observed"] == pytest.approx(0.2 * 1 + 0.4 * 0.5)  # 70, 60; 81
    assert by["mass"].tolist() == pytest.approx([0.5, 0.5])
    assert by["n_maps"].tolist() == [3, 3]
    # the median of one run: weights .05 (m1's runs), .1 (m2's, m3's); sorted 60 70 81 90 100 110
    # 200 never...: cumulative .05 .10 .20 .25 .35 .45 .55 -> 200
    assert inference.predictive_median(ev, est) == 200.0
    table = inference.predictive_table(ev, "hand", replicates=20, seed=1)
    assert table.loc[table["reading"] == "all", "p_convergence_matches"].iloc[0] == pytest.approx(0.45)
    assert (table["p_convergence_matches_low"] <= table["p_convergence_matches"] + 1e-12).all()
    assert (table["p_convergence_matches"] <= table["p_convergence_matches_high"] + 1e-12).all()


def test_joint_marginals_join_by_key_when_the_orders_differ():
    ql, aql = hand_world()
    ev = inference.evidence(ql, aql, Observations())
    est = inference.estimates(ev)
    # joint mass: prior/2 x l_ql x l_aql: m1 #4 false .125/2 x .5 x .5, m1 true .125/2 x .5 x 1,
    # m3 false .25/2 x .5 x 1 (100 and 110 both match 81 +- 30 with 33 actions): 1/64, 2/64, 4/64
    joint = dict(zip(zip(ev.aql_cells["map"], ev.aql_cells["q_normal_on_fail"]), inference.joint_posterior(ev, est)))
    assert joint[("m1", False)] == pytest.approx(1 / 7)
    assert joint[("m1", True)] == pytest.approx(2 / 7)
    assert joint[("m3", False)] == pytest.approx(4 / 7)
    assert joint[("m2", True)] == 0.0
    features = pd.DataFrame({"map": ["m1", "m2", "m3"], "family": ["A", "A", "B"],
                             "fail_cells_bin": ["1-15", "1-15", "46+"], "walls_across_route": [0, 1, 1]})
    table = inference.marginals_table(ev, features, "hand", replicates=10, seed=3).set_index(["column", "value"])
    # given Q-learning's numbers family A leads (.6 against .4); given both, B does (4/7 against 3/7):
    # a join by position after sorting each weighting by its own mass would swap them
    assert table.loc[("family", "A"), "given_ql"] == pytest.approx(0.6)
    assert table.loc[("family", "B"), "given_ql"] == pytest.approx(0.4)
    assert table.loc[("family", "A"), "joint"] == pytest.approx(3 / 7)
    assert table.loc[("family", "B"), "joint"] == pytest.approx(4 / 7)
    assert table.loc[("family", "A"), "prior"] == pytest.approx(0.5)
    assert table.loc[("q_normal_on_fail", "False"), "joint"] == pytest.approx(5 / 7)
    assert table.loc[("q_normal_on_fail", "False"), "given_ql"] == pytest.approx(0.5)
    assert table.loc[("fail_ends_episode", "True"), "given_ql"] == pytest.approx(1.0)
    assert table.loc[("fail_ends_episode", "True"), "prior"] == pytest.approx(0.5)
    assert table.loc[("walls_across_route", "1"), "joint"] == pytest.approx(4 / 7)
    assert table.loc[("walls_across_route", "1"), "given_ql"] == pytest.approx(0.8)


def test_ranked_by_hand():
    ql, aql = hand_world()
    ev = inference.evidence(ql, aql, Observations())
    features = pd.DataFrame({"map": ["m1", "m2", "m3"], "family": ["A", "A", "B"]})
    best = inference.ranked(ev, features, top=3)
    # joint l: m1 true .5 x 1, m3 false .5 x 1, m1 false .5 x .5; ties by the smooth kernel
    assert best["l"].tolist() == pytest.approx([0.5, 0.5, 0.25])
    assert set(zip(best["map"][:2], best["q_normal_on_fail"][:2])) == {("m1", True), ("m3", False)}
    assert best["smooth"].iloc[0] >= best["smooth"].iloc[1]


def test_evidence_refuses_an_incomplete_design():
    ql, aql = hand_world()
    partial = aql[~((aql["map"] == "m2") & aql["q_normal_on_fail"])]
    with pytest.raises(InferenceError, match="runs 1 of its 2 accelerated readings on m2"):
        inference.evidence(ql, partial, Observations())
    stray = pd.concat([aql, aql.head(1).assign(map="m9")])
    with pytest.raises(InferenceError, match="m9 has no Q-learning cell"):
        inference.evidence(ql, stray, Observations())


def test_stage_two_cells_cover_every_set():
    ql, _ = hand_world()
    cells = inference.stage_two_cells(ql, {"a": Observations()})
    assert sorted(cells["map"]) == ["m1", "m2", "m3"] and cells["fail_ends_episode"].all()
    none = inference.stage_two_cells(ql, {"a": Observations(ql_convergence=100)})
    assert len(none) == 0


def test_zero_upper_bound_and_bootstrap():
    assert inference.zero_upper_bound(3) == pytest.approx(1 - 0.05 ** (1 / 3))
    assert inference.zero_upper_bound(0) == 1.0
    assert inference.zero_upper_bound(1000) == pytest.approx(0.003, abs=2e-5)
    ql, aql = hand_world()
    ev = inference.evidence(ql, aql, Observations())
    stat = lambda e, s: [inference.predictive(e, s)["p_convergence_matches"]]  # noqa: E731
    a = inference.bootstrap(ev, stat, replicates=30, seed=5)
    b = inference.bootstrap(ev, stat, replicates=30, seed=5)
    assert a.shape == (30, 1) and np.array_equal(a, b, equal_nan=True)
    assert not np.array_equal(a, inference.bootstrap(ev, stat, replicates=30, seed=6), equal_nan=True)
    assert inference.weighted_median(np.array([1.0, 2.0, 3.0]), np.array([0.2, 0.2, 0.6])) == 3.0


def test_a_synthetic_world_with_a_known_answer():
    """Many maps whose Q-learning runs match with probability 0.5 under #3 and never otherwise,
    and whose accelerated runs converge within tolerance with probability 0.3 under #4 and 0.1
    without: the predictive must come out near 0.2 and its interval must hold 0.2."""
    rng = np.random.default_rng(11)
    ql, aql = [], []
    for k in range(60):
        name, family = f"m{k}", ("A", "B")[k % 2]
        for fe in (True, False):
            for seed in range(20):
                ok = fe and rng.random() < 0.5
                ql.append({"map": name, "family": family, "fail_ends_episode": fe, "seed": seed,
                           "convergence_stable": 290.0 if ok else 20.0})
        for q_normal, p in ((True, 0.3), (False, 0.1)):
            for seed in range(20):
                aql.append({"map": name, "family": family, "algorithm": "aql", "seed": seed,
                            "q_normal_on_fail": q_normal, "convergence_stable": 85.0 if rng.random() < p else NEVER})
    ev = inference.evidence(runs_table(ql), runs_table(aql), Observations())
    table = inference.predictive_table(ev, "synthetic", replicates=100, seed=2).set_index("reading")
    row = table.loc["all"]
    assert row["p_convergence_matches"] == pytest.approx(0.2, abs=0.04)
    assert row["p_convergence_matches_low"] <= 0.2 <= row["p_convergence_matches_high"]
    by = table.loc["one reading"].set_index("q_normal_on_fail")
    assert by.loc[True, "p_convergence_matches"] == pytest.approx(0.3, abs=0.06)
    assert by.loc[False, "p_convergence_matches"] == pytest.approx(0.1, abs=0.04)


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


def test_headline_counts_a_seed_that_never_converges_as_later_than_any():
    from aql.analysis.convergence import headline

    seeds = pd.DataFrame({"algorithm": ["aql"] * 4 + ["ql"] * 2, "seed": [0, 1, 2, 3, 0, 1],
                          "convergence_episode": [100.0, 120.0, np.nan, np.nan, 300.0, 310.0],
                          "final_greedy_steps": [33, 35, 1000, 1000, 35, 35], "reaches_goal": [True, True, False, False, True, True],
                          "final_sum_q_normal": [969.1, 975.0, np.nan, np.nan, 975.0, 975.0],
                          "final_sum_q_total": [969.1, 975.0, np.nan, np.nan, 975.0, 975.0]})
    h = headline(seeds).set_index("algorithm")
    # 100, 120, 501, 501: the median is 310.5 over every seed, 110 over the two that converge
    assert h.loc["aql", "convergence_median"] == pytest.approx(310.5)
    assert h.loc["aql", "converged_median"] == pytest.approx(110.0)
    assert np.isnan(h.loc["aql", "convergence_q3"])  # 501: never
    assert h.loc["aql", "convergence_q1"] == pytest.approx(115.0)
    assert h.loc["ql", "convergence_median"] == pytest.approx(305.0)


def test_method_md_names_the_readings_the_committed_joint_posterior_favours():
    """METHOD.md's table says both algorithms' numbers favour #4's and #10's alternatives: the
    committed joint posterior (the default observation set, rejection kernel) must say so too."""
    from aql.paths import DATA_DIR, ROOT

    table = pd.read_csv(DATA_DIR / "inference_marginals.csv")
    joint = table[(table["observations"] == inference.DEFAULT_SET) & (table["kernel"] == "rejection")]
    mass = joint.set_index(["column", "value"])["joint"]
    assert mass[("q_normal_on_fail", "True")] > 0.5
    assert mass[("greedy_values", "normal")] > 0.5
    text = (ROOT / "METHOD.md").read_text(encoding="utf-8")
    assert "the reading both algorithms' numbers favour" in text and "the values the joint posterior favours" in text


def test_candidates_take_each_maps_best_reading_by_hand():
    rows = []
    for name, family, hits in (("a", "f", {"r1": 1, "r2": 2}), ("b", "g", {"r1": 0, "r2": 0}), ("c", "g", {"r1": 3, "r2": 0})):
        for reading, k in hits.items():
            for seed in range(4):
                rows.append({"map": name, "family": family, "reading": reading, "seed": seed,
                             "convergence_stable": 290.0 if seed < k else 20.0})
    chosen = inference.candidates(runs_table(rows), Observations(), top=5)
    # a: best reading 2 of 4; b: none; c: 3 of 4 -> c first, b left out
    assert chosen["map"].tolist() == ["c", "a"] and chosen["l_ql"].tolist() == [0.75, 0.5]
    assert inference.candidates(runs_table(rows), Observations(), top=1)["map"].tolist() == ["c"]
