"""The plain C loop (benchmarks/c_reference/protocol.c) against aql's compiled loop: the same records.

The C program is an independent implementation of the protocol under METHOD.md's
default readings, seeded with the exact PCG64 state of aql's training generator.
Every per-episode training and greedy step count and every bit of the final QN
and pF tables must agree. It needs a C compiler (CI machines have gcc): without
one the test fails and says so.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

import aql
from aql import Config

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import c_reference  # noqa: E402

SEEDS = range(5)


@pytest.fixture(scope="module")
def program():
    try:
        return c_reference.build()
    except c_reference.CompilerMissing as error:
        pytest.fail(f"{error}; these tests compile the C reference loop and need one")


def assert_same_run(c_record, record):
    where = f"seed {c_record.seed}"
    assert np.array_equal(c_record.train_steps, record.train_steps), f"training steps, {where}"
    assert np.array_equal(c_record.greedy_steps, record.greedy_steps), f"greedy steps, {where}"
    # bit for bit, not just ==: the same floating-point operations in the same order
    assert np.array_equal(c_record.q_normal.view(np.int64), record.q_normal.view(np.int64)), \
        f"final QN, {where}"
    assert np.array_equal(c_record.p_fail.view(np.int64), record.p_fail.view(np.int64)), \
        f"final pF, {where}"


@pytest.mark.parametrize("algorithm", ["ql", "aql"])
def test_c_loop_gives_aqls_records(program, algorithm):
    grid = aql.load_map()
    result = c_reference.run_c(algorithm, SEEDS, Config(), grid)
    assert [r.seed for r in result.records] == list(SEEDS)
    for c_record in result.records:
        record = aql.run(algorithm, c_record.seed, Config(), grid)
        assert_same_run(c_record, record)
    # the runs did something worth comparing: Q-learning learned QN; the accelerated
    # algorithm blamed pairs (under the default readings it never reaches a goal on this map,
    # README, so its QN stays 0: the C loop finds the same, independently)
    if algorithm == "ql":
        assert all((r.q_normal != 0).any() for r in result.records)
    else:
        assert all((r.p_fail > 0).any() and not r.q_normal.any() for r in result.records)


@pytest.mark.parametrize("algorithm", ["ql", "aql"])
def test_c_loop_follows_the_numbers_it_is_given(program, tiny_grid, algorithm):
    """Other values of the parameters the C loop reads, on another map and root seed."""
    config = Config(episodes=60, alpha=0.5, gamma=0.8, tau_max=30.0, tau_min=0.5, first_k=0,
                    c=2, p_min=0.05, p_max=0.8, q_init=1.0, max_steps=40, greedy_cap=20)
    result = c_reference.run_c(algorithm, [3, 11], config, tiny_grid, root_seed=7)
    for c_record in result.records:
        record = aql.run(algorithm, c_record.seed, config, tiny_grid, root_seed=7,
                         tracked_pairs=((1, 1),))
        assert_same_run(c_record, record)
    assert all(r.q_normal.any() for r in result.records)  # goal episodes: eq. (1) at work
    assert any((r.train_steps == 40).any() for r in result.records)  # max_steps truncated some


def test_c_loop_without_128_bit_integers(program, tiny_grid):
    """PCG64 on 64-bit halves (a compiler without __int128) draws the same numbers."""
    emulated = c_reference.build(emulated_128bit=True)
    config = Config(episodes=40)
    for algorithm in ("ql", "aql"):
        for c_record in c_reference.run_c(algorithm, [0, 1], config, tiny_grid,
                                          program=emulated).records:
            record = aql.run(algorithm, c_record.seed, config, tiny_grid, tracked_pairs=((1, 1),))
            assert_same_run(c_record, record)


def test_c_loop_refuses_other_readings():
    with pytest.raises(ValueError, match="slip"):
        c_reference.check_config(Config(slip=0.1))
    with pytest.raises(ValueError, match="reblame"):
        c_reference.check_config(Config(reblame="max"))
    c_reference.check_config(Config(episodes=3, alpha=0.5))  # the numbers it reads are fine
