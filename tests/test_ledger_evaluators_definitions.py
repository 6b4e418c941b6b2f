"""The ledger's evaluators of the paper's definitions and setup, on inputs fixed by hand.

Each evaluator gets tiny tables and fact files through the fake :class:`aql.analysis.ledger.Sources`
of ``test_ledger_evaluators``; its verdict, its by-construction mark and the strings its numbers and
note quote are checked against values worked out by hand. Where a condition or a threshold decides
the verdict, a second input on its other side shows the verdict move. Claims that share an
evaluator are run under every id and must give one judgement."""

from __future__ import annotations

import pandas as pd
import pytest

from aql.analysis import ledger
from aql.analysis.ledger import AGREES, DEPENDS, DIFFERS, UNTESTABLE

# tests/ is no package: pytest (rootdir import mode "prepend", pyproject.toml) puts it on sys.path
from test_ledger_evaluators import FakeSources, run

NEVER = float("nan")

# --- the readings of the reconstruction: data/readings.csv and the sweep's named readings ---------

DEFAULT = "default readings"
R3 = "#3 a fail state does not end the episode"
R4 = "#4 QN also updated on a fail move"
R9 = "#9 1,000 training steps count as a failure"
R10 = "#10 greedy run over QN"
R4_10 = "#4 and #10: QN updated on fail moves, greedy over QN"
# data/sweeps/readings_reconstruction.yaml, cut down; the last reading shares an option with #9 but
# is not it: a reading is found by exactly its options.
READINGS = {DEFAULT: {}, R3: {"fail_ends_episode": False}, R4: {"q_normal_on_fail": True},
            R9: {"max_steps": 1000, "max_steps_is_failure": True}, R10: {"greedy_values": "normal"},
            R4_10: {"q_normal_on_fail": True, "greedy_values": "normal"},
            "#5 QF frozen, and a 2,000-step limit": {"q_fail_tau": "frozen", "max_steps": 2000}}


def readings(*rows):
    """data/readings.csv from (reading, algorithm, runs, converged, median, q1, q3) rows."""
    return pd.DataFrame([{"reading": r, "algorithm": a, "runs": n, "converged": k, "convergence_median": med,
                          "convergence_q1": q1, "convergence_q3": q3, "share_converged": k / n}
                         for r, a, n, k, med, q1, q3 in rows])


# data/readings_factorial_levels.csv: the accelerated runs' share converging at each level of a factor
LEVELS = pd.DataFrame([
    {"factor": "fail_ends_episode", "level": "False", "share_converged": 0.83},
    {"factor": "fail_ends_episode", "level": "True", "share_converged": 0.15},
    {"factor": "greedy_values", "level": "normal", "share_converged": 0.57},
    {"factor": "greedy_values", "level": "total", "share_converged": 0.41},
])


def split(claim_id, *rows, levels=True):
    files = {"readings": readings(*rows)}
    if levels:
        files["readings_factorial_levels"] = LEVELS
    return run(claim_id, files, READINGS)


# --- _qn_conventional: the accelerated runs under #4, #10 and both ------------------------------------

def test_qn_conventional_depends_when_learning_from_fail_moves_changes_the_result():
    e = split("qn-conventional-abstract",
              (DEFAULT, "aql", 200, 0, NEVER, NEVER, NEVER), (R4, "aql", 200, 126, 346.0, 298.0, NEVER),
              (R10, "aql", 200, 0, NEVER, NEVER, NEVER), (R4_10, "aql", 200, 200, 296.0, 285.0, 312.0),
              (DEFAULT, "ql", 200, 200, 345.0, 334.0, 357.0), levels=False)
    assert e.verdict == DEPENDS and not e.by_construction
    assert e.numbers == (
        "accelerated, on the reconstruction: default readings: 0 of 200 runs converge, median never; "
        "#4 QN also updated on a fail move: 126 of 200 runs converge, median 346 [IQR 298–never]; "
        "#10 greedy run over QN: 0 of 200 runs converge, median never; "
        "#4 and #10: QN updated on fail moves, greedy over QN: 200 of 200 runs converge, median 296 [IQR 285–312].")
    assert e.note.startswith("QN is conventional Q-learning only if it also learns from the move into a fail state")
    # the note names the readings that change the result, the verdict's own test (#10 alone changes nothing)
    assert e.note.endswith(f"(#4); the result changes materially under {R4} and {R4_10}")


@pytest.mark.parametrize("r4_median, r10_converged, verdict", [
    (330.0, 200, AGREES),   # medians 30 apart: within the convergence tolerance (30)
    (331.0, 200, DEPENDS),  # 31 apart: beyond it
    (330.0, 151, AGREES),   # shares 1 and 0.755 converge: 0.245 apart, under the material 0.25
    (330.0, 150, DEPENDS),  # 1 and 0.75: 0.25 apart, material
])
def test_qn_conventional_thresholds(r4_median, r10_converged, verdict):
    e = split("qn-conventional-abstract",
              (DEFAULT, "aql", 200, 200, 300.0, 290.0, 310.0), (R4, "aql", 200, 200, r4_median, 320.0, 340.0),
              (R10, "aql", 200, r10_converged, 300.0, 290.0, 320.0), (R4_10, "aql", 200, 200, 300.0, 290.0, 310.0),
              levels=False)
    assert e.verdict == verdict
    assert f"{R4}: 200 of 200 runs converge, median {r4_median:.0f} [IQR 320–340]" in e.numbers
    assert f"{R10}: {r10_converged} of 200 runs converge" in e.numbers
    # the note names what the verdict rests on: the readings whose result differs materially from the default's
    changed = {(331.0, 200): R4, (330.0, 150): R10}.get((r4_median, r10_converged))
    assert e.note.endswith(f"(#4); the result changes materially under {changed}" if changed
                           else "(#4); the result is the same under each")


# --- _episode_end: a fail state ends the episode or not (#3), two claims ------------------------------

EPISODE_IDS = ["episode-until-goal", "episode-ends-at-goal-reset"]
QL_DEFAULT = (DEFAULT, "ql", 200, 200, 345.0, 334.0, 357.0)
AQL_DEFAULT = (DEFAULT, "aql", 200, 0, NEVER, NEVER, NEVER)


@pytest.mark.parametrize("claim_id", EPISODE_IDS)
def test_episode_end_depends_when_both_algorithms_change(claim_id):
    rows = (QL_DEFAULT, (R3, "ql", 200, 200, 32.0, 25.0, 37.0), AQL_DEFAULT, (R3, "aql", 200, 200, 198.0, 198.0, 199.0))
    e = split(claim_id, *rows)
    assert e.verdict == DEPENDS and not e.by_construction
    assert e.numbers == (
        f"Q-learning: default readings: 200 of 200 runs converge, median 345 [IQR 334–357]; {R3}: 200 of 200 runs "
        f"converge, median 32 [IQR 25–37]; accelerated: default readings: 0 of 200 runs converge, median never; "
        f"{R3}: 200 of 200 runs converge, median 198 [IQR 198–199]. Over the factorial of #3-#10 on the "
        "reconstruction, the accelerated algorithm's runs converge in 83% with fail_ends_episode = False; "
        "15% with fail_ends_episode = True.")
    assert e.note == ("the text's words are the alternative of this question; the two readings give different "
                      "results for Q-learning and accelerated")
    assert {tuple(split(i, *rows)) for i in EPISODE_IDS} == {tuple(e)}


@pytest.mark.parametrize("claim_id", EPISODE_IDS)
def test_episode_end_names_only_the_algorithm_that_changes(claim_id):
    rows = (QL_DEFAULT, (R3, "ql", 200, 200, 345.0, 334.0, 357.0), AQL_DEFAULT, (R3, "aql", 200, 200, 198.0, 198.0, 199.0))
    e = split(claim_id, *rows)
    assert e.verdict == DEPENDS and e.note.endswith("give different results for accelerated")
    assert {tuple(split(i, *rows)) for i in EPISODE_IDS} == {tuple(e)}


@pytest.mark.parametrize("claim_id", EPISODE_IDS)
def test_episode_end_agrees_when_neither_changes(claim_id):
    rows = (QL_DEFAULT, (R3, "ql", 200, 200, 345.0, 334.0, 357.0), AQL_DEFAULT, (R3, "aql", 200, 0, NEVER, NEVER, NEVER))
    e = split(claim_id, *rows)
    assert e.verdict == AGREES
    assert e.note == "the text's words are the alternative of this question; the result is the same under both readings"
    assert {tuple(split(i, *rows)) for i in EPISODE_IDS} == {tuple(e)}


# --- _threshold: 1,000 training steps count as a failure (#9) -----------------------------------------

def test_threshold_depends_when_q_learning_stops_converging():
    e = split("failure-step-threshold", QL_DEFAULT, (R9, "ql", 200, 74, NEVER, NEVER, NEVER),
              AQL_DEFAULT, (R9, "aql", 200, 0, NEVER, NEVER, NEVER), levels=False)  # reads no factorial
    assert e.verdict == DEPENDS and not e.by_construction
    assert e.numbers == (
        f"Q-learning: default readings: 200 of 200 runs converge, median 345 [IQR 334–357]; {R9}: 74 of 200 runs "
        f"converge, median never; accelerated: default readings: 0 of 200 runs converge, median never; {R9}: 0 of "
        "200 runs converge, median never.")
    assert e.note == ("the text's words are the alternative of this question; the two readings give different "
                      "results for Q-learning")


@pytest.mark.parametrize("median, verdict", [(350.0, AGREES), (376.0, DEPENDS)])  # 5 and 31 episodes from 345
def test_threshold_moves_with_the_median(median, verdict):
    e = split("failure-step-threshold", QL_DEFAULT, (R9, "ql", 200, 196, median, 340.0, 362.0),
              AQL_DEFAULT, (R9, "aql", 200, 0, NEVER, NEVER, NEVER), levels=False)
    assert e.verdict == verdict
    assert f"{R9}: 196 of 200 runs converge, median {median:.0f} [IQR 340–362]" in e.numbers


# --- _greedy_run: the greedy run over QT (default) or QN (#10), the accelerated runs only ---------------

def test_greedy_run_agrees_when_the_accelerated_runs_do_not_change():
    # Q-learning's runs under #10 differ wildly: they are not this claim's
    e = split("greedy-run-after-each-episode", QL_DEFAULT, (R10, "ql", 200, 0, NEVER, NEVER, NEVER),
              AQL_DEFAULT, (R10, "aql", 200, 0, NEVER, NEVER, NEVER))
    assert e.verdict == AGREES and not e.by_construction
    assert e.numbers == (
        f"accelerated: default readings: 0 of 200 runs converge, median never; {R10}: 0 of 200 runs converge, "
        "median never. Over the factorial of #3-#10 on the reconstruction, the accelerated algorithm's runs "
        "converge in 57% with greedy_values = normal; 41% with greedy_values = total.")
    assert e.note == "the text's words are the default reading of this question; the result is the same under both readings"


def test_greedy_run_depends_when_the_accelerated_runs_change():
    e = split("greedy-run-after-each-episode", AQL_DEFAULT, (R10, "aql", 200, 120, 308.0, 290.0, NEVER))
    assert e.verdict == DEPENDS
    assert f"{R10}: 120 of 200 runs converge, median 308 [IQR 290–never]" in e.numbers
    assert e.note.endswith("the two readings give different results for accelerated")


# --- Table II in the code: data/table1_2_algorithms.csv -------------------------------------------------

def table_lines(where_of_qf="aql/learners/protocol.py:237"):
    """Three lines of Table II (one of them Table II's alone), one line of Table I alone, a blank one."""
    return pd.DataFrame({
        "table_I": ["Initialize all Q(s, a) values", None, "Choose a using Boltzmann", "Observe r, s'", None],
        "table_II": ["Initialize all QN(s, a) values", "Initialize all QF(s, a) values", "Choose a using (3)", None, ""],
        "aql_where": ["aql/learners/protocol.py:236", where_of_qf, "aql/learners/protocol.py:250", None, None],
    })


ALGORITHMS = {"table_II_only": "Initialize all QF(s, a) values", "ql_max_p_fail": 0.0,
              "eq2_ratio_gap": 1.1102230246251565e-16, "c": 3, "p_min": 0.1, "p_max": 0.9,
              "ql_q_after_fail": -90.0, "ql_weight_tau_max": 0.6376281516217733,  # exp(-90 / 200)
              "ql_weight_tau_min": 8.194012623990515e-40, "tau_max": 200.0, "tau_min": 1.0}  # exp(-90)


# --- _separate: pF and QF are tables of their own ------------------------------------------------------

def test_separate_fail_value_agrees_when_every_line_is_found():
    e = run("aql-separate-fail-value", {"table1_2_algorithms": table_lines(), "table1_2_algorithms_verdict": ALGORITHMS})
    assert e.verdict == AGREES and e.by_construction
    assert e.numbers == ("3 of 3 lines of Table II found in the code, among them “Initialize all QF(s, a) values”; "
                         "a Q-learning run gives no pair a pF (largest 0)")
    assert e.note == "by construction: the code was written from Table II; pF and QF are tables of their own beside QN"


@pytest.mark.parametrize("where, ql_p, shown", [(None, 0.0, "2 of 3 lines"), ("", 0.0, "2 of 3 lines"),
                                                ("aql/learners/protocol.py:237", 0.25, "(largest 0.25)")])
def test_separate_fail_value_differs(where, ql_p, shown):
    e = run("aql-separate-fail-value", {"table1_2_algorithms": table_lines(where),
                                        "table1_2_algorithms_verdict": {**ALGORITHMS, "ql_max_p_fail": ql_p}})
    assert e.verdict == DIFFERS and shown in e.numbers


# --- _uses_both: eq. (3) weighs QN and QF --------------------------------------------------------------

def test_uses_both_agrees_on_an_exact_eq2():
    e = run("action-uses-success-and-fail", {"table1_2_algorithms": table_lines(), "table1_2_algorithms_verdict": ALGORITHMS})
    assert e.verdict == AGREES and e.by_construction
    assert e.numbers == ("3 of 3 lines of Table II in the code; eq. (3) weighs QT = QN + QF, exp(QF/tau) = 1 - pF "
                         "to 1.1e-16")
    assert e.note.startswith("by construction: the code was written from eqs. (2)-(3); under #4's default")


def test_uses_both_differs_at_the_exact_gap_or_a_missing_line():
    gap = {**ALGORITHMS, "eq2_ratio_gap": 1e-9}  # exact_gap is 1e-9, and the test is strictly below it
    e = run("action-uses-success-and-fail", {"table1_2_algorithms": table_lines(), "table1_2_algorithms_verdict": gap})
    assert e.verdict == DIFFERS and e.numbers.endswith("to 1e-09")
    e = run("action-uses-success-and-fail", {"table1_2_algorithms": table_lines(None),
                                             "table1_2_algorithms_verdict": ALGORITHMS})
    assert e.verdict == DIFFERS and e.numbers.startswith("2 of 3 lines")


# --- _negative_reward: Q-learning's fail move weighs less ---------------------------------------------

def test_negative_reward_lowers_the_weight():
    e = run("negative-reward-lowers-choice", {"table1_2_algorithms_verdict": ALGORITHMS})
    assert e.verdict == AGREES and e.by_construction
    assert e.numbers == ("Q-learning's QN of a fail move after one -100: -90; its Boltzmann weight relative to a move "
                         "valued 0: 0.64 at tau 200, 8.2e-40 at tau 1")
    assert e.note == "by construction: the Boltzmann rule was coded as printed"


@pytest.mark.parametrize("change", [{"ql_weight_tau_max": 1.0}, {"ql_weight_tau_min": 1.5}])
def test_negative_reward_differs_when_a_weight_is_not_lower(change):
    e = run("negative-reward-lowers-choice", {"table1_2_algorithms_verdict": {**ALGORITHMS, **change}})
    assert e.verdict == DIFFERS


# --- _model_free: eq. (1)'s arguments -----------------------------------------------------------------

def test_model_free_quotes_the_arguments():
    arguments = "reward, q_next_max, gamma, q_sa, target, alpha"
    e = run("ql-model-free", {"claims_measured": {"eq1|arguments": arguments}})
    assert e.verdict == AGREES and e.by_construction
    assert e.numbers == f"eq. (1) reads {arguments}"
    assert e.note.endswith("; it reads the reward and the next state's values, never the transition table")


@pytest.mark.parametrize("model", ["world", "next_state", "transition", "cum_prob", "kind"])
def test_model_free_differs_when_eq1_reads_the_model(model):
    e = run("ql-model-free", {"claims_measured": {"eq1|arguments": f"reward, {model}, gamma, q_sa"}})
    assert e.verdict == DIFFERS and e.numbers == f"eq. (1) reads reward, {model}, gamma, q_sa"


# --- eq. (5) tabulated: data/table1_2_algorithms_eq5.csv -------------------------------------------------

def eq5(*rows):
    """(l, offset, p_fail) rows; the move into the fail state is offset 0 (i = m)."""
    return pd.DataFrame([{"l": l, "m": l + 1, "i": l + 1 + o, "offset": o, "p_fail": p} for l, o, p in rows])


# pmin = 0.1, pmax = 0.9, eq. (5): pF(i) = pmin (pmax / pmin)^((i - m + l) / l); for l = 2 it is 0.1, 0.3, 0.9
EQ5 = [(0, 0, 0.9), (1, -1, 0.1), (1, 0, 0.9), (2, -2, 0.1), (2, -1, 0.3), (2, 0, 0.9)]


def with_row(rows, index, p):
    changed = list(rows)
    l, o, _ = changed[index]
    changed[index] = (l, o, p)
    return changed


# --- _pmin_pmax: the range eq. (5) assigns, under both readings of #8 --------------------------------------

def pmin_pmax(rows=EQ5, smallest=0.14422495703074087):  # 0.1 * 9^(1/6): the alternative's smallest at l = 6
    return run("pmin-pmax-bounds", {"table1_2_algorithms_eq5": eq5(*rows), "table1_2_algorithms_verdict": ALGORITHMS,
                                    "claims_measured": {"blame_l|smallest_p": smallest}})


def test_pmin_pmax_holds_for_the_default_only():
    e = pmin_pmax()
    assert e.verdict == DEPENDS and not e.by_construction
    assert e.numbers == ("pF of eq. (5) over l + 1 pairs (#8's default) runs from 0.1 to 0.9 (pmin = 0.1, pmax = 0.9); "
                         "over l pairs (#8's alternative) the smallest pF at l = 2c is 0.144, so pmin is never assigned")
    assert e.note == "holds for #8's default; not for #8's alternative"


def test_pmin_pmax_moves_with_either_reading():
    e = pmin_pmax(smallest=0.1)
    assert e.verdict == AGREES and e.note == ""
    e = pmin_pmax(rows=with_row(with_row(EQ5, 1, 0.2), 3, 0.2))  # no pair gets pmin under the default either
    assert e.verdict == DIFFERS and "runs from 0.2 to 0.9" in e.numbers


def test_pmin_pmax_does_not_say_never_assigned_when_the_alternative_assigns_it():
    e = pmin_pmax(smallest=0.1)
    assert e.verdict == AGREES
    assert e.numbers.endswith("the smallest pF at l = 2c is 0.1, which is pmin")


# --- the blame in real runs: data/table1_2_algorithms_check.csv --------------------------------------------

def check(steps_match=(True, True, False), gaps=(0.0, 0.0, 1.0)):
    """Two fail episodes and a goal episode (whose mismatch is no blame and must not count)."""
    return pd.DataFrame({"episode": [1, 2, 3], "outcome": ["fail", "fail", "goal"],
                         "steps_match": list(steps_match), "max_p_gap": list(gaps)})


# --- _blame_range: m - l .. m (#8's default) or m - l + 1 .. m ---------------------------------------------

TRACES = {"l_values": 6, "ramps": "0.10 0.14 0.21 0.30 0.43 0.62 0.90"}


def test_blame_range_holds_for_the_default_reading_only():
    e = run("blame-from-m-minus-l-to-m", {"table1_2_algorithms_check": check(), "fig2_traces_verdict": TRACES})
    assert e.verdict == DEPENDS and not e.by_construction
    assert e.numbers == ("in 2 fail episodes of real runs (Tables I-II notebook) every pair m - l .. m was blamed as "
                         "eqs. (4)-(5) say and no other: True; Fig. 2's traces: l = 6, ramps "
                         "0.10 0.14 0.21 0.30 0.43 0.62 0.90")
    assert e.note.startswith("holds for #8's default (m - l .. m); not for #8's alternative (m - l + 1 .. m); "
                             "the text's '2c of memory' (memory-2c) fits the alternative")


@pytest.mark.parametrize("steps_match, gaps", [((True, False, False), (0.0, 0.0, 1.0)),
                                               ((True, True, False), (0.0, 1e-9, 1.0))])  # at exact_gap: no identity
def test_blame_range_differs_when_a_fail_episode_is_blamed_otherwise(steps_match, gaps):
    e = run("blame-from-m-minus-l-to-m", {"table1_2_algorithms_check": check(steps_match, gaps),
                                          "fig2_traces_verdict": TRACES})
    assert e.verdict == DIFFERS and "no other: False" in e.numbers


def test_blame_range_note_has_no_leading_separator_when_it_differs():
    e = run("blame-from-m-minus-l-to-m", {"table1_2_algorithms_check": check((False, True, True)),
                                          "fig2_traces_verdict": TRACES})
    assert e.verdict == DIFFERS
    assert e.note == ("the text's '2c of memory' (memory-2c) fits the alternative, this sentence the default: they "
                      "cannot both hold")


def test_a_blame_check_of_no_fail_episode_is_no_pass():
    """A check table whose runs never failed checks no blame: "every pair was blamed" would hold
    vacuously, so it does not count as holding."""
    goals_only = pd.DataFrame({"episode": [1, 2], "outcome": ["goal", "goal"], "steps_match": [True, True],
                               "max_p_gap": [0.0, 0.0]})
    e = run("blame-from-m-minus-l-to-m", {"table1_2_algorithms_check": goals_only, "fig2_traces_verdict": TRACES})
    assert e.verdict == DIFFERS
    assert e.numbers.startswith("in 0 fail episodes of real runs") and "and no other: False" in e.numbers


# --- _pmax_last: pmax on the move into the fail state ---------------------------------------------------

def pmax_last(rows=EQ5, checked=check()):
    return run("pmax-on-move-into-fail", {"table1_2_algorithms_eq5": eq5(*rows),
                                          "table1_2_algorithms_verdict": ALGORITHMS,
                                          "table1_2_algorithms_check": checked})


def test_pmax_on_the_move_into_fail():
    e = pmax_last()
    assert e.verdict == AGREES and e.by_construction
    assert e.numbers == ("pF of the move into the fail state (i = m) for every l: 0.9 (pmax = 0.9); checked in 2 fail "
                         "episodes of real runs: True")
    assert e.note == "by construction: eq. (5) was coded as printed"


def test_pmax_last_differs_on_another_last_value_or_a_failed_check():
    e = pmax_last(rows=with_row(EQ5, 5, 0.8))  # l = 2: the move into the fail state given 0.8
    assert e.verdict == DIFFERS and "for every l: 0.8, 0.9 (pmax = 0.9)" in e.numbers
    e = pmax_last(rows=with_row(EQ5, 4, 0.9))  # an earlier pair at pmax is not this claim's business
    assert e.verdict == AGREES
    e = pmax_last(checked=check((True, False, True)))
    assert e.verdict == DIFFERS and e.numbers.endswith("checked in 2 fail episodes of real runs: False")


# --- _qf_negative: 0 < pF < 1 on every blamed pair -------------------------------------------------------

def qf_negative(rows=EQ5):
    return run("qf-always-negative", {"table1_2_algorithms_eq5": eq5(*rows), "table1_2_algorithms_verdict": ALGORITHMS})


def test_qf_negative_on_every_blamed_pair():
    e = qf_negative()
    assert e.verdict == AGREES and e.by_construction
    assert e.numbers.startswith("pF assigned by eq. (5): 0.1 to 0.9, so QF = tau ln(1 - pF) < 0 on every blamed pair")
    assert e.note == ("by construction: eqs. (2) and (5) were coded as printed; negative wherever pF > 0, as the "
                      "sentence's premise says; zero elsewhere")


@pytest.mark.parametrize("index, p, shown", [(5, 1.0, "0.1 to 1,"), (1, 0.0, "0 to 0.9,")])
def test_qf_negative_differs_at_pf_one_or_zero(index, p, shown):
    e = qf_negative(with_row(EQ5, index, p))
    assert e.verdict == DIFFERS and f"eq. (5): {shown} so QF" in e.numbers


# --- _past_future: the blamed pairs and the later fail moves foreseen -----------------------------------

def past_future(foreseen=40, checked=check()):
    measured = {"fig3_reconstruction|aql|foreseen_share": 0.8, "fig3_reconstruction|aql_qnof|foreseen_share": 0.45,
                "fig3_reconstruction|aql|fails_foreseen": foreseen}
    return run("fail-value-past-and-future", {"table1_2_algorithms_check": checked, "claims_measured": measured})


def test_past_future_agrees():
    e = past_future()
    assert e.verdict == AGREES and not e.by_construction
    assert e.numbers == ("the past: in 2 fail episodes the blamed pairs were exactly the last l + 1 moves: True; the "
                         "future: 80% of the accelerated agent's later fail moves on the reconstruction (default "
                         "readings) had been blamed before they were taken, 45% under #4's alternative")


def test_past_future_differs_without_a_foreseen_fail_or_with_a_wrong_blame():
    assert past_future(foreseen=0).verdict == DIFFERS
    e = past_future(checked=check((True, True, True), (0.0, 0.5, 0.0)))
    assert e.verdict == DIFFERS and "moves: False; the future" in e.numbers


# --- the map: data/fig3_map_verdict.csv -------------------------------------------------------------------

MAP = {"size_this_map": "20 x 20", "size_holds": True, "start_states_this_map": 1, "start_states_holds": True,
       "goal_states_this_map": "4: [395, 396, 397, 398]", "goal_states_holds": True, "fail_states_this_map": 50,
       "fail_states_holds": True, "enterable_goals": 1,
       "state_394_this_map": "'.', reachable: True, next to a goal: True", "state_394_holds": True}


# --- _goals: four goals, reward 100 ---------------------------------------------------------------------

def test_the_paper_gives_a_goal_reward_of_100():
    # the claim's quote in aql/analysis/claims.py: "... it receives 100 as a reward."
    assert ledger.quoted_numbers("four-goals-reward-100") == [100.0]


def test_four_goals_reward_100():
    e = run("four-goals-reward-100", {"claims_measured": {"world|goal_reward": "100"}, "fig3_map_verdict": MAP})
    assert e.verdict == AGREES and e.by_construction
    assert e.numbers == ("goal states: 4: [395, 396, 397, 398]; reward of a move into one: 100; goals an episode can "
                         "enter: 1")
    assert e.note.endswith("; only one of the four goals can be entered on the reconstruction (the Fig. 3 notebook)")


@pytest.mark.parametrize("reward, goals_hold", [("10", True), ("10, 100", True), ("100", False)])
def test_four_goals_differs(reward, goals_hold):
    e = run("four-goals-reward-100", {"claims_measured": {"world|goal_reward": reward},
                                      "fig3_map_verdict": {**MAP, "goal_states_holds": goals_hold}})
    assert e.verdict == DIFFERS and f"reward of a move into one: {reward};" in e.numbers


# --- _sfg: S, F and G cells --------------------------------------------------------------------------------

def test_map_s_f_g():
    e = run("map-s-f-g", {"fig3_map_verdict": MAP})
    assert e.verdict == AGREES and e.by_construction
    assert e.numbers == "start states 1, goal states 4: [395, 396, 397, 398], fail states 50"
    assert e.note == ("by construction: the reconstruction was drawn with S, F and G cells (#1); our reconstruction "
                      "of the lost Fig. 3 (#1)")


@pytest.mark.parametrize("fact", ["start_states_holds", "goal_states_holds", "fail_states_holds"])
def test_map_s_f_g_differs_without_one_kind_of_cell(fact):
    assert run("map-s-f-g", {"fig3_map_verdict": {**MAP, fact: False}}).verdict == DIFFERS


# --- _setup_baseline: 20 x 20, Q-learning blames nothing -----------------------------------------------------

def test_setup_baseline():
    e = run("setup-20x20-boltzmann-baseline", {"fig3_map_verdict": MAP, "table1_2_algorithms_verdict": ALGORITHMS})
    assert e.verdict == AGREES and e.by_construction
    assert e.numbers == ("map 20 x 20; Q-learning is the same loop with no pair blamed (largest pF 0), so it chooses "
                         "by Boltzmann over QN with eq. (6)'s tau (#18)")


@pytest.mark.parametrize("map_change, ql_p", [({"size_holds": False, "size_this_map": "20 x 21"}, 0.0), ({}, 0.3)])
def test_setup_baseline_differs(map_change, ql_p):
    e = run("setup-20x20-boltzmann-baseline", {"fig3_map_verdict": {**MAP, **map_change},
                                               "table1_2_algorithms_verdict": {**ALGORITHMS, "ql_max_p_fail": ql_p}})
    assert e.verdict == DIFFERS
    assert e.numbers.startswith(f"map {MAP['size_this_map'] if not map_change else '20 x 21'};")


# --- _labels: the lost figure's labels -------------------------------------------------------------------------

@pytest.mark.parametrize("holds", [True, False])
def test_index_labels_are_untestable_whatever_the_map(holds):
    e = run("map-index-labels", {"fig3_map_verdict": {**MAP, "state_394_holds": holds}})
    assert e.verdict == UNTESTABLE and not e.by_construction
    assert e.numbers == ("with our numbering (#2: 1 at the bottom-left, row by row upward), state 394 on the "
                         "reconstruction: '.', reachable: True, next to a goal: True")
    assert e.note.startswith("the figure with its labels is lost")


def test_index_labels_need_the_state_394_fact():
    without = {k: v for k, v in MAP.items() if k != "state_394_holds"}
    with pytest.raises(ledger.MissingFactError):
        run("map-index-labels", {"fig3_map_verdict": without})


# --- _pmax_fails: only the move into the fail state gets pmax, in a deterministic world -------------------------

def pmax_fails(rows=EQ5, outcomes=1):
    return run("pmax-almost-surely-fails", {"table1_2_algorithms_eq5": eq5(*rows),
                                            "table1_2_algorithms_verdict": ALGORITHMS,
                                            "claims_measured": {"world|max_outcomes": outcomes}})


def test_pmax_almost_surely_fails():
    e = pmax_fails()
    assert e.verdict == AGREES and e.by_construction
    assert e.numbers == ("only the move into the fail state (i = m) is given pmax = 0.9, every earlier pair less "
                         "(largest 0.3); in the deterministic world (1 outcome per action) that move enters the fail "
                         "state every time")


def test_pmax_fails_differs_on_an_earlier_pair_at_pmax_or_a_slipping_world():
    e = pmax_fails(rows=with_row(EQ5, 4, 0.9))
    assert e.verdict == DIFFERS and "(largest 0.9)" in e.numbers
    assert pmax_fails(rows=with_row(EQ5, 2, 0.8)).verdict == DIFFERS  # the move into the fail state below pmax
    assert pmax_fails(outcomes=2).verdict == DIFFERS


def test_pmax_fails_does_not_call_a_slipping_world_deterministic():
    e = pmax_fails(outcomes=2)
    assert e.verdict == DIFFERS
    assert "enters the fail state every time" not in e.numbers
    assert e.numbers.endswith("in this world (2 outcomes per action) that move need not enter the fail state")


# --- the files each evaluator reads (the ledger's source column) ----------------------------------------------

READS = [
    ("qn-conventional-abstract", {"readings"}),
    ("episode-until-goal", {"readings", "readings_factorial_levels"}),
    ("episode-ends-at-goal-reset", {"readings", "readings_factorial_levels"}),
    ("failure-step-threshold", {"readings"}),
    ("greedy-run-after-each-episode", {"readings", "readings_factorial_levels"}),
    ("aql-separate-fail-value", {"table1_2_algorithms", "table1_2_algorithms_verdict"}),
    ("action-uses-success-and-fail", {"table1_2_algorithms", "table1_2_algorithms_verdict"}),
    ("negative-reward-lowers-choice", {"table1_2_algorithms_verdict"}),
    ("ql-model-free", {"claims_measured"}),
    ("pmin-pmax-bounds", {"table1_2_algorithms_eq5", "table1_2_algorithms_verdict", "claims_measured"}),
    ("blame-from-m-minus-l-to-m", {"table1_2_algorithms_check", "fig2_traces_verdict"}),
    ("pmax-on-move-into-fail", {"table1_2_algorithms_eq5", "table1_2_algorithms_verdict", "table1_2_algorithms_check"}),
    ("qf-always-negative", {"table1_2_algorithms_eq5", "table1_2_algorithms_verdict"}),
    ("fail-value-past-and-future", {"table1_2_algorithms_check", "claims_measured"}),
    ("four-goals-reward-100", {"claims_measured", "fig3_map_verdict"}),
    ("map-s-f-g", {"fig3_map_verdict"}),
    ("setup-20x20-boltzmann-baseline", {"fig3_map_verdict", "table1_2_algorithms_verdict"}),
    ("map-index-labels", {"fig3_map_verdict"}),
    ("pmax-almost-surely-fails", {"table1_2_algorithms_eq5", "table1_2_algorithms_verdict", "claims_measured"}),
]


@pytest.mark.parametrize("claim_id, names", READS)
def test_reads_exactly_these_files(claim_id, names):
    """Every file is on offer, with every fact and row the evaluators above need; each takes only its own."""
    measured = {"eq1|arguments": "reward, q_sa", "blame_l|smallest_p": 0.144, "world|goal_reward": "100",
                "world|max_outcomes": 1, "fig3_reconstruction|aql|foreseen_share": 0.8,
                "fig3_reconstruction|aql_qnof|foreseen_share": 0.45, "fig3_reconstruction|aql|fails_foreseen": 40}
    rows = [(r, a, 200, 0, NEVER, NEVER, NEVER) for r in READINGS for a in ("ql", "aql")]
    files = {"readings": readings(*rows), "readings_factorial_levels": LEVELS, "table1_2_algorithms": table_lines(),
             "table1_2_algorithms_verdict": ALGORITHMS, "table1_2_algorithms_eq5": eq5(*EQ5),
             "table1_2_algorithms_check": check(), "fig2_traces_verdict": TRACES, "fig3_map_verdict": MAP,
             "claims_measured": measured}
    src = FakeSources(files, READINGS)
    used = src.track()
    ledger.entry(claim_id, src)
    assert set(used) == names


# --- the claims this repository cannot test: background, lineage, methods not implemented ---------------------

NOT_TESTABLE_WHY = {"sa-q-learning": "no implementation of SA-Q-learning here",
                    "two-mode-huge-memory": "no implementation of two-mode Q-learning [9] here",
                    "qf-temporary-other-schemes": "no eligibility-trace or function-approximation variant"}
NOT_TESTABLE_BACKGROUND = ["rl-td-watkins", "rl-applications", "ql-used-model-free-easy", "human-feedback-ql",
                           "aql-novel-intro", "two-mode-separates-episodes", "two-mode-lineage", "two-mode-psychology",
                           "epsilon-greedy-decay", "aql-novel-conclusion", "ql-many-iterations-real"]


@pytest.mark.parametrize("claim_id", NOT_TESTABLE_BACKGROUND + list(NOT_TESTABLE_WHY))
def test_untestable_claims_say_why_and_read_no_file(claim_id):
    sources = FakeSources({})  # any file read would raise MissingDataError
    e = ledger.entry(claim_id, sources)
    assert (e.verdict, e.numbers, e.by_construction) == (UNTESTABLE, "", False)
    why = NOT_TESTABLE_WHY.get(claim_id) or ledger.CLAIM_BY_ID[claim_id].measure
    assert why and e.note.startswith(why)


# --- claims that share an evaluator with one tested above: one judgement ------------------------------------

SIBLINGS = {"qn-updated-by-eq1": "table2-qn-else-branch", "aql-verified-grid-world": "aql-faster-iv-b",
            "aql-faster-intro": "aql-faster-iv-b", "aql-faster-optimal-path-fig5": "aql-faster-iv-b",
            "more-exploratory-intro": "more-exploratory-iv-b", "more-exploratory-fig5": "more-exploratory-iv-b",
            "aql-modifies-exploration-iii": "aql-modifies-exploration-v",
            "boltzmann-controls-qf": "aql-modifies-exploration-v", "aql-small-trace-v": "aql-small-memory-user-set",
            "additional-costs-qf-and-2c": "memory-2c", "aql-q-converges-fewer-episodes": "aql-q-convergence-improved",
            "ql-needs-much-experience": "rl-numerous-trials"}


@pytest.mark.parametrize("claim_id, sibling", sorted(SIBLINGS.items()))
def test_a_claim_sharing_an_evaluator_gets_its_siblings_judgement(claim_id, sibling):
    """On the committed data, the claim's numbers and verdict are its tested sibling's (same evaluator,
    same inputs); only an evaluator that reads the claim itself may word its note for it."""
    import inspect

    from aql.paths import DATA_DIR

    function = ledger.EVALUATORS[claim_id]
    assert function is ledger.EVALUATORS[sibling]
    mine, theirs = ledger.entry(claim_id, ledger.Sources(DATA_DIR)), ledger.entry(sibling, ledger.Sources(DATA_DIR))
    assert (mine.numbers, mine.verdict, mine.by_construction) == (theirs.numbers, theirs.verdict, theirs.by_construction)
    if len(inspect.signature(function).parameters) == 1:
        assert mine.note == theirs.note
