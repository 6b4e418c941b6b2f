"""What eqs. (1)-(3) make of a fail move at the temperature floor: the numbers behind Fig. 4's reading."""

from __future__ import annotations

import math

from ..config import Config
from ..learners.equations import q_fail, q_learning_target, q_learning_update
from ..world.grid import REWARD_FAIL, REWARD_GOAL


def fail_value_mechanism(config: Config) -> dict:
    """At ``tau_min``, with the config's ``p_max``, ``alpha``, ``gamma`` and ``q_init``:

    - ``blamed_weight``: the weight eq. (3) gives a move blamed with p_max (its QF of eq. (2)),
      relative to an unblamed move of equal QN: ``exp(QF / tau)``, the same at any tau;
    - ``ql_fail_value``: Q-learning's QN of a fail move after one update of eq. (1);
    - ``ql_fail_weight``: its weight relative to a move of QN = 0, ``exp(QN / tau_min)``;
    - ``q_fail_floor``: QF of a move blamed with p_max at tau_min;
    - ``k_detour``: the least distance to the goal k at which that QF outweighs a 2-action
      detour in the greedy run over QT: ``goal_reward * gamma**k * (1 - gamma**2) < -QF``.
    """
    tau_min, gamma = config.tau_min, config.gamma
    floor = q_fail(config.p_max, tau_min)
    ql_fail_value = q_learning_update(config.q_init, q_learning_target(REWARD_FAIL, 0.0, gamma), config.alpha)
    return {
        "blamed_weight": math.exp(floor / tau_min),
        "ql_fail_value": ql_fail_value,
        "ql_fail_weight": math.exp(ql_fail_value / tau_min),
        "q_fail_floor": floor,
        "k_detour": next(k for k in range(1000) if REWARD_GOAL * gamma**k * (1 - gamma**2) < -floor),
    }
