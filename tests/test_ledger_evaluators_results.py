"""The ledger's evaluators of the paper's results (faster, more exploratory, the schedules, the single-run
numbers, the figures' captions) on inputs fixed by hand, as in test_ledger_evaluators.py: tiny tables and
fact files through its FakeSources, the verdict and the numbers checked against values worked out by hand.

Where an evaluator has a threshold, a second input on the other side of it shows the verdict move. The
inputs are chosen so that a wrong join (the wrong algorithm's or reading's row), a wrong denominator or a
wrong order would print a different string. :func:`ledger.entry` runs the evaluator alone: the weighing
over the inference's worlds (build_ledger's _with_worlds) is tested in test_worlds.py, not here."""

from __future__ import annotations

import pandas as pd
import pytest

from aql.analysis import ledger
from aql.analysis.ledger import AGREES, DEPENDS, DIFFERS, UNTESTABLE

# tests/ is no package: pytest puts it on sys.path (rootdir import, as test_worlds.py imports test_inference)
from test_ledger_evaluators import FakeSources, run

NAN = float("nan")
DEFAULT = "default readings"
R4 = "#4 QN also updated on a fail move"
R3 = "#3 a fail state does not end the episode"
R9 = "#9 1,000 training steps count as a failure"
R10 = "#10 greedy run over QN"
R14 = "#14 k = 0 in the first episode"
# the readings of data/sweeps/readings_reconstruction.yaml the evaluators look up by their options
READINGS = {DEFAULT: {}, R4: {"q_normal_on_fail": True}, R10: {"greedy_values": "normal"}}


def same_judgement(claim_ids, files, readings=READINGS):
    """The entries of claims that share one evaluator, and whether they are one judgement."""
    entries = [run(i, files, readings) for i in claim_ids]
    return entries, len({(e.numbers, e.verdict, e.note, e.by_construction) for e in entries}) == 1


# --- significantly faster: the accelerated median first and a paired Wilcoxon p below 0.05 ----------

SIGNIFICANTLY = ["aql-faster-abstract", "aql-convincingly-better-intro", "aql-performance-enhanced",
                 "aql-significantly-faster-v"]
WORLD_A, WORLD_B = "the reconstruction, default readings", "consistent #1 (scattered_180)"


def statistics(p_b=0.0123, difference_b=186.0, aql_b=92.0):
    """Two worlds of data/statistics.csv: A, where the accelerated algorithm never converges (its
    Wilcoxon p tiny, for Q-learning); B, where it is first by 183 episodes."""
    rows = [
        {"world": WORLD_A, "map": "fig3_reconstruction", "seeds": 1000, "ql_median": 343.0, "ql_ci_low": 342.0,
         "ql_ci_high": 344.0, "aql_median": NAN, "aql_ci_low": NAN, "aql_ci_high": NAN, "aql_first": 0.0,
         "median_difference": -158.0, "wilcoxon_p": 3.2e-165, "p_margin_independent": 0.0},
        {"world": WORLD_B, "map": "consistent_1_scattered_180", "seeds": 400, "ql_median": 275.0, "ql_ci_low": 274.0,
         "ql_ci_high": 277.0, "aql_median": aql_b, "aql_ci_low": 91.0, "aql_ci_high": 93.0, "aql_first": 0.944,
         "median_difference": difference_b, "wilcoxon_p": p_b, "p_margin_independent": 0.229563},
    ]
    return {"statistics": pd.DataFrame(rows)}


@pytest.mark.parametrize("claim_id", SIGNIFICANTLY)
def test_significantly_faster_holds_only_where_first_and_significant(claim_id):
    e = run(claim_id, statistics())
    assert e.verdict == DEPENDS and not e.by_construction
    assert e.numbers == (
        "the reconstruction, default readings (1,000 seeds): Q-learning median 343 [95% CI 342–344], accelerated "
        "never [never–never], accelerated first on 0% of seeds, Wilcoxon p 3.2e-165; one run of each shows the "
        "paper's margin with probability 0; "
        "consistent #1 (scattered_180) (400 seeds): Q-learning median 275 [95% CI 274–277], accelerated 92 "
        "[91–93], accelerated first on 94% of seeds, Wilcoxon p 0.012; one run of each shows the paper's margin "
        "with probability 0.23.")
    # world A's p is tiny, but for Q-learning: significant only where the accelerated median is first
    assert e.note == ("significantly faster: the accelerated median first and the paired Wilcoxon p below 0.05; "
                      "holds for consistent #1 (scattered_180); not for the reconstruction, default readings")


@pytest.mark.parametrize("claim_id", SIGNIFICANTLY)
@pytest.mark.parametrize("p_b, difference_b, verdict", [
    (0.049, 186.0, DEPENDS),   # below the 0.05 of RULES
    (0.05, 186.0, DIFFERS),    # not below it
    (0.0123, -2.0, DIFFERS),   # the medians say first, the paired differences say later
])
def test_significantly_faster_threshold(claim_id, p_b, difference_b, verdict):
    e = run(claim_id, statistics(p_b=p_b, difference_b=difference_b))
    assert e.verdict == verdict
    if verdict == DIFFERS:
        assert e.note.endswith("; in no world")


def test_significantly_faster_agrees_when_every_world_holds():
    files = statistics()
    files["statistics"].loc[0, ["aql_median", "median_difference", "wilcoxon_p"]] = [300.0, 40.0, 0.001]
    e = run("aql-significantly-faster-v", files)
    assert e.verdict == AGREES and e.note.endswith("; in every world")
    assert "accelerated 300 [never–never]" in e.numbers and "Wilcoxon p 0.001;" in e.numbers


def test_significantly_faster_claims_share_one_judgement():
    entries, same = same_judgement(SIGNIFICANTLY, statistics())
    assert same and entries[0].verdict == DEPENDS


# --- faster and more exploratory: the conjunction of the two evaluations ----------------------------

FASTER_AND_MORE = ["more-exploratory-organization", "more-exploratory-iii-b"]


def faster_files(aql_default=NAN, aql_r4=300.0, faster_cells=("aql", "ql", "ql", "neither"),
                 ensemble=(0.25, 0.75)):
    """The files of the 'faster' half: two readings on the reconstruction (Q-learning 345 under both),
    the factorial's cells, the generated maps by reading, Fig. 4's headline."""
    readings = pd.DataFrame([
        {"reading": DEFAULT, "algorithm": "ql", "convergence_median": 345.0},
        {"reading": DEFAULT, "algorithm": "aql", "convergence_median": aql_default},
        {"reading": R4, "algorithm": "aql", "convergence_median": aql_r4},  # aql before ql: found by name
        {"reading": R4, "algorithm": "ql", "convergence_median": 345.0},
    ])
    head = pd.DataFrame([
        {"reading": "aql_qnof", "convergence episode, median [IQR]": "334 [298–never]", "seeds converged": "637 / 1000"},
        {"reading": "aql", "convergence episode, median [IQR]": "—", "seeds converged": "0 / 1000"},
        {"reading": "ql", "convergence episode, median [IQR]": "343 [332–355]", "seeds converged": "1000 / 1000"},
    ])
    return {"readings": readings, "readings_factorial_cells": pd.DataFrame({"faster": list(faster_cells)}),
            "map_ensemble_by_reading": pd.DataFrame({"reading": [DEFAULT, R4], "share_aql_first": list(ensemble)}),
            "fig4_learning_curve_headline": head, "fig4_learning_curve_verdict": {"seeds": 1000}}


def more_facts(qnof_pairs_m1=1010):
    """Pairs and states taken by episode 200 on two maps: more by 2% is more than 1,020 pairs against
    Q-learning's 1,000 (and 306 states against 300)."""
    values = {"study_maps": "m1, m2", "study_seeds": 10}
    by_map = {"m1": {"ql": (1000, 300, 1500), "aql": (1030, 310, 1600), "aql_qnof": (qnof_pairs_m1, 320, 1550)},
              "m2": {"ql": (800, 200, 1200), "aql": (900, 250, 1300), "aql_qnof": (850, 210, 1250)}}
    for m, variants in by_map.items():
        for v, (pairs, states, total) in variants.items():
            values[f"{m}|{v}|pairs_visited_by_200_median"] = pairs
            values[f"{m}|{v}|states_visited_by_200_median"] = states
            values[f"{m}|{v}|pairs_visited_median"] = total
    return {"claims_measured": values}


FASTER_TEXT = (
    "faster: reconstruction, default readings (1,000 seeds, Fig. 4): Q-learning median 343 [332–355] (1000 / 1000 "
    "converge); accelerated never (0 / 1000 converge); one reading at a time on the reconstruction (medians, a run "
    "that never converges later than any): accelerated first under 1 of 2 readings (#4 QN also updated on a fail "
    "move: 300 against 345); the factorial of #3-#10 on the reconstruction: accelerated first in 1 of 4 "
    "combinations, Q-learning in 2, neither converging in 1; on the generated maps, the share where the accelerated "
    "algorithm converges first: default readings 25%; #4 QN also updated on a fail move 75%.")
MORE_TEXT = (
    " More exploratory: distinct state-action pairs taken by episode 200 (median over 10 seeds): m1: Q-learning "
    "1,000, accelerated 1,030 (default), 1,010 (#4); states 300 / 310 / 320; m2: Q-learning 800, accelerated 900 "
    "(default), 850 (#4); states 200 / 250 / 210. By episode 500 (Q-learning / accelerated / #4): m1: 1,500 / "
    "1,600 / 1,550; m2: 1,200 / 1,300 / 1,250.")


@pytest.mark.parametrize("claim_id", FASTER_AND_MORE)
def test_faster_and_more_quotes_both_halves(claim_id):
    e = run(claim_id, {**faster_files(), **more_facts()}, READINGS)
    assert e.numbers == FASTER_TEXT + MORE_TEXT
    # faster: first under #4, in the factorial and on most maps under #4, not under the default readings;
    # more: m1 under #4 takes 1,010 pairs, not above 1,020
    assert e.note == f"faster convergence: {DEPENDS}; more exploratory: {DEPENDS}"
    assert e.verdict == DEPENDS


@pytest.mark.parametrize("claim_id", FASTER_AND_MORE)
@pytest.mark.parametrize("faster, qnof_pairs_m1, faster_verdict, more_verdict, verdict", [
    # every world first / more than 2% more pairs and states everywhere
    (dict(aql_default=200.0, faster_cells=("aql",), ensemble=(0.6, 0.75)), 1021, AGREES, AGREES, AGREES),
    (dict(aql_default=200.0, faster_cells=("aql",), ensemble=(0.6, 0.75)), 1020, AGREES, DEPENDS, DEPENDS),
    # accelerated never first (factorial: Q-learning or neither; maps: half is no majority): differs wins
    (dict(aql_r4=NAN, faster_cells=("ql", "neither"), ensemble=(0.5, 0.5)), 1021, DIFFERS, AGREES, DIFFERS),
])
def test_faster_and_more_combines_the_verdicts(claim_id, faster, qnof_pairs_m1, faster_verdict, more_verdict,
                                               verdict):
    e = run(claim_id, {**faster_files(**faster), **more_facts(qnof_pairs_m1)}, READINGS)
    assert e.note == f"faster convergence: {faster_verdict}; more exploratory: {more_verdict}"
    assert e.verdict == verdict


def test_faster_and_more_claims_share_one_judgement():
    entries, same = same_judgement(FASTER_AND_MORE, {**faster_files(), **more_facts()})
    assert same


# --- Q-learning's values whatever the schedule ---------------------------------------------------------

POLICY = ["ql-not-affected-by-policy", "ql-learned-irrespective-of-policy", "ql-insensitive-to-exploration",
          "ql-convergence-not-affected-by-exploration"]
EQ6, TAU1, TAU200 = "tau = 200 - k, floor 1 (eq. (6))", "constant tau 1", "constant tau 200"


def schedules(tau1_settled=135, tau1_median=196.0, tau200_median=NAN, tau200_reach=0, tau200_converged=0,
              eq6_median=345.0):
    """Q-learning under three schedules (the names as one comma-separated fact, commas inside the first)."""
    values = {"schedules": f"{EQ6}, {TAU1}, {TAU200}"}
    for name, (runs, converged, median, reach, settled) in {
            EQ6: (200, 190, eq6_median, 200, 198), TAU1: (200, 180, tau1_median, 150, tau1_settled),
            TAU200: (200, tau200_converged, tau200_median, tau200_reach, tau200_reach)}.items():
        key = f"schedule|{name}|ql"
        values.update({f"{key}|runs": runs, f"{key}|converged": converged, f"{key}|convergence_median": median,
                       f"{key}|reach_goal": reach, f"{key}|settled": settled})
    return {"claims_measured": values}


@pytest.mark.parametrize("claim_id", POLICY)
def test_ql_values_policy_counts_settled_among_runs_reaching_a_goal(claim_id):
    e = run(claim_id, schedules())
    assert e.numbers == (
        "Q-learning on the reconstruction: tau = 200 - k, floor 1 (eq. (6)): 200 of 200 final greedy runs reach a "
        "goal, 198 of 200 of them with QN along the path at its fixed point; convergence median 345; constant tau "
        "1: 150 of 200 final greedy runs reach a goal, 135 of 150 of them with QN along the path at its fixed "
        "point; convergence median 196; constant tau 200: 0 of 200 final greedy runs reach a goal, 0 of 0 of them "
        "with QN along the path at its fixed point; convergence median never.")
    # 135 of the 150 reaching a goal is 90%, the settled share of RULES (of all 200 runs it would be 68%)
    assert e.verdict == AGREES
    assert e.note == ("the values: QN along each final path at 100 gamma^k; the speed is what the schedule changes; "
                      "under constant tau 200 no final greedy run reaches a goal, so no values to compare")


@pytest.mark.parametrize("claim_id", POLICY)
def test_ql_values_policy_below_the_settled_share(claim_id):
    e = run(claim_id, schedules(tau1_settled=134))  # 134 / 150 < 90%
    assert e.verdict == DEPENDS
    assert e.note.endswith("; holds for tau = 200 - k, floor 1 (eq. (6)); not for constant tau 1")


def test_ql_values_policy_judges_a_schedule_that_reaches_a_goal():
    e = run("ql-not-affected-by-policy", schedules(tau200_reach=10))  # 10 of 10 settled
    assert e.verdict == AGREES and "no values to compare" not in e.note
    assert "constant tau 200: 10 of 200 final greedy runs reach a goal, 10 of 10 of them" in e.numbers


def test_ql_values_policy_claims_share_one_judgement():
    for files in (schedules(), schedules(tau1_settled=134)):
        entries, same = same_judgement(POLICY, files)
        assert same


# --- the exploration trade-off: constant tau 200 against eq. (6) --------------------------------------

def test_tradeoff_agrees_when_constant_high_tau_never_converges():
    e = run("exploration-tradeoff-needed", schedules())
    assert e.verdict == AGREES
    assert e.numbers == ("Q-learning on the reconstruction: tau = 200 - k, floor 1 (eq. (6)): 190 of 200 converge, "
                         "median 345; constant tau 1: 180 of 200 converge, median 196; constant tau 200: 0 of 200 "
                         "converge, median never.")
    # constant tau 1 converges at 196, before eq. (6)'s 345: the note says so
    assert e.note == ("excessive exploration (constant tau 200) converges later than eq. (6)'s decreasing tau; "
                      "but exploiting from the start (constant tau 1) converges earlier still, so the decreasing "
                      "schedule is not what helps (tau-high-then-low)")


def test_tradeoff_differs_when_constant_high_tau_is_earlier():
    e = run("exploration-tradeoff-needed", schedules(tau200_median=300.0, tau200_converged=120, tau1_median=400.0))
    assert e.verdict == DIFFERS
    assert "constant tau 200: 120 of 200 converge, median 300." in e.numbers
    assert e.note == "excessive exploration (constant tau 200) does not converge later"  # tau 1 (400) not earlier


def test_tradeoff_never_under_both_is_not_later():
    e = run("exploration-tradeoff-needed", schedules(eq6_median=NAN))
    assert e.verdict == DIFFERS and "(eq. (6)): 190 of 200 converge, median never" in e.numbers


# --- the fail move's value decreases (eq. (1) by construction) ------------------------------------------

def fail_q(after, init=0.0):
    return {"table1_2_algorithms_verdict": {"ql_q_after_fail": after},
            "fig5_q_values_verdict": {"q_init": init, "aql_never_updated_Q(190,4)": 987, "seeds": 1000}}


def test_fail_q_decreases_from_its_initial_value():
    e = run("ql-fail-q-decreases", fail_q(-90.0))
    assert e.verdict == AGREES and e.by_construction
    assert e.numbers == ("Q-learning: QN of a fail move goes from 0 to -90 after one update; the accelerated "
                         "algorithm (#4's default) never updates the fail move Q(190,4) in 987 of 1,000 seeds")
    assert e.note == ("by construction: eq. (1) was coded as printed; a statement about Q-learning; the "
                      "accelerated algorithm's QN learns it only under #4's alternative")


@pytest.mark.parametrize("after, init", [(0.0, 0.0), (-90.0, -100.0)])
def test_fail_q_that_does_not_go_down_differs(after, init):
    e = run("ql-fail-q-decreases", fail_q(after, init))
    assert e.verdict == DIFFERS and e.by_construction  # compared with the start, not with 0


# --- Fig. 5's caption: the pairs next to the goal converge under both algorithms --------------------

def caption5(ql=(100, 90, 80), aql=(51, 60, 70), qnof=(50, 99, 99), seeds=100):
    values = {"seeds": seeds}
    for prefix, counts in (("ql", ql), ("aql", aql), ("aql_qnof", qnof)):
        for pair, k in zip(("Q(394,1)", "Q(393,1)", "Q(392,1)"), counts):
            values[f"{prefix}_converged_{pair}"] = k
    return {"fig5_q_values_verdict": values}


def test_caption5_needs_more_than_half_the_seeds_per_pair():
    e = run("fig5-caption-convergence", caption5())
    assert e.numbers == ("seeds whose QN of the pairs next to the goal converges by episode 500: Q-learning: "
                         "Q(394,1) 100 of 100, Q(393,1) 90 of 100, Q(392,1) 80 of 100; accelerated, default readings: "
                         "Q(394,1) 51 of 100, Q(393,1) 60 of 100, Q(392,1) 70 of 100; accelerated, #4: Q(394,1) 50 "
                         "of 100, Q(393,1) 99 of 100, Q(392,1) 99 of 100.")
    # 50 of 100 is half, not more than half
    assert e.verdict == DEPENDS
    assert e.note == "holds for accelerated, default readings; not for accelerated, #4"


def test_caption5_agrees_above_half_everywhere():
    assert run("fig5-caption-convergence", caption5(qnof=(51, 99, 99))).verdict == AGREES


def test_caption5_needs_q_learning_to_converge_too():
    e = run("fig5-caption-convergence", caption5(ql=(100, 90, 50), qnof=(51, 99, 99)))
    assert e.verdict == DIFFERS


# --- QT converged to the optimal in 500 episodes: both algorithms on the shortest path ----------------

def optimum(r10=(150, 110), r4_aql=190):
    rows = [(DEFAULT, "ql", 47), (DEFAULT, "aql", 0), (R4, "aql", r4_aql), (R4, "ql", 47),
            (R10, "ql", r10[0]), (R10, "aql", r10[1])]
    return {"readings": pd.DataFrame([{"reading": r, "algorithm": a, "at_optimum": k, "runs": 200} for r, a, k in rows])}


def test_qt_500_holds_where_both_algorithms_reach_half():
    e = run("qt-converges-in-500-episodes", optimum(), READINGS)
    # the best reading by the lower of its two shares: #10 (75%, 55%), not #4 (24%, 95%) whose higher one is larger
    assert e.numbers == ("runs whose final greedy path after 500 episodes is the map's shortest (QT converged to the "
                         "optimal along it), on the reconstruction: default readings, Q-learning: 47 of 200; default "
                         "readings, accelerated: 0 of 200; #4 QN also updated on a fail move, Q-learning: 47 of 200; "
                         "#4 QN also updated on a fail move, accelerated: 190 of 200; the best reading for both: "
                         "#10 greedy run over QN (the lower of the two shares 55%).")
    assert e.verdict == DEPENDS
    assert e.note == ("'converged to the optimal': at least 50% of both algorithms' runs on the shortest path; "
                      "holds for #10 greedy run over QN; not for default readings and #4 QN also updated on a fail move")


@pytest.mark.parametrize("r10, verdict, end", [((150, 100), DEPENDS, "not for default readings and #4"),  # 50%: holds
                                               ((150, 99), DIFFERS, "under no reading")])
def test_qt_500_threshold(r10, verdict, end):
    e = run("qt-converges-in-500-episodes", optimum(r10=r10), READINGS)
    assert e.verdict == verdict and end in e.note


def test_qt_500_agrees_under_every_reading():
    files = optimum()
    files["readings"]["at_optimum"] = 120
    e = run("qt-converges-in-500-episodes", files, READINGS)
    assert e.verdict == AGREES and e.note.endswith("; under every reading")
    assert "the best reading for both: default readings (the lower of the two shares 60%)" in e.numbers


# --- Q-learning's final path of 35 actions --------------------------------------------------------------

def ql_35(final=35.0, seeds=1000, r9=35.0):
    rows = [(DEFAULT, "ql", 33.0, True),  # the default world is Fig. 4's 1,000 seeds, not this 200-seed row
            (DEFAULT, "aql", 35.0, True), (R3, "ql", 33.0, False), (R3, "aql", 35.0, False),
            (R4, "ql", 35.0, True),  # Q-learning's runs are the default's: no world of its own, not quoted
            (R4, "aql", 35.0, False), (R9, "ql", r9, False), (R9, "aql", 35.0, False)]
    head = pd.DataFrame([{"reading": "aql", "final greedy length, median [IQR]": "—"},
                         {"reading": "ql", "final greedy length, median [IQR]": "35 [33–39]"}])
    return {"fig4_learning_curve_verdict": {"ql_final_median": final, "seeds": seeds, "reward_ql_seeds": 289.0},
            "fig4_learning_curve_headline": head,
            "readings": pd.DataFrame([{"reading": r, "algorithm": a, "final_median": m, "same_runs_as_default": s}
                                      for r, a, m, s in rows])}


def test_ql_35_reads_fig4_for_the_default_and_readings_for_the_others():
    e = run("ql-final-length-35", ql_35(), READINGS)
    assert e.numbers == ("Q-learning's final greedy length on the reconstruction: median 35 [33–39] over 1,000 seeds, "
                         "289 seeds exactly 35; under the other readings that change Q-learning's runs: "
                         "#3 a fail state does not end the episode 33; #9 1,000 training steps count as a failure 35")
    assert e.verdict == DEPENDS
    assert e.note == ("holds for the reconstruction (default readings, 1,000 seeds, #9 1,000 training steps count as "
                      "a failure); not for the reconstruction (#3 a fail state does not end the episode)")


@pytest.mark.parametrize("final, r9, verdict", [(35.0, 33.0, DEPENDS), (36.0, 33.0, DIFFERS), (36.0, 35.0, DEPENDS),
                                                (36.0, NAN, DIFFERS)])
def test_ql_35_exact_length(final, r9, verdict):
    e = run("ql-final-length-35", ql_35(final=final, r9=r9), READINGS)
    assert e.verdict == verdict


def test_ql_35_default_label_quotes_the_seeds():
    e = run("ql-final-length-35", ql_35(seeds=500), READINGS)
    assert "over 500 seeds" in e.numbers
    assert "default readings, 500 seeds" in e.note and "1,000 seeds" not in e.note


# --- the accelerated algorithm's convergence at episode 81 -----------------------------------------------

def aql_cells(column, reading_values, cell_values, map_values):
    """The accelerated algorithm's readings (with a Q-learning row each that must not be read), the
    factorial's cells (one Q-learning cell to leave out) and the generated maps, interleaved by reading."""
    paper = 81.0 if column == "convergence_median" else 33.0  # Q-learning's rows: the paper's value, to be left out
    readings = []
    for reading, (value, same) in reading_values.items():
        readings.append({"reading": reading, "algorithm": "ql", column: paper, "same_runs_as_default": True})
        readings.append({"reading": reading, "algorithm": "aql", column: value, "same_runs_as_default": same})
    cells = pd.DataFrame({"algorithm": ["aql"] * len(cell_values) + ["ql"], column: [*cell_values, paper]})
    maps = pd.DataFrame([{"reading": r, column: v} for r, v in map_values])
    return {"readings": pd.DataFrame(readings), "readings_factorial_cells": cells, "map_ensemble": maps}


def predictive():
    rows = [("convergence and length", "all", 0.5), ("the text", "one reading", 0.9), ("the text", "all", 0.0123)]
    return pd.DataFrame([{"observations": o, "reading": r, "p_convergence_matches": p, "p_low": p / 3,
                          "p_high": p + 0.0333} for o, r, p in rows])


AQL_81_FIG4 = {"seeds": 1000, "aql_reach": 0, "qnof_convergence_median": 334.0, "qnof_converged_median": 304.0,
               "qnof_converged": 637, "qnof_converged_by_paper_episode": 3}
# |100 - 81| = 19 and |111 - 81| = 30 are within the 30 of RULES; 112 is not; #10 is within but its runs are
# the default's, so it is no world of its own
AQL_81_READINGS = {DEFAULT: (NAN, True), R4: (100.0, False), R3: (112.0, False), R10: (81.0, True)}
AQL_81_MAPS = [(R4, 80.0), (DEFAULT, NAN), (R4, 150.0), (DEFAULT, 200.0), (R4, 95.0)]


def aql_81(readings=AQL_81_READINGS, cells=(60.0, 111.0, 112.0, NAN), maps=AQL_81_MAPS):
    return {**aql_cells("convergence_median", readings, cells, maps), "fig4_learning_curve_verdict": AQL_81_FIG4,
            "inference_predictive": predictive()}


def test_aql_81_counts_cells_and_maps_within_the_tolerance():
    e = run("aql-convergence-81", aql_81(), READINGS)
    assert e.numbers.startswith("accelerated on the reconstruction (1,000 seeds, Fig. 4): never converges under the "
                                "default readings (0 of 1,000 final greedy runs reach a goal); with QN updated on fail "
                                "moves (#4) median ")
    assert ("3 of 1,000 seeds converged by episode 81; factorial combinations whose median lies within 30 of 81: 2 of 4; "
            "generated maps: #4 QN also updated on a fail move 2 of 3; default readings 0 of 2; ") in e.numbers
    assert e.numbers.endswith("the inference's posterior predictive probability (observation set 'the text', every "
                              "reading alike) that one run converges within 30 episodes of it, given Q-learning's "
                              "numbers: 0.0123 (90% 0.0041-0.0456)")
    assert e.verdict == DEPENDS
    assert e.note == ("our median within 30 episodes of the paper's; holds for the reconstruction (#4 QN also updated "
                      "on a fail move, a combination of #3-#10) and some generated maps (#4 QN also updated on a fail "
                      "move); not for the reconstruction (default readings, #3 a fail state does not end the episode) "
                      "and some generated maps (default readings)")


def test_aql_81_differs_outside_the_tolerance_everywhere():
    e = run("aql-convergence-81", aql_81(readings={DEFAULT: (NAN, True), R4: (112.0, False), R10: (81.0, True)},
                                         cells=(50.0, 112.0), maps=[(R4, 112.0), (DEFAULT, NAN)]), READINGS)
    assert e.verdict == DIFFERS
    assert "within 30 of 81: 0 of 2; generated maps: #4 QN also updated on a fail move 0 of 1; default readings 0 of 1" \
        in e.numbers
    assert e.note == "our median within 30 episodes of the paper's; under no reading, combination or map tried"


def test_aql_81_needs_the_inference_row_of_the_text():
    files = aql_81()
    files["inference_predictive"] = predictive().iloc[:2]
    with pytest.raises(ledger.MissingFactError, match="the text"):
        run("aql-convergence-81", files, READINGS)


def test_aql_81_quotes_the_median_it_names():
    e = run("aql-convergence-81", aql_81(), READINGS)
    assert ("median 334 over every seed (a seed that never converges later than any), 304 over the 637 seeds that "
            "converge" in e.numbers)


# --- the accelerated algorithm's final path of 33 actions ------------------------------------------------

AQL_33 = ["aql-final-length-33", "optimal-path-33"]


def aql_33(r10=33.0, cells=(33.0, 33.0, 35.0, NAN), maps=((R4, 33.0), (DEFAULT, NAN), (R4, 35.0)), reach=0):
    readings = {DEFAULT: (NAN, True), R4: (35.0, False), R10: (r10, False),
                R14: (33.0, True)}  # the default's runs: no world of its own
    return {**aql_cells("final_median", readings, cells, list(maps)),
            "fig4_learning_curve_verdict": {"seeds": 1000, "aql_reach": reach, "qnof_final_median": 35.0,
                                            "reward_aql_qnof_seeds": 218.0},
            "fig6_optimal_path_verdict": {"shortest": 33, "seed": 7, "aql_qnof_actions": 37}}


@pytest.mark.parametrize("claim_id", AQL_33)
def test_aql_33_exact_length(claim_id):
    e = run(claim_id, aql_33(), READINGS)
    assert e.numbers == ("accelerated final greedy length on the reconstruction: default readings, no seed reaches a "
                         "goal (0 of 1,000); #4 median 35, 218 of 1,000 seeds at 33; the map's shortest fail-free "
                         "path: 33; Fig. 6's seed 7: 37 actions (#4), none under the default; factorial combinations "
                         "with median 33: 2 of 4; generated maps: #4 QN also updated on a fail move 1 of 2; "
                         "default readings 0 of 1")
    assert e.verdict == DEPENDS
    assert e.note == ("our median equal to the paper's; holds for the reconstruction (#10 greedy run over QN, a "
                      "combination of #3-#10) and some generated maps (#4 QN also updated on a fail move); not for "
                      "the reconstruction (default readings, #4 QN also updated on a fail move) and some generated "
                      "maps (default readings)")


@pytest.mark.parametrize("claim_id", AQL_33)
def test_aql_33_differs_when_no_median_is_33(claim_id):
    e = run(claim_id, aql_33(r10=34.0, cells=(34.0, 32.0), maps=((R4, 35.0),)), READINGS)
    assert e.verdict == DIFFERS
    assert "factorial combinations with median 33: 0 of 2; generated maps: #4 QN also updated on a fail move 0 of 1" \
        in e.numbers


def test_aql_33_claims_share_one_judgement():
    entries, same = same_judgement(AQL_33, aql_33())
    assert same


def test_aql_33_does_not_say_no_seed_when_some_reach():
    e = run("aql-final-length-33", aql_33(reach=12), READINGS)
    assert "default readings, 12 of 1,000 seeds reach a goal; #4 median" in e.numbers
    assert "no seed reaches a goal" not in e.numbers
    assert "default readings, no seed reaches a goal (0 of 1,000); #4" in run("aql-final-length-33", aql_33(), READINGS).numbers


# --- Fig. 2's pattern fail, goal, fail, fail, goal --------------------------------------------------

def traces(default=0, qnof=50, checked=8):
    return {"fig2_traces_verdict": {"context_seeds": 200, "context_default_with_pattern": default,
                                    "context_qnof_with_pattern": qnof, "context_default_with_goal": 3,
                                    "fail_episodes_checked": checked, "l_values": 6,
                                    "paper_pattern": "fail, goal, fail, fail, goal"}}


def test_pattern_found_under_one_reading():
    e = run("fig2-trace-pattern", traces())
    assert e.verdict == DEPENDS
    assert e.numbers == ("seeds with five consecutive training episodes fail, goal, fail, fail, goal: 0 of 200 under "
                         "the default readings (3 of 200 reach a goal in training at all), 50 of 200 with QN updated "
                         "on fail moves")
    assert e.note == "holds for #4's alternative; not for the default readings"


@pytest.mark.parametrize("default, qnof, verdict", [(1, 50, AGREES), (0, 0, DIFFERS), (2, 0, DEPENDS)])
def test_pattern_one_seed_is_enough(default, qnof, verdict):
    assert run("fig2-trace-pattern", traces(default, qnof)).verdict == verdict


# --- the nondeterministic future work: not testable, the study's answers quoted -----------------------

class MeaningSources(FakeSources):
    """FakeSources whose fact files may carry a fact's meaning (``meanings``: file -> fact -> meaning)."""

    def __init__(self, files, meanings):
        super().__init__(files)
        self.meanings = meanings

    def facts(self, name):
        table = super().facts(name)
        table.meanings.update(self.meanings.get(name, {}))
        return table


def test_future_quotes_each_answer_by_its_reading():
    values = {"maps": 5, "noisy_worlds": 8, "default_readings_answer": "it does not survive",
              "default_readings_share": 0.1, "4_qn_answer": "it survives in fewer than half of the worlds"}
    meanings = {"default_readings_answer": "default readings: the answer",
                "4_qn_answer": "#4 QN also updated on a fail move: the answer"}
    e = ledger.entry("future-nondeterministic", MeaningSources({"stochastic_verdict": values},
                                                               {"stochastic_verdict": meanings}))
    assert e.verdict == UNTESTABLE and not e.by_construction
    assert e.numbers == ("our nondeterministic study (5 maps, 8 slipping worlds each), does the acceleration survive "
                         "slips: default readings: it does not survive; #4 QN also updated on a fail move: it survives "
                         "in fewer than half of the worlds")
    assert e.note.startswith("a statement of what the paper left undone")


# --- the captions of Fig. 2 and Fig. 4: drawn to the caption -----------------------------------------

def test_caption2_quotes_the_checks_and_each_reading():
    e = run("fig2-caption", traces(default=3, qnof=50))
    assert e.verdict == AGREES and e.by_construction
    assert e.numbers == ("our Fig. 2 draws windows of real training episodes; 8 fail episodes of them checked against "
                         "eqs. (4)-(5) (l = 6); the paper's pattern fail, goal, fail, fail, goal occurs in 50 of 200 "
                         "seeds under #4, 3 of 200 under the default readings")
    assert e.note == ("by construction: our Fig. 2 was drawn to the caption; the paper's figure is lost; the pattern "
                      "is fig2-trace-pattern")


def test_caption2_without_a_checked_fail_episode_differs():
    e = run("fig2-caption", traces(checked=0))
    assert e.verdict == DIFFERS and e.by_construction


def test_caption4_quotes_the_rows_by_name():
    """Always agrees (the figure was drawn to the caption): no threshold to cross."""
    files = faster_files()
    e = run("fig4-caption", {"fig4_learning_curve_headline": files["fig4_learning_curve_headline"],
                             "fig4_learning_curve_verdict": {"seeds": 1000}})
    assert e.verdict == AGREES and e.by_construction
    # the headline's first row is #4's (637 converge): found by name, not by position
    assert e.numbers == ("our Fig. 4: the greedy length after each episode over 1,000 seeds, Q-learning (1000 / 1000 "
                         "converge) against the accelerated algorithm (0 / 1000 under the default readings)")
    assert e.note == "by construction: our Fig. 4 was drawn to the caption; the comparison it shows is aql-faster-iv-b"
