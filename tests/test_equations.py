"""Equations (1)-(6) of the paper (METHOD.md), each against values computed here from the formula."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aql.learners.equations import (
    boltzmann,
    failure_probability,
    q_fail,
    q_learning_target,
    q_learning_update,
    temperature,
    trace_length,
)

HYP = settings(max_examples=200, deadline=None)


# --- eq. (4) -------------------------------------------------------------------

def expected_trace_length(m: int, c: int) -> int:
    """Eq. (4) as METHOD.md writes it."""
    if m > 2 * c:
        return 2 * c
    if m > c + 1:
        return c + 1
    return min(c - 1, m - 1)


@pytest.mark.parametrize("m", range(1, 11))
def test_eq4_trace_length_c3(m):
    assert trace_length(m, 3) == expected_trace_length(m, 3)


def test_eq4_trace_length_c3_by_hand():
    # worked by hand from the piecewise formula: m<=4 -> min(2, m-1); 5,6 -> c+1 = 4; >6 -> 2c = 6
    assert [trace_length(m, 3) for m in range(1, 11)] == [0, 1, 2, 2, 4, 4, 6, 6, 6, 6]


@pytest.mark.parametrize("m, expected", [(1, 0), (2, 0), (3, 2), (4, 2), (100, 2)])
def test_eq4_trace_length_c1(m, expected):
    # c = 1: min(c-1, m-1) = 0 for m <= 2 (m > c+1 = 2 and m > 2c = 2 coincide), else 2c = 2
    assert trace_length(m, 1) == expected
    assert expected == expected_trace_length(m, 1)


@pytest.mark.parametrize("c", range(1, 7))
def test_eq4_trace_fits_the_episode_and_the_ring(c):
    for m in range(1, 40):
        l = trace_length(m, c)
        assert l == expected_trace_length(m, c)
        assert 0 <= l <= m - 1  # pair m - l exists (1-based)
        assert l <= 2 * c  # l + 1 pairs fit the ring of 2c + 1


# --- eq. (5) -------------------------------------------------------------------

# every l eq. (4) gives with c = 3, with an m that gives it
L_OF_C3 = sorted({(expected_trace_length(m, 3), m) for m in (1, 2, 3, 5, 7, 12)})


@pytest.mark.parametrize("l, m", L_OF_C3)
@pytest.mark.parametrize("p_min, p_max", [(0.1, 0.9), (0.05, 0.5), (0.2, 0.99)])
def test_eq5_profile(l, m, p_min, p_max):
    assert trace_length(m, 3) == l
    if l == 0:
        assert failure_probability(m, m, 0, p_min, p_max) == p_max
        return
    values = np.array([failure_probability(i, m, l, p_min, p_max) for i in range(m - l, m + 1)])
    expected = np.array([p_min * (p_max / p_min) ** ((i - (m - l)) / l)
                         for i in range(m - l, m + 1)])
    np.testing.assert_allclose(values, expected, rtol=1e-12, atol=0)
    assert values[0] == p_min  # exp(0) = 1: exactly pmin at i = m - l
    assert values[-1] == pytest.approx(p_max, rel=1e-12)
    assert np.all(np.diff(values) > 0)  # strictly increasing
    ratios = values[1:] / values[:-1]
    np.testing.assert_allclose(ratios, (p_max / p_min) ** (1.0 / l), rtol=1e-12)  # geometric


def test_eq5_l0_gives_p_max():
    assert failure_probability(1, 1, 0, 0.1, 0.9) == 0.9
    assert failure_probability(5, 5, 0, 0.3, 0.7) == 0.7


def test_eq5_never_exceeds_p_max():
    """METHOD.md (2): pF lies in [0, pmax]. The ramp's last value (i = m) must not exceed pmax.

    Known failure: pmin * exp(ln(pmax/pmin)) rounds to 0.9000000000000002 > 0.9 for the
    paper's values (l = 1..6), so the pair entering the fail state gets pF above pmax.
    """
    over = [(l, failure_probability(10, 10, l, 0.1, 0.9)) for l in range(1, 7)
            if failure_probability(10, 10, l, 0.1, 0.9) > 0.9]
    assert over == [], f"eq. (5) at i = m exceeds p_max = 0.9: {over}"


# --- eq. (2) -------------------------------------------------------------------

@HYP
@given(p=st.floats(0.0, 0.999), tau=st.floats(0.01, 200.0))
def test_eq2_q_fail(p, tau):
    q = q_fail(p, tau)
    assert q <= 0.0
    assert math.exp(q / tau) == pytest.approx(1.0 - p, rel=1e-12, abs=1e-15)


@pytest.mark.parametrize("tau", [0.01, 1.0, 199.0])
def test_eq2_q_fail_zero(tau):
    q = q_fail(0.0, tau)
    assert q == 0.0 and not math.copysign(1.0, q) < 0  # exactly +0.0


def test_eq2_q_fail_by_hand():
    assert q_fail(0.9, 1.0) == pytest.approx(math.log(0.1), rel=1e-14)
    assert q_fail(0.5, 200.0) == pytest.approx(-200.0 * math.log(2.0), rel=1e-14)


# --- eq. (6) -------------------------------------------------------------------

@pytest.mark.parametrize("k, expected", [
    (0, 200), (1, 199), (2, 198), (100, 100), (198, 2), (199, 1), (200, 1), (201, 1), (500, 1),
])
def test_eq6_temperature(k, expected):
    assert temperature(k, 200.0, 1.0) == expected


def test_eq6_floor_other_than_one():
    assert temperature(10, 20.0, 5.0) == 10.0
    assert temperature(15, 20.0, 5.0) == 5.0
    assert temperature(19, 20.0, 5.0) == 5.0


# --- eq. (1) -------------------------------------------------------------------

def test_eq1_target_by_hand():
    assert q_learning_target(0.0, 80.0, 0.9) == pytest.approx(72.0)
    assert q_learning_target(100.0, 0.0, 0.9) == 100.0  # terminal next state: bootstrap 0
    assert q_learning_target(-100.0, 0.0, 0.9) == -100.0
    assert q_learning_target(1.0, 10.0, 0.5) == 6.0


def test_eq1_update_by_hand():
    assert q_learning_update(10.0, 50.0, 0.9) == pytest.approx(46.0)  # 10 + 0.9 (50 - 10)
    assert q_learning_update(0.0, 100.0, 0.9) == pytest.approx(90.0)
    assert q_learning_update(90.0, 100.0, 0.9) == pytest.approx(99.0)
    assert q_learning_update(5.0, 5.0, 0.3) == 5.0
    assert q_learning_update(3.0, 7.0, 1.0) == 7.0
    # one step of a chain: Q(s,a) = 0, r = 0, max Q(s') = 100 -> target 90 -> Q = 81
    assert q_learning_update(0.0, q_learning_target(0.0, 100.0, 0.9), 0.9) == pytest.approx(81.0)


# --- eq. (3) -------------------------------------------------------------------

def probs(q, mask, tau):
    q = np.asarray(q, dtype=np.float64)
    valid = np.asarray(mask, dtype=np.bool_)[None, :]
    out = np.full(4, -7.0)
    result = boltzmann(q, valid, 0, float(tau), out)
    assert result is out  # fills and returns out
    return out


def naive(q, mask, tau):
    q = np.asarray(q, dtype=np.float64)
    e = np.where(mask, np.exp(q / tau), 0.0)
    return e / e.sum()


q_values = st.lists(st.floats(-100.0, 100.0), min_size=4, max_size=4)
masks = st.lists(st.booleans(), min_size=4, max_size=4).filter(any)
taus = st.floats(0.01, 200.0)


def test_eq3_by_hand():
    tau = 2.0
    q = [0.0, tau * math.log(3.0), 0.0, 0.0]
    np.testing.assert_allclose(probs(q, [True] * 4, tau), [1 / 6, 3 / 6, 1 / 6, 1 / 6], rtol=1e-12)
    np.testing.assert_allclose(probs(q, [True, True, True, False], tau), [0.2, 0.6, 0.2, 0.0],
                               rtol=1e-12)
    assert probs([5.0, 1.0, 2.0, 3.0], [False, False, True, False], 1.0).tolist() == [0, 0, 1, 0]


def test_eq3_uses_the_row_s():
    valid = np.array([[True, True, True, True], [False, True, False, True]])
    out = np.empty(4)
    boltzmann(np.zeros(4), valid, 1, 1.0, out)
    assert out.tolist() == [0.0, 0.5, 0.0, 0.5]


@HYP
@given(q=q_values, mask=masks, tau=st.floats(1.0, 200.0))
def test_eq3_matches_the_formula(q, mask, tau):
    np.testing.assert_allclose(probs(q, mask, tau), naive(q, np.array(mask), tau),
                               rtol=1e-9, atol=1e-300)


@HYP
@given(q=q_values, mask=masks, tau=taus)
def test_eq3_is_a_distribution_zero_on_invalid(q, mask, tau):
    p = probs(q, mask, tau)
    assert np.all(np.isfinite(p))
    assert np.all(p >= 0.0)
    assert p.sum() == pytest.approx(1.0, abs=1e-12)
    assert np.all(p[~np.array(mask)] == 0.0)


@HYP
@given(q=q_values, mask=masks, tau=taus, shift=st.floats(-1000.0, 1000.0))
def test_eq3_shift_invariant(q, mask, tau, shift):
    base = probs(q, mask, tau)
    shifted = probs(np.array(q) + shift, mask, tau)
    assert np.allclose(shifted, base, rtol=1e-6, atol=1e-9)


@HYP
@given(
    q=st.lists(st.floats(-50.0, 50.0), min_size=4, max_size=4),
    p_fail=st.floats(0.0, 0.99),
    tau=st.floats(0.5, 200.0),
    j=st.integers(0, 3),
    k=st.integers(0, 3),
)
def test_eq3_fail_probability_scales_the_odds(q, p_fail, tau, j, k):
    """QT = QN + QF: giving action j the pF multiplies its odds against any k by (1 - pF)."""
    if j == k:
        k = (j + 1) % 4
    mask = [True] * 4
    without = probs(q, mask, tau)
    q_total = np.array(q)
    q_total[j] += q_fail(p_fail, tau)
    with_fail = probs(q_total, mask, tau)
    assert with_fail[j] / with_fail[k] == pytest.approx(
        (1.0 - p_fail) * without[j] / without[k], rel=1e-9)
    # other actions keep their odds among themselves
    others = [a for a in range(4) if a != j]
    np.testing.assert_allclose(with_fail[others] / with_fail[others].sum(),
                               without[others] / without[others].sum(), rtol=1e-9)


@pytest.mark.parametrize("tau", [1.0, 0.1, 0.01, 0.001])
@HYP
@given(q=st.lists(st.floats(90.0, 110.0), min_size=4, max_size=4), mask=masks)
def test_eq3_no_overflow_near_100(tau, q, mask):
    p = probs(q, mask, tau)
    assert np.all(np.isfinite(p)) and not np.any(np.isnan(p))
    assert p.sum() == pytest.approx(1.0, abs=1e-12)
    q_valid = np.where(mask, q, -np.inf)
    assert p[int(np.argmax(q_valid))] >= 0.25  # the best valid action is the most likely


@HYP
@given(q=q_values, mask=masks, tau=taus)
def test_eq3_all_valid_actions_at_p_max(q, mask, tau):
    """Every valid action carrying pF = pmax = 0.9: the same distribution as with no pF."""
    q_total = np.array(q) + np.where(mask, q_fail(0.9, tau), 0.0)
    p = probs(q_total, mask, tau)
    assert np.all(np.isfinite(p))
    assert p.sum() == pytest.approx(1.0, abs=1e-12)
    assert np.allclose(p, probs(q, mask, tau), rtol=1e-6, atol=1e-9)


def test_eq3_interpreted_equals_compiled():
    rng = np.random.default_rng(3)
    valid = np.array([[True, True, False, True]])
    for _ in range(50):
        q = rng.uniform(-100, 100, 4)
        tau = float(rng.uniform(0.01, 200))
        a, b = np.empty(4), np.empty(4)
        boltzmann(q, valid, 0, tau, a)
        boltzmann.py_func(q, valid, 0, tau, b)
        assert np.array_equal(a, b)
