"""The paper's equations (1)-(6), one small pure function each.

Each is compiled with numba and also runs as plain Python
(``NUMBA_DISABLE_JIT=1``). Indices are 0-based except where the paper's
1-based trace index ``i`` of eq. (5) is kept, to read as the paper does.
"""

import math

import numpy as np
from numba import njit

from .. import jit  # noqa: F401  (first: numba's cache folder, keyed by the compiled source)


@njit(cache=True, inline="always", error_model="numpy")
def q_learning_target(reward, q_next_max, gamma):
    """The target of eq. (1): ``r + gamma * max_a' Q(s', a')`` (pass 0 for a terminal s')."""
    return reward + gamma * q_next_max


@njit(cache=True, inline="always", error_model="numpy")
def q_learning_update(q_sa, target, alpha):
    """Eq. (1): ``Q(s,a) + alpha * (target - Q(s,a))``."""
    return q_sa + alpha * (target - q_sa)


@njit(cache=True, inline="always", error_model="numpy")
def q_fail(p_fail, tau):
    """Eq. (2): the fail value ``QF = tau * ln(1 - pF)``, so that ``exp(QF / tau) = 1 - pF``.

    Exactly 0 when ``pF = 0``; always <= 0.
    """
    if p_fail == 0.0:
        return 0.0
    return tau * math.log1p(-p_fail)


@njit(cache=True, inline="always", error_model="numpy")
def boltzmann(q_total, valid, s, tau, out):
    """Eq. (3): ``p(s,a) = exp(QT(s,a)/tau) / sum_a' exp(QT(s,a')/tau)`` over the valid actions.

    ``q_total`` holds ``QT(s, .) = QN + QF`` of state ``s``; ``valid[s, a]``
    marks the actions that exist there. Writes the probabilities into ``out``
    (0 for invalid actions) and returns it. The largest valid
    ``QT`` is subtracted before ``exp``, which changes nothing in (3) and
    keeps every term in (0, 1]: no overflow at small ``tau``, and a valid
    distribution even when every action carries ``pF = pmax``.
    """
    q_max = -np.inf
    for a in range(q_total.shape[0]):
        if valid[s, a] and q_total[a] > q_max:
            q_max = q_total[a]
    total = 0.0
    for a in range(q_total.shape[0]):
        if valid[s, a]:
            gap = q_total[a] - q_max
            out[a] = 1.0 if gap == 0.0 else math.exp(gap / tau)
            total += out[a]
        else:
            out[a] = 0.0
    scale = 1.0 / total
    for a in range(q_total.shape[0]):
        out[a] *= scale
    return out


@njit(cache=True, inline="always", error_model="numpy")
def trace_length(m, c):
    """Eq. (4): how far back to blame, from the trace length ``m`` and the constant ``c``.

    ``2c`` if ``m > 2c``; else ``c + 1`` if ``m > c + 1``; else ``min(c - 1, m - 1)``.
    """
    if m > 2 * c:
        return 2 * c
    if m > c + 1:
        return c + 1
    return min(c - 1, m - 1)


@njit(cache=True, inline="always", error_model="numpy")
def failure_probability(i, m, l, p_min, p_max):
    """Eq. (5): ``pF_i = pmin * exp(ln(pmax / pmin) * (i - (m - l)) / l)`` for i = m-l .. m.

    ``i`` is the 1-based position in the episode's trace, ``m`` the position of
    the action that entered the fail state. A geometric ramp from ``pmin`` at
    ``i = m - l`` to ``pmax`` at ``i = m``; with ``l = 0`` only ``i = m``, at ``pmax``.
    """
    if l == 0 or i == m:
        return p_max  # exactly: the formula's rounding would put it a hair above pmax
    return p_min * math.exp(math.log(p_max / p_min) * (i - (m - l)) / l)


@njit(cache=True, inline="always", error_model="numpy")
def temperature(k, tau_max, tau_min):
    """Eq. (6): ``tau = tau_max - k`` at episode ``k``, never below ``tau_min``."""
    return max(tau_max - k, tau_min)
