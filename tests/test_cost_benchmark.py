"""The cost benchmark (benchmarks/cost.py) and the figures made from its table (aql.analysis.step_cost).

The replay is only a measurement of the training step if it is that step: on its own
algorithm's trajectories it must draw the very actions the run took and end with the run's
tables, bit for bit. The figures are worked out by hand on a tiny table.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import aql
from aql import Config
from aql.analysis import step_cost
from aql.analysis.step_cost import (BLAME_FULL, BOOKKEEPING, BOOKKEEPING_GREEDY, COLUMNS, REPEATED_BLAME,
                                    NO_BLAME, PLAIN, PLAIN_GREEDY)
from aql.learners.protocol import GRID_ACTIONS
from aql.learners.record import generators
from aql.world.transitions import build_world

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import cost  # noqa: E402

SEEDS = (0, 1)


@pytest.fixture(scope="module")
def world():
    return build_world(aql.load_map())


def replay(world, algorithm, seed, config=Config(), blames=1):
    actions, steps = cost.record_trajectory(algorithm, seed, config, world)
    st = config.settings(accelerated=True)
    rng, tie_rng, move_rng = generators(seed)
    if algorithm == "ql":
        return actions, steps, cost.replay_plain(world, st, actions, steps, rng, 1, tie_rng,
                                                 move_rng, GRID_ACTIONS)
    return actions, steps, cost.replay_bookkeeping(world, st, actions, steps, rng, blames, 1,
                                                   tie_rng, move_rng, GRID_ACTIONS)


@pytest.mark.parametrize("seed", SEEDS)
def test_the_plain_replay_is_q_learnings_step(world, seed):
    record = aql.run("ql", seed)
    actions, steps, (agree, greedy_actions, q_normal) = replay(world, "ql", seed)
    assert np.array_equal(steps, record.train_steps) and len(actions) == steps.sum()
    assert agree == steps.sum()  # every drawn action is the run's
    assert np.array_equal(q_normal.view(np.int64), record.q_normal.view(np.int64))
    assert greedy_actions >= record.greedy_steps[record.greedy_end == 0].sum() > 0


@pytest.mark.parametrize("seed", SEEDS)
def test_the_bookkeeping_replay_is_the_accelerated_step(world, seed):
    record = aql.run("aql", seed)
    _, steps, (agree, failures, pairs, _, q_normal, p_fail, q_fail) = replay(world, "aql", seed)
    assert agree == steps.sum()
    assert failures == record.train_fails.sum() > 0 and failures < pairs <= 7 * failures
    for ours, theirs in ((q_normal, record.q_normal), (p_fail, record.p_fail), (q_fail, record.q_fail)):
        assert np.array_equal(ours.view(np.int64), theirs.view(np.int64))


def test_a_blame_repeated_leaves_the_same_tables_and_no_blame_leaves_qf_at_zero(world):
    _, steps, once = replay(world, "aql", 0)
    _, _, twice = replay(world, "aql", 0, blames=step_cost.BLAME_REPEATS)
    _, _, never = replay(world, "aql", 0, blames=0)
    assert once[:4] == twice[:4]
    for a, b in zip(once[4:], twice[4:]):
        assert np.array_equal(a.view(np.int64), b.view(np.int64))
    assert not never[5].any() and not never[6].any() and never[1:3] == once[1:3]
    assert never[0] < steps.sum()  # without QF the drawn actions leave the trajectory


def test_a_replay_needs_the_default_world():
    with pytest.raises(ValueError, match="deterministic world"):
        cost.check_replayable(Config(slip=0.1), build_world(aql.load_map(), 0.1))
    with pytest.raises(ValueError, match="re-blame"):
        cost.check_replayable(Config(reblame="noisy_or"), build_world(aql.load_map()))


def test_the_rows_of_one_set_of_trajectories(world):
    replays = cost.Replays("aql", aql.load_map(), Config(), [0])
    rows = cost.measure_replays("fig3_reconstruction", 400, replays, 3, 1)
    table = pd.DataFrame(rows, columns=list(COLUMNS))
    assert table["contender"].tolist() == [PLAIN, BOOKKEEPING, NO_BLAME, REPEATED_BLAME, BOOKKEEPING_GREEDY]
    assert (table["training_steps"] == aql.run("aql", 0).train_steps.sum()).all()
    assert (table["cpu_seconds"] > 0).all()
    assert len(step_costs := step_cost.step_costs(table)) == 1 and step_costs["ratio"].iloc[0] > 0
    blame = pd.DataFrame([cost.measure_blame(3, 1, 100)], columns=list(COLUMNS))
    assert blame["blamed_pairs"].iloc[0] == 700  # a full trace at c = 3: 2c + 1 pairs


# --- the figures, by hand --------------------------------------------------------------------------

def tiny_table() -> pd.DataFrame:
    """One set of trajectories (2 seeds, 1,000 steps, 10 failures, 60 pairs blamed) and two
    blame rows. Seconds chosen so that every figure is a round number."""
    def row(contender, cpu, **counts):
        base = {"map": "m", "states": 400, "trajectories": "aql", "c": 3, "seeds": 2,
                "contender": contender, "repeats": 3, "training_steps": 1000, "calls": 0,
                "blames_per_failure": 1, "greedy_per_episode": 0,
                "failures": 10, "blamed_pairs": 60, "greedy_actions": 0, "agreeing_steps": 1000,
                "cpu_seconds": cpu, "cpu_seconds_min": cpu, "wall_seconds": cpu}
        return base | counts

    return pd.DataFrame([
        row(PLAIN, 50e-6, failures=0, blamed_pairs=0, blames_per_failure=0),
        row(BOOKKEEPING, 80e-6),
        row(NO_BLAME, 52e-6, blames_per_failure=0),
        # 20e-6 s more for 10 more blames at each of 10 failures: 200 ns a blame
        row(REPEATED_BLAME, 100e-6, blames_per_failure=11),
        # 100e-6 s more for 10 greedy runs after each episode: 10e-6 s of one set of greedy runs
        row(BOOKKEEPING_GREEDY, 180e-6, greedy_actions=400, greedy_per_episode=10),
        row(BLAME_FULL, 3e-3, map="", trajectories="", seeds=0, training_steps=0, calls=10_000,
            failures=10_000, blamed_pairs=70_000),
        row(BLAME_FULL, 1e-3, map="", trajectories="", c=1, seeds=0, training_steps=0, calls=10_000,
            failures=10_000, blamed_pairs=30_000),
    ], columns=list(COLUMNS))


def test_step_costs_by_hand():
    r = step_cost.step_costs(tiny_table()).iloc[0]
    assert (r["map"], r["trajectories"], r["c"], r["seeds"]) == ("m", "aql", 3, 2)
    assert r["steps_per_run"] == 500
    assert r["plain_ns"] == pytest.approx(50.0)  # 50e-6 s / 1000 steps
    assert r["bookkeeping_ns"] == pytest.approx(80.0)
    assert r["ratio"] == pytest.approx(1.6)
    assert r["failures_per_step"] == pytest.approx(0.01)
    assert r["blame_ns"] == pytest.approx(200.0)  # (100e-6 - 80e-6) s / (10 failures x 10)
    assert r["pairs_per_blame"] == pytest.approx(6.0)
    assert r["outside_failures_ns"] == pytest.approx(78.0)  # 80 - 0.01 * 200
    assert r["ratio_outside_failures"] == pytest.approx(1.56)
    assert r["fixed_ns"] == pytest.approx(52.0) and r["ratio_fixed"] == pytest.approx(1.04)


def test_greedy_and_blame_costs_by_hand():
    g = step_cost.greedy_costs(tiny_table()).iloc[0]
    assert g["training_ms_per_run"] == pytest.approx(0.04)  # 80e-6 s / 2 seeds
    assert g["greedy_ms_per_run"] == pytest.approx(0.005)  # (180 - 80) e-6 s / 10 / 2 seeds
    assert g["greedy_actions_per_run"] == 200
    assert g["ns_per_greedy_action"] == pytest.approx(25.0)  # 10e-6 s / 400 actions
    b = step_cost.blame_costs(tiny_table())
    assert b["c"].tolist() == [1, 3] and b["pairs"].tolist() == [3.0, 7.0]
    assert b["blame_ns"].tolist() == pytest.approx([100.0, 300.0])
    assert b["ns_per_pair"].tolist() == pytest.approx([100 / 3, 300 / 7])


def test_a_missing_contender_is_named():
    table = tiny_table()
    with pytest.raises(KeyError, match="0 rows of contender 'bookkeeping, each blame 11 times' for map m"):
        step_cost.step_costs(table[table["contender"] != REPEATED_BLAME])
