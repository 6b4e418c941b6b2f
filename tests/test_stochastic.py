"""The nondeterministic world (METHOD.md #19-#21): slip models, draws, greedy evaluation."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import aql
from aql import Config, build_world, run
from aql.learners.convergence import success_convergence_episode
from aql.world.grid import EAST, NORTH, SOUTH, WEST
from aql.world.transitions import INTO_FAIL, INTO_GOAL, step

TINY_PAIRS = ((1, 1),)


def outcome_table(world, s, a):
    """{next state: probability} of action a in s, from the cumulative table."""
    n = world.n_outcomes[s, a]
    cum = world.cum_prob[s, a, :n]
    probs = np.diff(np.concatenate([[0.0], cum]))
    table = {}
    for k in range(n):
        nxt = int(world.next_state[s, a, k])
        table[nxt] = table.get(nxt, 0.0) + probs[k]
    return table


def test_no_slip_is_the_deterministic_world(tiny_grid):
    plain = build_world(tiny_grid)
    zero = build_world(tiny_grid, 0.0, "perpendicular")
    for a, b in zip(plain, zero):
        assert np.array_equal(a, b) if isinstance(a, np.ndarray) else a == b
    assert not plain.stochastic


def test_uniform_slip_probabilities_by_hand(tiny_grid):
    world = build_world(tiny_grid, 0.3, "uniform")
    # state 5 (row 1, col 1) of the 3x4 map: E 6, W 4, S 1, N 9, all valid
    assert outcome_table(world, 5, EAST) == pytest.approx({6: 0.7, 4: 0.1, 1: 0.1, 9: 0.1})
    # corner 0: only E (1) and N (4) exist; a slip takes the other one
    assert outcome_table(world, 0, EAST) == pytest.approx({1: 0.7, 4: 0.3})
    assert world.stochastic


def test_perpendicular_slip_probabilities_by_hand(tiny_grid):
    world = build_world(tiny_grid, 0.2, "perpendicular")
    # interior: East slips to South or North
    assert outcome_table(world, 5, EAST) == pytest.approx({6: 0.8, 1: 0.1, 9: 0.1})
    # corner 0 moving East: South would leave the grid -> stays in 0; North goes to 4
    assert outcome_table(world, 0, EAST) == pytest.approx({1: 0.8, 0: 0.1, 4: 0.1})
    # a slip that leaves the agent in place is no transition into a goal or fail state
    k_stay = [k for k in range(world.n_outcomes[0, EAST]) if world.next_state[0, EAST, k] == 0]
    assert all(world.kind[0, EAST, k] == 0 and world.reward[0, EAST, k] == 0 for k in k_stay)


def test_kinds_follow_the_cell_entered_for_every_outcome(tiny_grid):
    world = build_world(tiny_grid, 0.25, "uniform")
    cells = tiny_grid.cells.ravel()
    for s in range(tiny_grid.n_states):
        for a in np.flatnonzero(world.valid[s]):
            for k in range(world.n_outcomes[s, a]):
                nxt = world.next_state[s, a, k]
                expected = INTO_GOAL if cells[nxt] == "G" and nxt != s else (
                    INTO_FAIL if cells[nxt] == "F" and nxt != s else 0)
                assert world.kind[s, a, k] == expected
            assert world.cum_prob[s, a, world.n_outcomes[s, a] - 1] == 1.0


@pytest.mark.parametrize("model", ["uniform", "perpendicular"])
def test_step_draws_outcomes_with_their_probabilities(tiny_grid, model):
    world = build_world(tiny_grid, 0.3, model)
    rng = np.random.default_rng(7)
    n = 40_000
    draws = [int(world.next_state[5, NORTH, step(world.n_outcomes, world.cum_prob, 5, NORTH, rng)])
             for _ in range(n)]
    expected = outcome_table(world, 5, NORTH)
    for state, p in expected.items():
        share = draws.count(state) / n
        assert abs(share - p) < 4 * np.sqrt(p * (1 - p) / n), (state, share, p)


def test_deterministic_step_draws_nothing(tiny_grid):
    world = build_world(tiny_grid)
    rng = np.random.default_rng(3)
    before = rng.bit_generator.state
    assert step(world.n_outcomes, world.cum_prob, 5, EAST, rng) == 0
    assert rng.bit_generator.state == before


def test_slip_zero_gives_exactly_the_paper_runs(tiny_grid):
    for algorithm in ("ql", "aql"):
        a = run(algorithm, 2, Config(episodes=30), tiny_grid, tracked_pairs=TINY_PAIRS)
        b = run(algorithm, 2, Config(episodes=30, slip=0.0, slip_model="perpendicular"),
                tiny_grid, tracked_pairs=TINY_PAIRS)
        for f in dataclasses.fields(a):
            x, y = getattr(a, f.name), getattr(b, f.name)
            if isinstance(x, np.ndarray):
                assert np.array_equal(x, y, equal_nan=x.dtype.kind == "f"), f.name


def test_slippery_runs_are_reproducible_and_differ_from_the_deterministic_ones(tiny_grid):
    config = Config(episodes=40, slip=0.2, greedy_rollouts=5)
    a = run("aql", 4, config, tiny_grid, tracked_pairs=TINY_PAIRS)
    b = run("aql", 4, config, tiny_grid, tracked_pairs=TINY_PAIRS)
    assert np.array_equal(a.train_steps, b.train_steps)
    assert np.array_equal(a.greedy_success, b.greedy_success, equal_nan=True)
    plain = run("aql", 4, Config(episodes=40), tiny_grid, tracked_pairs=TINY_PAIRS)
    assert not np.array_equal(a.train_steps, plain.train_steps)


def test_greedy_evaluation_records_shares_of_k_runs(tiny_grid):
    config = Config(episodes=60, slip=0.3, greedy_rollouts=8)
    record = run("ql", 1, config, tiny_grid, tracked_pairs=TINY_PAIRS)
    shares = record.greedy_success * 8
    assert np.allclose(shares, np.round(shares))  # multiples of 1/8
    assert 0 < record.greedy_success.mean() < 1  # some runs slip into a fail cell, some arrive
    reached = record.greedy_success > 0
    assert np.all(np.isnan(record.greedy_mean_steps[~reached]))
    assert np.all(record.greedy_mean_steps[reached] >= 5)  # the tiny map's shortest path is 5
    # the first run is the one recorded as the greedy length
    first_goal = record.greedy_end == 0
    assert np.all(record.greedy_success[first_goal] > 0)


def test_no_loop_shortcut_in_a_stochastic_world(tiny_grid):
    """A greedy policy that walks back and forth in a slippery world is no certain loop: the run
    goes on to the cap (or a terminal cell), never ends as 'loop'."""
    from aql.learners.protocol import GREEDY_ENDS, greedy_path

    world = build_world(tiny_grid, 0.1, "uniform")
    q = np.zeros((tiny_grid.n_states, 4))
    q[0, EAST], q[1, WEST] = 1.0, 1.0  # 0 <-> 1, forever but for slips
    states, end = greedy_path(world, q, np.zeros_like(q), Config(greedy_cap=200).settings(True), 5)
    assert end != "loop" and end in GREEDY_ENDS
    deterministic, end_plain = greedy_path(build_world(tiny_grid), q, np.zeros_like(q),
                                           Config(greedy_cap=200).settings(True), 5)
    assert end_plain == "loop" and len(deterministic) == 3


def test_success_convergence_rule_by_hand():
    assert success_convergence_episode(np.array([0, 0.5, 1.0, 0.95, 0.9]), 0.9) == 3.0
    assert np.isnan(success_convergence_episode(np.array([1.0, 1.0, 0.8]), 0.9))
    assert success_convergence_episode(np.array([1.0, 1.0]), 0.9) == 1.0


def test_bad_slip_is_named():
    with pytest.raises(aql.ConfigError, match=r"slip must be a probability in \[0, 1\), got 1.5"):
        Config(slip=1.5)
    with pytest.raises(aql.ConfigError, match="slip_model must be one of uniform, perpendicular"):
        Config(slip_model="diagonal")
    with pytest.raises(ValueError, match="slip must be a probability"):
        build_world(aql.load_map(), -0.1)
