"""Fig. 4's tables, worked out by hand on tiny runs: the per-seed table under both convergence rules,
the per-episode quartiles, the "median [IQR]" cells, and the fail-value mechanism's numbers."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from aql.analysis.convergence import greedy_quantiles, seed_table
from aql.analysis.mechanism import fail_value_mechanism
from aql.config import Config
from aql.report.formatting import listing, median_iqr, never_or_integer, plural

NAN = float("nan")
CAP = 10
# seed 0 converges (rule 'stable') at episode 2, first reaches a goal at 2, last fails at 1;
# seed 1 at 3, first at 1, last fails at 3. Rows shuffled: the table must sort by episode.
EPISODES = pd.DataFrame({
    "algorithm": ["aql"] * 6,
    "seed": [1, 0, 0, 1, 0, 1],
    "episode": [3, 2, 1, 1, 3, 2],
    "greedy_steps": [6, 5, 10, 4, 5, 10],
    "greedy_end": ["goal", "goal", "cap", "goal", "goal", "cap"],
    "greedy_sum_q_normal": [6.5, 1.0, NAN, 4.0, 2.0, NAN],
    "greedy_sum_q_total": [6.0, 0.5, NAN, 3.0, 1.5, NAN],
    "outcome": ["fail", "goal", "fail", "goal", "goal", "fail"],
})


def test_the_seed_table_under_both_rules():
    table = seed_table(EPISODES, "aql_x", CAP)
    assert list(table.columns[:5]) == ["reading", "algorithm", "seed", "convergence_episode",
                                       "convergence_episode_first_goal"]
    assert table["reading"].tolist() == ["aql_x", "aql_x"]
    assert table["seed"].tolist() == [0, 1]
    assert table["convergence_episode"].tolist() == [2.0, 3.0]
    assert table["convergence_episode_first_goal"].tolist() == [2.0, 1.0]
    assert table["final_greedy_steps"].tolist() == [5, 6]
    assert table["final_sum_q_normal"].tolist() == [2.0, 6.5]
    assert table["last_fail_episode"].tolist() == [1.0, 3.0]


def test_a_seed_that_never_fails_has_no_last_fail_episode():
    never = EPISODES.assign(outcome="goal")
    assert seed_table(never, "r", CAP)["last_fail_episode"].isna().all()


def test_the_greedy_quartiles_per_episode():
    table = greedy_quantiles(EPISODES, "aql", CAP)
    assert table["episode"].tolist() == [1, 2, 3]
    assert table["variant"].tolist() == ["aql"] * 3
    # episode 1: lengths 10 and 4; 2: 5 and 10; 3: 5 and 6 (linear interpolation between two)
    assert table[["q1", "median", "q3"]].to_numpy().tolist() == [[5.5, 7.0, 8.5], [6.25, 7.5, 8.75],
                                                                  [5.25, 5.5, 5.75]]
    assert table["reach_fraction"].tolist() == [0.5, 0.5, 1.0]


@pytest.mark.parametrize("row,quantity,text", [
    ({"convergence_median": 81.0, "convergence_q1": 60.4, "convergence_q3": 120.6}, "convergence", "81 [60–121]"),
    ({"convergence_median": NAN, "convergence_q1": 12.0, "convergence_q3": NAN}, "convergence", "never [12–never]"),
    ({"final_median": 33.0, "final_q1": 32.4, "final_q3": 35.6}, "final", "33 [32–36]"),
    ({"final_median": NAN, "final_q1": NAN, "final_q3": NAN}, "final", "—"),
])
def test_median_iqr(row, quantity, text):
    assert median_iqr(row, quantity) == text


@pytest.mark.parametrize("value,text", [(81.0, "81"), (80.5, "80"), (NAN, "never"), (None, "never"),
                                        (np.float64(287), "287")])
def test_never_or_integer(value, text):
    assert never_or_integer(value) == text


def test_the_fail_value_mechanism_at_the_papers_parameters():
    m = fail_value_mechanism(Config())
    assert m["blamed_weight"] == pytest.approx(1 - Config().p_max)  # exp(tau ln(1 - p) / tau)
    assert m["q_fail_floor"] == pytest.approx(Config().tau_min * math.log(1 - Config().p_max))
    assert m["ql_fail_value"] == pytest.approx(-100 * Config().alpha)  # one update from 0
    assert m["ql_fail_weight"] == pytest.approx(math.exp(-90.0))
    # 100 * 0.9**20 * 0.19 = 2.310 > 2.303 = -QF; 100 * 0.9**21 * 0.19 = 2.079 < 2.303
    assert m["k_detour"] == 21


def test_the_mechanism_follows_the_config():
    m = fail_value_mechanism(Config(p_max=0.5, tau_min=2.0, gamma=0.5))
    assert m["blamed_weight"] == pytest.approx(0.5)
    assert m["q_fail_floor"] == pytest.approx(2.0 * math.log(0.5))
    # 100 * 0.5**k * 0.75 < 1.386 from k = 6 (1.17), not 5 (2.34)
    assert m["k_detour"] == 6


@pytest.mark.parametrize("n,word,given,text", [(1, "map", None, "1 map"), (0, "map", None, "0 maps"),
                                               (3, "cell", None, "3 cells"), (2, "this", "these", "2 these")])
def test_plural(n, word, given, text):
    assert plural(n, word, given) == text


@pytest.mark.parametrize("items,text", [([], "none"), (["a"], "a"), (["a", "b"], "a and b"),
                                        (("a", "b", "c"), "a, b and c"), ([394, 191], "394 and 191")])
def test_listing(items, text):
    assert listing(items) == text
