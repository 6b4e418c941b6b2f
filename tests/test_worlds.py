"""Claims weighed over the inference's worlds (aql.analysis.worlds) and the ledger's use of them:
every share worked out by hand on three maps, where a wrong weight, median or join would show."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from aql.analysis import inference, ledger, worlds
from aql.analysis.worlds import Thresholds

from test_inference import runs_table

OBS = inference.CONVERGENCE_AND_LENGTH


def three_maps():
    """Stage one and two on three maps (m1, m2 scattered; m3 walls), one Q-learning reading.

    Q-learning (final 35 unless said): m1 converges at 290 and 400 (one of two within 30 of 287,
    the second reaching a goal in episode 10), m2 at 280 and 300 (both), m3 at 100 and 120 with
    33 actions (neither). The accelerated algorithm (33 actions unless said): m1 at 90 and 210
    (one within 30 of 81), m2 at 200 and never (its final greedy run loops), m3 at 150 and 160.
    """
    ql = runs_table([
        {"map": "m1", "family": "scattered", "convergence_stable": 290.0},
        {"map": "m1", "family": "scattered", "convergence_stable": 400.0, "first_goal_episode": 10.0},
        {"map": "m2", "family": "scattered", "convergence_stable": 280.0},
        {"map": "m2", "family": "scattered", "convergence_stable": 300.0},
        {"map": "m3", "family": "walls", "convergence_stable": 100.0, "final_greedy_steps": 33},
        {"map": "m3", "family": "walls", "convergence_stable": 120.0, "final_greedy_steps": 33},
    ])
    aql = runs_table([
        {"map": "m1", "family": "scattered", "convergence_stable": 90.0},
        {"map": "m1", "family": "scattered", "convergence_stable": 210.0},
        {"map": "m2", "family": "scattered", "convergence_stable": 200.0},
        {"map": "m2", "family": "scattered", "convergence_stable": np.nan, "final_greedy_end": "loop",
         "final_greedy_steps": 1000},
        {"map": "m3", "family": "walls", "convergence_stable": 150.0},
        {"map": "m3", "family": "walls", "convergence_stable": 160.0},
    ]).assign(algorithm="aql", final_greedy_steps=lambda t: np.where(t["final_greedy_end"] == "goal", 33, 1000))
    return ql, aql


def shares(thresholds=Thresholds()):
    ql, aql = three_maps()
    ev = inference.evidence(ql, aql, OBS)
    return worlds.holds(ev, worlds.run_values(ql, aql, OBS), thresholds)


def test_cell_medians_by_hand():
    code, values = np.array([0, 0, 0, 1, 1]), np.array([3.0, 1.0, 2.0, 5.0, 4.0])
    assert worlds.cell_medians(code, values, 3).tolist()[:2] == [2.0, 4.0]  # the lower median of 4, 5
    assert np.isnan(worlds.cell_medians(code, values, 3)[2])  # a cell without runs
    # weights: cell 0 keeps 1 and 2 (median 1, the smallest reaching half), cell 1 keeps 5 twice
    weighted = worlds.cell_medians(code, values, 2, weights=[0, 1, 1, 2, 0])
    assert weighted.tolist() == [1.0, 5.0]
    assert np.isnan(worlds.cell_medians(code, values, 2, weights=[0, 0, 0, 1, 1])[0])
    # the same as the inference's weighted median, cell by cell
    rng = np.random.default_rng(3)
    code = rng.integers(0, 4, 60)
    values, w = rng.integers(0, 9, 60).astype(float), rng.poisson(1.0, 60).astype(float)
    expected = [inference.weighted_median(values[code == c], w[code == c]) for c in range(4)]
    assert worlds.cell_medians(code, values, 4, w).tolist() == pytest.approx(expected, nan_ok=True)


def test_pair_products_by_hand():
    code = np.array([0, 0, 0, 1, 1, 2])
    m = np.array([1, 0, 1, 1, 1, 1])
    f = np.array([1, 1, 0, 1, 1, 1])
    # cell 0: ordered pairs of distinct runs (i, j) with m_i and f_j: (0,1), (2,0), (2,1) of 6;
    # cell 1: both ways of 2; cell 2, one run: the product of its shares
    assert worlds.pair_products(code, m, f, 3).tolist() == pytest.approx([3 / 6, 1.0, 1.0])
    # a run of weight 2 is two draws: cell 0 with weights 2, 1, 0 has draws a, a' (of run 0: m, f)
    # and b (of run 1: f only). Ordered pairs of draws of different runs: a-b, a'-b, b-a, b-a';
    # with m first and f second: a-b and a'-b, 2 of 4 (a-a' are the same run, not counted)
    assert worlds.pair_products(code, m, f, 3, weights=[2, 1, 0, 1, 1, 1])[0] == pytest.approx(2 / 4)
    # every draw of one run: the product of its shares
    assert worlds.pair_products(code, m, f, 3, weights=[3, 0, 0, 1, 1, 1])[0] == pytest.approx(1.0)


def test_world_shares_by_hand():
    # prior: scattered 1/2 shared by m1, m2; walls 1/2 on m3. Q-learning's likelihoods 1/2, 1, 0, so
    # the posterior given its numbers is m1 1/3, m2 2/3. Only m1 has an accelerated run matching too:
    # the joint posterior is all on m1.
    h = shares()
    # faster (medians 90 < 290, 200 < 280, not 150 < 100)
    assert h[("aql_faster", "prior")] == pytest.approx(0.5)
    assert h[("aql_faster", "given_ql")] == pytest.approx(1.0)
    assert h[("aql_faster", "joint")] == pytest.approx(1.0)
    # by half the paper's 206 episodes: only m1 (200 ahead; m2 is 80 ahead)
    assert h[("aql_faster_by_paper_margin", "prior")] == pytest.approx(0.25)
    assert h[("aql_faster_by_paper_margin", "given_ql")] == pytest.approx(1 / 3)
    # one run's numbers: m1 half its runs, m2 all of them, m3 none
    assert h[("ql_convergence_287", "prior")] == pytest.approx(0.25 * 0.5 + 0.25 * 1)
    # given Q-learning's numbers, one *more* run: in m1 the run that matched is the only one near
    # 287, so the other is not (pairs of distinct runs: 0 of 2); in m2 both are (2 of 2). Weighed by
    # prior x likelihood (0.25 x 1/2 and 0.25 x 1): (0.125 x 0 + 0.25 x 1) / 0.375
    assert h[("ql_convergence_287", "given_ql")] == pytest.approx(2 / 3)
    assert h[("ql_convergence_287", "joint")] == pytest.approx(0.0)  # all on m1
    assert h[("ql_always_fell_early", "given_ql")] == pytest.approx(2 / 3)  # m1's early goal is its other run
    assert h[("aql_convergence_81", "given_ql")] == pytest.approx(1 / 3 * 0.5)  # other runs: no double dip
    assert h[("aql_convergence_81", "joint")] == pytest.approx(0.0)  # m1's other accelerated run is at 210
    assert h[("aql_final_33", "prior")] == pytest.approx(0.25 + 0.25 * 0.5 + 0.5)
    assert h[("aql_final_33", "given_ql")] == pytest.approx(1 / 3 + 2 / 3 * 0.5)
    assert h[("aql_final_33", "joint")] == pytest.approx(1.0)  # m1's other run has 33 actions too
    # only m3's Q-learning runs end on the shortest path, and the posterior gives m3 nothing
    assert h[("both_optimal", "prior")] == pytest.approx(0.5)
    assert h[("both_optimal", "given_ql")] == pytest.approx(0.0)


def test_thresholds_move_the_shares():
    # 35% of 206 = 72.1: m2's 80 episodes now count
    assert shares(Thresholds(margin_share=0.35))[("aql_faster_by_paper_margin", "given_ql")] == pytest.approx(1.0)
    h = shares(Thresholds(numerous=150))  # m3's median 100 is not numerous
    assert h[("ql_numerous_trials", "prior")] == pytest.approx(0.5)
    assert h[("ql_numerous_trials", "given_ql")] == pytest.approx(1.0)


def test_a_joint_posterior_with_no_world_gives_no_share():
    ql, aql = three_maps()
    aql = aql.assign(convergence_stable=aql["convergence_stable"] + 300)  # no run near 81 any more
    ev = inference.evidence(ql, aql, OBS)
    h = worlds.holds(ev, worlds.run_values(ql, aql, OBS), Thresholds())
    assert np.isnan(h[("aql_faster", "joint")])
    assert h[("aql_faster", "given_ql")] == pytest.approx(0.0)  # 390 > 290, 500 > 280


def test_holds_table_intervals():
    ql, aql = three_maps()
    ev = inference.evidence(ql, aql, OBS)
    table = worlds.holds_table(ev, worlds.run_values(ql, aql, OBS), Thresholds(), replicates=40, seed=1)
    assert list(table["predicate"]) == list(worlds.PREDICATES)
    row = table.set_index("predicate").loc["ql_numerous_trials"]  # 1 in every world, whatever the weights
    assert (row["p_holds_prior"], row["p_holds_prior_low"], row["p_holds_prior_high"]) == (1.0, 1.0, 1.0)
    shares_ = table[[c for c in table if c.startswith("p_holds")]].to_numpy(dtype=float)
    assert np.nanmin(shares_) >= 0 and np.nanmax(shares_) <= 1
    m = table.set_index("predicate")
    assert m.loc["aql_faster", "worlds_given_ql"] == 2 and m.loc["aql_faster", "worlds_joint"] == 1
    assert m.loc["ql_convergence_287", "worlds_prior"] == 3
    # the same seed, the same table
    again = worlds.holds_table(ev, worlds.run_values(ql, aql, OBS), Thresholds(), replicates=40, seed=1)
    pd.testing.assert_frame_equal(table, again)


# --- the ledger's use --------------------------------------------------------------------------

def world_row(**changes):
    row = {"predicate": "aql_faster", "what": "faster", "algorithms": "both", "level": "world",
           "conditioned_on": "", **{c: 0.5 for c in ledger.WORLD_COLUMNS}}
    return pd.Series({**row, **changes})


def test_world_verdict_follows_the_posterior_share():
    agrees, _ = ledger.world_verdict(world_row(p_holds_given_ql=0.93), ledger.DEPENDS)
    differs, _ = ledger.world_verdict(world_row(p_holds_given_ql=0.08), ledger.AGREES)
    depends, text = ledger.world_verdict(world_row(p_holds_given_ql=0.52, p_holds_given_ql_low=0.49,
                                                   p_holds_given_ql_high=0.54), ledger.AGREES)
    assert (agrees, differs, depends) == (ledger.AGREES, ledger.DIFFERS, ledger.DEPENDS)
    assert "52% [49%–54%] of the posterior given Q-learning's numbers" in text
    # a claim about one run keeps its evaluator's verdict and says what its share is
    kept, text = ledger.world_verdict(world_row(level="run", p_holds_given_ql=0.02), ledger.DEPENDS)
    assert kept == ledger.DEPENDS and "one run's chance" in text
    _, text = ledger.world_verdict(world_row(conditioned_on="given_ql"), ledger.AGREES)
    assert "by construction" in text


def test_ledger_joins_the_shares_by_predicate_not_by_position(tmp_path):
    table = pd.DataFrame([world_row(predicate=name, p_holds_given_ql=value, level="world")
                          for name, value in (("ql_numerous_trials", 0.97), ("aql_faster", 0.05))])
    table.to_csv(tmp_path / "inference_claims.csv", index=False)
    sources = ledger.Sources(tmp_path)
    row = {"ours": "x", "verdict": ledger.AGREES, "note": "n", "source": ""}
    faster = ledger._with_worlds(row, "aql-faster-iv-b", sources)
    assert faster["predicate"] == "aql_faster" and faster["p_holds_given_ql"] == 0.05
    assert faster["verdict"] == ledger.DIFFERS and faster["source"] == "data/inference_claims.csv"
    numerous = ledger._with_worlds(row, "rl-numerous-trials", sources)
    assert numerous["p_holds_given_ql"] == 0.97 and numerous["verdict"] == ledger.AGREES
    untouched = ledger._with_worlds(row, "four-actions", sources)
    assert untouched["verdict"] == ledger.AGREES and untouched["predicate"] == ""


def test_every_claim_predicate_exists():
    assert set(ledger.CLAIM_PREDICATES.values()) <= set(worlds.PREDICATES)
    assert set(ledger.CLAIM_PREDICATES) <= set(ledger.CLAIM_BY_ID)
