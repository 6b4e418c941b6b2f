"""Each evaluator of the claims ledger on inputs fixed by hand: tiny fact tables and tables handed
to it through a fake :class:`aql.analysis.ledger.Sources`, its verdict and its numbers checked.

One case is (claim id, the files it reads, the verdict, strings its numbers or note must hold,
whether it holds by construction). A case changes one input across a threshold where the
evaluator has one, so that the verdict is seen to move."""

from __future__ import annotations

import math

import pandas as pd
import pytest

from aql.analysis import ledger
from aql.analysis.ledger import AGREES, DEPENDS, DIFFERS, UNTESTABLE, FactTable, Sources

MAPS = ["m1", "m2"]


class FakeSources(Sources):
    """Sources whose files are given: name -> a DataFrame (a table) or a dict (a fact file)."""

    def __init__(self, files: dict, readings: dict | None = None):
        super().__init__("/nonexistent")
        self.files = files
        self.readings = readings or {"default readings": {}}

    def table(self, name):
        if name not in self.files:
            raise ledger.MissingDataError(self.path(name), name)
        self._used.append(name)
        return self.files[name]

    def facts(self, name):
        values = self.files.get(name)
        if values is None:
            raise ledger.MissingDataError(self.path(name), name)
        self._used.append(name)
        table = pd.DataFrame({"fact": list(values), "value": ["" if v is None else str(v) for v in values.values()],
                              "meaning": [f"the meaning of {k}" for k in values]})
        return FactTable(name, table)

    def spec_readings(self, spec):
        return self.readings


def per_map(maps=MAPS, **variants):
    """study_maps and '<map>|<variant>|<quantity>' facts, the same on every map."""
    values = {"study_maps": ", ".join(maps), "study_seeds": 10, "study_episodes": 500}
    for m in maps:
        for variant, quantities in variants.items():
            for quantity, value in quantities.items():
                values[f"{m}|{variant}|{quantity}"] = value
    return values


def run(claim_id, files, readings=None):
    return ledger.entry(claim_id, FakeSources(files, readings))


# --- the claims read from the map without fail cells: one judgement for three rows ------------------

NOFAIL = {"nofail|default|identical": 20, "nofail|default|seeds": 20, "nofail|r9|seeds": 20,
          "nofail|r9|fail_episodes": 965}


@pytest.mark.parametrize("claim_id", ["aql-extends-ql", "aql-same-without-fails", "aql-only-fail-envs"])
@pytest.mark.parametrize("r9_identical, verdict", [(0, DEPENDS), (20, AGREES)])
def test_no_fail_claims_share_one_judgement(claim_id, r9_identical, verdict):
    e = run(claim_id, {"claims_measured": {**NOFAIL, "nofail|r9|identical": r9_identical}})
    assert e.verdict == verdict
    assert f"identical in 20 of 20 seeds under the default readings" in e.numbers
    assert f"in {r9_identical} of 20 (965 accelerated episodes" in e.numbers
    others = [run(i, {"claims_measured": {**NOFAIL, "nofail|r9|identical": r9_identical}})
              for i in ("aql-extends-ql", "aql-same-without-fails", "aql-only-fail-envs")]
    assert len({(o.numbers, o.verdict, o.note) for o in others}) == 1


# --- the reward: six readings ----------------------------------------------------------------------

def reward_measured(qn_nearest=974.97, algorithm="ql"):
    variants = ["ql"] if algorithm == "ql" else ["aql", "aql_qnof"]
    values = {"study_maps": "m1", "study_seeds": 10}
    readings = {"qn_path": (qn_nearest, 970.0, 974.97), "qt_path": (974.97, 970.0, 974.97),
                "return_from_start": (2.78, 2.78, 2.78), "last_episode": (100.0, 100.0, 100.0),
                "training_total": (-400.0, -7400.0, -400.0), "training_discounted": (43.2, -11000.0, 43.2)}
    for v in variants:
        values[f"m1|{v}|reward|runs_at_length"] = 5
        for name, (nearest, lo, hi) in readings.items():
            values[f"m1|{v}|reward|{name}|nearest"] = nearest
            values[f"m1|{v}|reward|{name}|min"] = lo
            values[f"m1|{v}|reward|{name}|max"] = max(hi, nearest)
    return values


FIG4_REWARD = {"reward_ql_paper": 975.7, "reward_ql_length": 35, "reward_ql_formula": 974.97,
               "reward_ql_qn_max": 974.97, "reward_ql_qn_median": 974.97, "reward_ql_seeds": 289,
               "reward_ql_n_fit": 35.28, "seeds": 1000}


def test_reward_differs_only_when_every_reading_fails():
    e = run("ql-total-reward-975-7", {"fig4_learning_curve_verdict": FIG4_REWARD, "claims_measured": reward_measured()})
    assert e.verdict == DIFFERS
    assert "read six ways" in e.numbers and "nearest 975" in e.numbers
    assert "0.73 from it (within the inference's 2.5)" in e.note
    fits = run("ql-total-reward-975-7", {"fig4_learning_curve_verdict": FIG4_REWARD,
                                         "claims_measured": reward_measured(qn_nearest=975.72)})
    assert fits.verdict == DEPENDS and "it does under the sum of QN along the final greedy path" in fits.note
    # 0.05 is the paper's precision: 975.76 is off by 0.06
    off = run("ql-total-reward-975-7", {"fig4_learning_curve_verdict": FIG4_REWARD,
                                        "claims_measured": reward_measured(qn_nearest=975.76)})
    assert off.verdict == DIFFERS


# --- never visited: run by run, two readings --------------------------------------------------------

def never_visited(early, literal, runs=200):
    return {"claims_measured": per_map(ql={"runs": runs, "never_updated_early_all": early,
                                           "never_updated_all": literal}),
            "map_ensemble_maps": pd.DataFrame({"avoids_paper_pairs_within_35": [True, False]})}


@pytest.mark.parametrize("early, literal, verdict", [(140, 0, DEPENDS), (19, 0, DIFFERS), (40, 25, AGREES)])
def test_never_visited_is_judged_per_run(early, literal, verdict):
    e = run("ql-never-visited-pairs", never_visited(early, literal))
    assert e.verdict == verdict
    assert f"m1 {early} of 200 early, {literal} of 200 literal" in e.numbers
    assert "1 of 2 generated maps" in e.numbers


# --- Q values settle earlier: a seed that never settles is later than any ------------------------------

def never_updated(rows):
    return pd.DataFrame([{"variant": v, "pair": p, "seeds": 100, "seeds_converged": k,
                          "converged_from_median_episode": m, "final_updates_median": 200.0}
                         for v, p, k, m in rows])


def test_q_convergence_counts_never_as_later_than_any():
    rows = [("ql", "Q(1,1)", 100, 260.0), ("aql", "Q(1,1)", 0, float("nan")), ("aql_qnof", "Q(1,1)", 100, 220.0),
            # 40 of 100 settle: the median over every seed is never, however early those 40 are
            ("ql", "Q(2,1)", 100, 300.0), ("aql", "Q(2,1)", 0, float("nan")), ("aql_qnof", "Q(2,1)", 40, 100.0),
            ("ql", "Q(3,1)", 10, 100.0), ("aql", "Q(3,1)", 0, float("nan")), ("aql_qnof", "Q(3,1)", 20, 90.0)]
    files = {"fig5_q_values_never_updated": never_updated(rows),
             "fig5_q_values_verdict": {"tolerance_percent": 1.0, "seeds": 100}}
    e = run("aql-q-convergence-improved", files)
    # over the converged seeds #4 would be earlier on all three; counted right, on 1 of the 2 compared
    assert "Q(2,1) 300 / never / never" in e.numbers
    assert "0 of 2 of the pairs" in e.numbers and "1 of 2 with QN updated" in e.numbers
    assert e.verdict == DIFFERS
    assert "Q(3,1) settle in at most half the seeds" in e.note
    rows[5] = ("aql_qnof", "Q(2,1)", 70, 100.0)  # more than half settle, not all: bounds 100 .. never
    e = run("aql-q-convergence-improved", {**files, "fig5_q_values_never_updated": never_updated(rows)})
    assert "Q(2,1) 300 / never / 100 or later" in e.numbers and "undecided" in e.note


def test_q_convergence_takes_the_every_seed_median_where_the_table_has_it():
    """With the notebook's median over every seed, the bounds give way to it: 70 of 100 settling from a
    median 100 is '100 or later' from the counts alone, and exactly 150 from the column."""
    rows = [("ql", "Q(1,1)", 100, 260.0), ("aql", "Q(1,1)", 0, float("nan")), ("aql_qnof", "Q(1,1)", 70, 100.0)]
    table = never_updated(rows).assign(converged_from_median_all_episode=[260.0, float("nan"), 150.0])
    e = run("aql-q-convergence-improved", {"fig5_q_values_never_updated": table,
                                            "fig5_q_values_verdict": {"tolerance_percent": 1.0, "seeds": 100}})
    assert "Q(1,1) 260 / never / 150" in e.numbers and "1 of 1 with QN updated" in e.numbers


# --- high alpha ------------------------------------------------------------------------------------

ALPHA = {"alphas": "0.1, 0.5, 0.9", "late": 100, "noisy_cells": 40, "ql_q_cells": 6, "ql_q_cells_scattered": 1,
         "ql_sd_rises_scattered": 1, "ql_step_rises_scattered": 1, "ql_sd_rises": 1, "ql_step_rises": 2,
         "ql_policy_cells": 14, "ql_policy_variance_higher_at_high_alpha": 12, "ql_policy_variance_rises": 8}


def test_high_alpha_says_how_many_cells():
    e = run("high-alpha-oscillates-nondeterministic", {"stochastic_verdict": ALPHA})
    assert e.verdict == AGREES
    assert "in 6 cells, 1 of them" in e.numbers and "in 1 of 1" in e.numbers and "0 of 5" in e.numbers
    assert "12 of 14 cells" in e.numbers and "1 cell of 40" in e.note
    assert run("high-alpha-oscillates-nondeterministic",
               {"stochastic_verdict": {**ALPHA, "ql_sd_rises_scattered": 0, "ql_sd_rises": 0}}).verdict == DIFFERS
    assert run("high-alpha-oscillates-nondeterministic",
               {"stochastic_verdict": {**ALPHA, "ql_policy_variance_higher_at_high_alpha": 7}}).verdict == DIFFERS


# --- the final paths at tau_min: one reading for two claims ----------------------------------------

def final_paths(mean, only, paths=20):
    cell = {"p_greedy_mean_median": mean, "p_greedy_only_share_median": only, "paths": paths, "table_runs": 20,
            "fail_share_1_200": 1.0, "fail_share_201_end": 0.2, "last_fail_median": 279.0}
    return {"claims_measured": {**per_map(maps=["fig3_reconstruction"], ql=cell, aql=cell, aql_qnof=cell),
                                "config|tau_min": 1.0, "tau|first_at_min": 199}}


@pytest.mark.parametrize("mean, only, exploit, only_max", [(0.91, 0.74, AGREES, DEPENDS), (0.99, 0.95, AGREES, AGREES),
                                                           (0.4, 0.1, DIFFERS, DEPENDS)])
def test_greedy_choice_claims_read_the_same_data(mean, only, exploit, only_max):
    a = run("exploitation-after-200", final_paths(mean, only))
    b = run("ql-greedy-at-convergence", final_paths(mean, only))
    assert (a.verdict, b.verdict) == (exploit, only_max)
    assert f"{round(100 * only)}% of the path's states" in b.numbers
    assert "ql-greedy-at-convergence" in a.note and "exploitation-after-200" in b.note


# --- the convergence theorem -------------------------------------------------------------------------

def theorem(at_many, many=100):
    values = per_map(maps=["m1"], ql={})
    values.update({"theorem|seeds": 3, "theorem|episodes": 5000, "theorem|tau": 20.0, "theorem|m1|pairs_1": 120,
                   "theorem|m1|at_q_star_1": 110, "theorem|m1|pairs_100": many, "theorem|m1|at_q_star_100": at_many,
                   "theorem|m1|worst_gap_many": 0.0})
    fig5 = pd.DataFrame([{"variant": "ql", "pair": "Q(67,1)", "seeds": 1000, "seeds_converged": 206,
                          "final_updates_median": 633.0}])
    return {"claims_measured": values, "fig5_q_values_never_updated": fig5}


@pytest.mark.parametrize("claim_id", ["ql-converges-with-visits-intro", "ql-converges-with-visits-ii",
                                      "rl-maximize-long-term"])
def test_convergence_theorem_on_long_runs(claim_id):
    e = run(claim_id, theorem(100))
    assert e.verdict == AGREES and "100 of 100" in e.numbers
    assert run(claim_id, theorem(98)).verdict == DIFFERS  # 98% < the 99% of RULES


def test_theorem_keeps_the_500_episode_context():
    e = run("ql-converges-with-visits-ii", theorem(100))
    assert "Q(67,1) take at least 100 updates (median) and settle in at most half the seeds" in e.numbers


# --- start high -------------------------------------------------------------------------------------

def start(medians):
    values = per_map(maps=["m1"], ql={})
    values.update({"start|taus": "1, 10, 50, 200", "start|seeds": 40})
    for v, by_tau in medians.items():
        for t, m in zip((1, 10, 50, 200), by_tau):
            values[f"start|m1|{v}|{t}|convergence_median"] = m
    return {"claims_measured": values}


NEVER = float("nan")


def test_tau_high_then_low_compares_starts():
    e = run("tau-high-then-low", start({"ql": (196, 200, 250, 345), "aql": (NEVER,) * 4, "aql_qnof": (205, 210, 260, 346)}))
    assert e.verdict == DIFFERS and "default never under any" in e.numbers and "0 of 2" in e.note
    e = run("tau-high-then-low", start({"ql": (400, 380, 350, 300), "aql": (NEVER,) * 4, "aql_qnof": (NEVER, 500, 400, 300)}))
    assert e.verdict == AGREES and "Q-learning never" not in e.numbers and "#4 never / 500 / 400 / 300" in e.numbers
    e = run("tau-high-then-low", start({"ql": (400, 380, 350, 300), "aql": (NEVER,) * 4, "aql_qnof": (205, 210, 260, 346)}))
    assert e.verdict == DEPENDS


# --- gamma, c, off-policy -----------------------------------------------------------------------------

def test_gamma_horizon_holds_by_construction():
    values = {"gamma|0.1|value_at_start": 1e-30, "gamma|0.5|value_at_start": 2.3e-8,
              "gamma|0.9|value_at_start": 3.43, "gamma|0.99|value_at_start": 72.5}
    e = run("gamma-horizon", {"claims_measured": values})
    assert e.verdict == AGREES and e.by_construction and "gamma 0.99: 72.5" in e.numbers
    e = run("gamma-horizon", {"claims_measured": {**values, "gamma|0.99|value_at_start": 3.0}})
    assert e.verdict == DIFFERS


def c_study(medians):
    values = {"c_study|sizes": "10, 20", "c_study|values": "1, 3", "c_study|seeds": 10, "c_study|episodes": 1000}
    for (n, c), m in medians.items():
        values[f"c_study|{n}|{c}|median"] = m
        values[f"c_study|{n}|{c}|converged"] = 0 if math.isnan(m) else 10
    return {"claims_measured": values}


def test_c_larger_for_larger_maps():
    e = run("c-larger-for-large-state-space", c_study({(10, 1): 169, (10, 3): 187, (20, 1): 288, (20, 3): 305}))
    assert e.verdict == DIFFERS and "10 x 10: 1, 20 x 20: 1" in e.numbers
    e = run("c-larger-for-large-state-space", c_study({(10, 1): 169, (10, 3): 187, (20, 1): 320, (20, 3): 305}))
    assert e.verdict == AGREES and "20 x 20: 3" in e.numbers
    e = run("c-larger-for-large-state-space", c_study({(10, 1): 169, (10, 3): 187, (20, 1): NEVER, (20, 3): NEVER}))
    assert e.verdict == UNTESTABLE


def off_policy(q_pi=1.18, settled=20):
    values = theorem(100)["claims_measured"]
    values.update({"schedules": "tau = 200 - k, floor 1 (eq. (6)), constant tau 1, constant tau 200",
                   "onpolicy|q_star_start": 3.43, "onpolicy|tau_1|q_pi_start": q_pi,
                   "onpolicy|tau_20|q_pi_start": -0.28})
    for name, reach in (("tau = 200 - k, floor 1 (eq. (6))", 20), ("constant tau 1", 20), ("constant tau 200", 0)):
        values[f"schedule|{name}|ql|reach_goal"] = reach
        values[f"schedule|{name}|ql|settled"] = settled if reach else 0
    return {"claims_measured": values}


def test_off_policy():
    e = run("ql-off-policy", off_policy())
    assert e.verdict == AGREES and "2 of 2 behaviour schedules" in e.numbers and "1.18 at tau 1" in e.numbers
    assert run("ql-off-policy", off_policy(settled=10)).verdict == DIFFERS
    assert run("ql-off-policy", off_policy(q_pi=3.43)).verdict == DIFFERS


# --- thresholds on the study's facts -------------------------------------------------------------------

@pytest.mark.parametrize("l_share, verdict", [(0.97, DIFFERS), (0.5, AGREES)])
def test_trace_length_depends_on_environment(l_share, verdict):
    e = run("trace-length-depends-on-environment",
            {"claims_measured": {**per_map(aql={"l_2c_share": l_share, "m_median": 20.0}), "c": 3}})
    assert e.verdict == verdict and "l = 2c = 6" in e.numbers


def test_qf_not_updated_every_step():
    f = per_map(aql={"blame_steps_share": 0.01, "blamed_pairs_median": 30.0},
                aql_qnof={"blame_steps_share": 0.02, "blamed_pairs_median": 30.0})
    f["tau|first_at_min"] = 199
    f["fig3_reconstruction|aql|blamed_pairs_median"] = 30.0
    assert run("qf-not-updated-every-step", {"claims_measured": f}).verdict == AGREES
    f["m1|aql|blame_steps_share"] = 1.0
    assert run("qf-not-updated-every-step", {"claims_measured": f}).verdict == DEPENDS


@pytest.mark.parametrize("aql_share, verdict", [(0.5, AGREES), (0.3, DIFFERS)])
def test_next_episode_goal_after_fail(aql_share, verdict):
    f = per_map(ql={"goal_after_fail": 0.4}, aql={"goal_after_fail": aql_share}, aql_qnof={"goal_after_fail": aql_share})
    assert run("main-principle-next-episode", {"claims_measured": f}).verdict == verdict


@pytest.mark.parametrize("aql_share, verdict", [(0.1, AGREES), (0.3, DIFFERS)])
def test_avoids_fail_late(aql_share, verdict):
    f = per_map(ql={"fail_share_201_end": 0.2}, aql={"fail_share_201_end": aql_share},
                aql_qnof={"fail_share_201_end": aql_share})
    e = run("aql-avoids-fail-as-learning-progresses", {"claims_measured": f})
    assert e.verdict == verdict and "Q-learning 20%" in e.numbers


def test_more_experience_of_the_meaningful_space():
    q = {"train_steps_total": 1000, "fail_moves": 100, "runs": 10, "meaningful_pairs_median": 900.0}
    more = {"train_steps_total": 2000, "fail_moves": 100, "runs": 10, "meaningful_pairs_median": 1000.0}
    f = per_map(maps=["fig3_reconstruction"], ql={**q, "table_runs": 20}, aql=more, aql_qnof=q)
    e = run("more-exploratory-meaningful", {"claims_measured": f})
    assert e.verdict == DEPENDS and "Q-learning 90, accelerated 190 (default), 90 (#4)" in e.numbers


@pytest.mark.parametrize("median, verdict", [(343.0, AGREES), (40.0, DIFFERS)])
def test_numerous_trials(median, verdict):
    files = {"fig4_learning_curve_verdict": {"ql_convergence_median": median, "ql_convergence_min": 30.0, "seeds": 1000},
             "claims_measured": {"fig3_reconstruction|ql|train_steps_median": 150000.0}}
    e = run("rl-numerous-trials", files)
    assert e.verdict == verdict and f"median episode {median:.0f}" in e.numbers


# --- setup facts the code fixes: by construction ---------------------------------------------------

CONFIG = {"config|c": 3, "config|p_min": 0.1, "config|p_max": 0.9, "config|alpha": 0.9, "config|gamma": 0.9,
          "config|tau_max": 200.0, "config|tau_min": 1.0, "config|greedy_cap": 1000, "config|first_k": 1,
          "tau|episode_1": 199.0, "tau|first_at_min": 199, "tau|at_min_after": True}


@pytest.mark.parametrize("claim_id, change, verdict", [
    ("params-c-pmin-pmax", {}, AGREES), ("params-c-pmin-pmax", {"config|c": 4}, DIFFERS),
    ("alpha-gamma-0-9", {}, AGREES), ("alpha-gamma-0-9", {"config|gamma": 0.95}, DIFFERS),
    ("tau-max-200", {}, AGREES), ("tau-max-200", {"config|tau_max": 100.0}, DIFFERS),
    ("tau-min-1", {}, AGREES), ("tau-min-1", {"tau|at_min_after": False}, DIFFERS),
    ("greedy-cap-1000", {}, AGREES), ("greedy-cap-1000", {"config|greedy_cap": 500}, DIFFERS),
])
def test_config_claims(claim_id, change, verdict):
    e = run(claim_id, {"claims_measured": {**CONFIG, **change}})
    assert e.verdict == verdict and e.by_construction and e.note.startswith("by construction: ")


WORLD = {"world|cells_with_4_actions": 324, "world|interior_cells": 324, "world|interior_min_actions": 4,
         "world|states": 400, "world|actions": "1 East, 2 West, 3 South, 4 North", "world|corner_actions": "2",
         "world|edge_actions": "3", "world|corner_cells": 4, "world|edge_cells": 72, "world|max_outcomes": 1,
         "world|stochastic": False, "world|fail_reward": "-100", "world|other_reward": "0", "world|goal_reward": "100",
         "style|ql": "solid", "style|aql": "dotted"}


@pytest.mark.parametrize("claim_id, change, verdict", [
    ("four-actions", {}, AGREES), ("four-actions", {"world|interior_min_actions": 3}, DIFFERS),
    ("edge-states-2-or-3-actions", {}, AGREES), ("edge-states-2-or-3-actions", {"world|edge_actions": "2, 3"}, DIFFERS),
    ("deterministic-world", {}, AGREES), ("deterministic-world", {"world|max_outcomes": 2}, DIFFERS),
    ("fail-reward-minus-100", {}, AGREES), ("fail-reward-minus-100", {"world|other_reward": "-1, 0"}, DIFFERS),
    ("fig4-axes-and-lines", {}, AGREES), ("fig5-line-styles", {"style|aql": "dashed"}, DIFFERS),
])
def test_world_claims(claim_id, change, verdict):
    e = run(claim_id, {"claims_measured": {**WORLD, **change}})
    assert e.verdict == verdict and e.by_construction


def test_map_claims_by_construction():
    m = {"state_394_holds": True, "state_191_holds": True, "state_67_holds": False,
         "state_394_this_map": "next to a goal", "state_191_this_map": ".", "state_67_this_map": "F"}
    e = run("fig5-panels-near-goals-arbitrary", {"fig3_map_verdict": m})
    assert e.verdict == DIFFERS and e.by_construction and "67: F" in e.numbers
    e = run("fig5-panels-near-goals-arbitrary", {"fig3_map_verdict": {**m, "state_67_holds": True}})
    assert e.verdict == AGREES and "the reconstruction was drawn" in e.note


TABLES = {"c": 3, "memory_pairs": 7, "max_l": 6, "l_values": "0, 1, 2, 4, 6", "checked_l": "all as eq. (4)",
          "p_max": 0.9, "one_minus_pmax": 0.1}


@pytest.mark.parametrize("claim_id, change, verdict", [
    ("trace-length-max-2c", {}, AGREES), ("trace-length-max-2c", {"max_l": 7}, DIFFERS),
    ("memory-2c", {}, DEPENDS), ("memory-2c", {"memory_pairs": 6}, AGREES),
    ("pmax-below-one", {}, AGREES), ("pmax-below-one", {"p_max": 1.0}, DIFFERS),
])
def test_table_claims(claim_id, change, verdict):
    f = {**TABLES, **change}
    if f["p_max"] >= 1:  # log(0) is not a number to print
        with pytest.raises(ValueError):
            run(claim_id, {"table1_2_algorithms_verdict": f})
        return
    assert run(claim_id, {"table1_2_algorithms_verdict": f}).verdict == verdict


def test_small_memory_by_c():
    files = {"table1_2_algorithms_verdict": TABLES, "claims_measured": {"world|states": 400}}
    e = run("aql-small-memory-user-set", files)
    assert e.verdict == AGREES and "7 pairs = 2c + 1 at c = 3" in e.numbers
    e = run("aql-small-memory-user-set", {**files, "table1_2_algorithms_verdict": {**TABLES, "memory_pairs": 30}})
    assert e.verdict == DIFFERS


def test_fail_state_is_failure_from_the_blame_check():
    check = pd.DataFrame({"outcome": ["fail", "fail", "goal"], "steps_match": [True, True, False],
                          "max_p_gap": [0.0, 0.0, 1.0]})
    e = run("fail-state-is-failure", {"table1_2_algorithms_check": check})
    assert e.verdict == AGREES and "in 2 fail episodes" in e.numbers and e.by_construction
    check.loc[1, "steps_match"] = False
    assert run("fail-state-is-failure", {"table1_2_algorithms_check": check}).verdict == DIFFERS


def test_fig1_caption():
    f = {"boxes": 10, "equations_drawn": "1, 2, 3, 4, 5, 6", "functions": 14, "not_reached": 0,
         "equations_not_drawn": "none"}
    assert run("fig1-caption", {"fig1_block_diagram_verdict": f}).verdict == AGREES
    assert run("fig1-caption", {"fig1_block_diagram_verdict": {**f, "not_reached": 2}}).verdict == DIFFERS


def test_grid_world_purpose():
    readings = pd.DataFrame([{"reading": "default readings", "algorithm": a, "at_optimum": k, "runs": 200}
                             for a, k in (("ql", 47), ("aql", 0))])
    files = {"claims_measured": {"config|gamma": 0.9, "gamma|0.9|value_at_start": 100 * 0.9 ** 32},
             "fig6_optimal_path_verdict": {"shortest": 33}, "readings": readings}
    e = run("grid-world-purpose", files)
    assert e.verdict == AGREES and "Q-learning 47 of 200" in e.numbers
    files["fig6_optimal_path_verdict"] = {"shortest": 35}
    assert run("grid-world-purpose", files).verdict == DIFFERS


def test_untestable_lineage():
    assert run("two-mode-lineage", {}).verdict == UNTESTABLE


def test_construction_mark_keeps_the_signature():
    """ledger._call passes the claim to an evaluator with two parameters: the mark must keep it."""
    import inspect

    for claim_id in ("aql-modifies-exploration-v", "fig4-axes-and-lines"):
        assert len(inspect.signature(ledger.EVALUATORS[claim_id]).parameters) >= 1
    e = ledger.entry("aql-modifies-exploration-v", FakeSources({"table1_2_algorithms_verdict": {
        "eq2_ratio_gap": 0.0, "one_minus_pmax": 0.1, "ql_q_after_fail": -90.0, "ql_weight_tau_max": 0.64,
        "tau_max": 200.0, "ql_weight_tau_min": 0.0, "tau_min": 1.0}}))
    assert e.verdict == AGREES and e.by_construction and "greedy run is #10" in e.note


FIG4_REWARD_AQL = {"reward_aql_qnof_paper": 971.3, "reward_aql_qnof_length": 33, "reward_aql_qnof_formula": 969.1,
                   "reward_aql_qnof_qn_max": 969.1, "reward_aql_qnof_n_fit": 33.7, "aql_reach": 0, "seeds": 1000}


def test_accelerated_reward_reads_both_accelerated_readings():
    """The accelerated claim's nearest value is taken over the default and #4 runs alike: 971.34 on one of
    them is within the paper's precision (0.05) of 971.3, 971.36 is not."""
    values = reward_measured(qn_nearest=974.97, algorithm="aql")
    e = run("aql-total-reward-971-3", {"fig4_learning_curve_verdict": FIG4_REWARD_AQL, "claims_measured": values})
    assert e.verdict == DIFFERS
    assert "the accelerated algorithm, default readings and #4" in e.numbers
    assert "no accelerated run reaches a goal there (0 of 1,000)" in e.numbers
    assert "at most 969.1 = 100 (1 - 0.9^n) / 0.1" in e.numbers and "fits n = 33.7 actions" in e.numbers
    for nearest, verdict in ((971.34, DEPENDS), (971.36, DIFFERS)):
        values = reward_measured(algorithm="aql")
        values["m1|aql_qnof|reward|qn_path|nearest"] = nearest  # on #4's runs only
        e = run("aql-total-reward-971-3", {"fig4_learning_curve_verdict": FIG4_REWARD_AQL, "claims_measured": values})
        assert e.verdict == verdict, nearest
