"""Options that cannot change a run are moot (Config.canonical), and the readings of a failure
that does not end the episode (METHOD.md #23, #24)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import aql
from aql import Config, run
from aql.config import ACCELERATED_ONLY

TINY_PAIRS = ((1, 1),)
# A non-default value for every field that Q-learning cannot feel.
ALTERNATIVES = {"c": 2, "p_min": 0.2, "p_max": 0.8, "q_normal_on_fail": True, "q_fail_tau": "frozen",
                "reblame": "noisy_or", "p_fail_decay": 0.9, "blamed_pairs": "l",
                "greedy_values": "normal", "fail_resets_trace": False}


def arrays(record):
    return {f.name: getattr(record, f.name) for f in dataclasses.fields(record)
            if isinstance(getattr(record, f.name), np.ndarray)}


def same_records(a, b):
    x, y = arrays(a), arrays(b)
    return all(np.array_equal(x[n], y[n], equal_nan=x[n].dtype.kind == "f") for n in x)


def test_the_accelerated_only_fields_are_the_ones_listed_here():
    only = {f.name for f in dataclasses.fields(Config) if f.metadata["algorithms"] == ACCELERATED_ONLY}
    assert only == set(ALTERNATIVES)


@pytest.mark.parametrize("name", sorted(ALTERNATIVES))
def test_an_accelerated_only_option_cannot_change_q_learning(tiny_grid, name):
    base = Config(episodes=30, fail_ends_episode=name != "fail_resets_trace")
    changed = base.replace(**{name: ALTERNATIVES[name]})
    a = run("ql", 3, base, tiny_grid, tracked_pairs=TINY_PAIRS)
    b = run("ql", 3, changed, tiny_grid, tracked_pairs=TINY_PAIRS)
    assert same_records(a, b)
    assert changed.canonical("ql") == base.canonical("ql")
    # and it can change the accelerated algorithm (else the tag would be wrong the other way)
    assert changed.canonical("aql") != base.canonical("aql")


def test_moot_options_of_the_world():
    assert Config(slip_model="perpendicular").canonical("aql") == Config().canonical("aql")
    assert Config(fail_returns_to_start=True).canonical("ql") == Config().canonical("ql")
    assert (Config(fail_ends_episode=False, fail_returns_to_start=True).canonical("ql")
            != Config(fail_ends_episode=False).canonical("ql"))


def test_moot_options_give_the_same_records(tiny_grid):
    for changes in ({"slip_model": "perpendicular"}, {"fail_returns_to_start": True},
                    {"fail_resets_trace": False}):
        a = run("aql", 1, Config(episodes=25), tiny_grid, tracked_pairs=TINY_PAIRS)
        b = run("aql", 1, Config(episodes=25, **changes), tiny_grid, tracked_pairs=TINY_PAIRS)
        assert same_records(a, b), changes


def test_fail_returns_to_start_sends_the_agent_back_to_s(tiny_grid):
    """#24: with the episode going on after a failure, the step after a fail move starts at S."""
    config = Config(episodes=15, fail_ends_episode=False, fail_returns_to_start=True)
    record = run("ql", 0, config, tiny_grid, tracked_pairs=TINY_PAIRS, trace_window=(1, 15))
    trace = record.trace
    fail_cells = set(tiny_grid.states_of_kind("F") + 1)
    into_fail = trace["next_state"].isin([1])  # recorded where it went on from: S (state 1)
    world = aql.build_world(tiny_grid)
    entered = world.intended()[trace["state"] - 1, trace["action"] - 1] + 1
    fail_moves = np.isin(entered, list(fail_cells))
    assert fail_moves.sum() >= 5
    assert np.all(trace["next_state"].to_numpy()[fail_moves] == 1)
    following = np.flatnonzero(fail_moves)[:-1] + 1
    same_episode = trace["episode"].to_numpy()[following] == trace["episode"].to_numpy()[following - 1]
    assert np.all(trace["state"].to_numpy()[following][same_episode] == 1)
    assert into_fail.any()
    # the agent never stands in a fail cell
    assert not trace["state"].isin(fail_cells).any()


def test_fail_resets_trace_false_blames_across_the_previous_failure(tiny_grid):
    """#23: on the tiny map an agent standing in a fail cell can fail again two steps later
    (out and back in). With the trace restarted at the first failure, m = 2 there, so eq. (4)
    gives l = 1 and the first fail move keeps the pmax of its own blame; with m counted from the
    episode's start, l = 2c = 6 and that move is re-blamed with the ramp's pF_(m-2) = 0.1 * 9**(4/6)."""
    checked = 0
    for seed in range(40):
        runs = {}
        for reset in (True, False):
            config = Config(episodes=6, fail_ends_episode=False, fail_resets_trace=reset)
            runs[reset] = run("aql", seed, config, tiny_grid, tracked_pairs=TINY_PAIRS,
                              trace_window=(1, 6)).trace
        world = aql.build_world(tiny_grid)
        trace = runs[True]
        entered = world.intended()[trace["state"] - 1, trace["action"] - 1]
        fail_rows = np.flatnonzero(world.is_fail[entered])
        episode = trace["episode"].to_numpy()
        later = list(fail_rows[2:]) + [len(trace)]
        # a failure two steps after another, and no later failure of the episode re-blaming
        # the first one's row (a later blame reaches back 2c = 6 rows)
        earlier = [-1] + list(fail_rows[:-2])
        pairs = [(f, g) for e, f, g, h in zip(earlier, fail_rows[:-1], fail_rows[1:], later)
                 if g - f == 2 and episode[f] == episode[g] and trace["step"].iloc[f] > 6
                 and (e < 0 or episode[e] != episode[f])  # the episode's first failure
                 and (h >= len(trace) or episode[h] != episode[f] or h - 6 > f)]
        if not pairs:
            continue
        first, second = pairs[0]
        # the runs are the same up to the second failure's blame (episodes before this one
        # may differ: compare from this episode's first step)
        if not runs[True].iloc[:second + 1][["state", "action"]].equals(
                runs[False].iloc[:second + 1][["state", "action"]]):
            continue  # an earlier episode already differed
        assert runs[True]["p_fail"].iloc[first] == pytest.approx(0.9)
        assert runs[False]["p_fail"].iloc[first] == pytest.approx(0.1 * 9 ** (4 / 6))
        checked += 1
    assert checked >= 1
