"""The Table I / Table II loop: golden values, determinism, traces, greedy runs, every option."""

from __future__ import annotations

import math
import textwrap

import numpy as np
import pandas as pd
import pytest

import aql
import aql.runs.engine
from aql import Config, ConfigError, build_world, parse_map, run, run_seeds
from aql.world.grid import EAST, NORTH
from aql.learners.protocol import GREEDY_ENDS, GREEDY_GOAL, greedy_path, greedy_run

GOAL, FAIL, TRUNCATED = 0, 1, 2  # outcome codes, in the order of aql.learners.protocol.OUTCOMES
TINY_PAIRS = ((1, 1),)  # the paper's tracked pairs (state 394...) do not exist on small maps
P_MIN, P_MAX, C = 0.1, 0.9, 3


def eq4(m, c=C):
    if m > 2 * c:
        return 2 * c
    if m > c + 1:
        return c + 1
    return min(c - 1, m - 1)


def eq5(i, m, l, p_min=P_MIN, p_max=P_MAX):
    return p_max if l == 0 else p_min * (p_max / p_min) ** ((i - (m - l)) / l)


def assert_records_equal(a, b, record_arrays):
    x, y = record_arrays(a), record_arrays(b)
    assert x.keys() == y.keys()
    for name in x:
        assert np.array_equal(x[name], y[name], equal_nan=x[name].dtype.kind == "f"), name


def tiny_run(algorithm, grid, seed=0, trace=True, **options):
    config = Config(**options)
    return run(algorithm, seed, config, grid, tracked_pairs=TINY_PAIRS,
               trace_window=(1, config.episodes) if trace else None)


# --- golden regression ----------------------------------------------------------------
# Generated once by running the code (tiny map of conftest.TINY_MAP, seed 0, Config(episodes=20)),
# pasted here with full repr precision. A change in any of them means the dynamics changed.

GOLDEN_AQL_Q_NORMAL = np.array([
    [65.52469787993404, 0.0, 0.0, 53.074938624713475],
    [72.80522005510863, 58.97222808978156, 0.0, 0.0],
    [80.9164960702389, 65.52469672125305, 0.0, 65.60343900000001],
    [0.0, 70.78596396844509, 0.0, 89.982891009],
    [0.0, 0.0, 58.97222432779107, 47.69532317825709],
    [0.0, 0.0, 0.0, 0.0],
    [72.9, 0.0, 65.52469806844509, 0.0],
    [0.0, 59.049000000000014, 80.88189535800001, 99.999],
    [42.59720466272033, 0.0, 53.06651313273161, 0.0],
    [0.0, 47.39804866951197, 0.0, 0.0],
    [0.0, 0.0, 0.0, 0.0],
    [0.0, 0.0, 0.0, 0.0],
])
GOLDEN_AQL_P_FAIL = np.array([
    [0.14422495703074087, 0.0, 0.0, 0.6240251469155714],
    [0.1, 0.20800838230519048, 0.0, 0.9000000000000002],
    [0.30000000000000004, 0.14422495703074087, 0.0, 0.30000000000000004],
    [0.0, 0.43267487109222263, 0.0, 0.43267487109222263],
    [0.9000000000000002, 0.0, 0.43267487109222263, 0.43267487109222263],
    [0.0, 0.0, 0.0, 0.0],
    [0.20800838230519048, 0.9000000000000002, 0.0, 0.9000000000000002],
    [0.0, 0.6240251469155714, 0.30000000000000004, 0.0],
    [0.6240251469155714, 0.0, 0.30000000000000004, 0.0],
    [0.9000000000000002, 0.1, 0.9000000000000002, 0.0],
    [0.0, 0.0, 0.0, 0.0],
    [0.0, 0.0, 0.0, 0.0],
])
GOLDEN_QL_Q_NORMAL = np.array([
    [57.2994847183738, 0.0, 0.0, 44.93961276098669],
    [63.666100359000005, 51.55955929997841, 0.0, -99.999999],
    [38.742048900000015, 56.33481330549, 0.0, 78.77727090000002],
    [0.0, 63.66131739, 0.0, 72.9],
    [-99.9999, 0.0, 50.70815128805173, 40.894381008488836],
    [0.0, 0.0, 0.0, 0.0],
    [88.28190000000001, -90.0, 69.59698191900003, 0.0],
    [0.0, 71.44929, 59.049000000000014, 99.0],
    [35.045909514956136, 0.0, 45.6302777278511, 0.0],
    [-99.0, 40.879768741895525, -90.0, 0.0],
    [0.0, 0.0, 0.0, 0.0],
    [0.0, 0.0, 0.0, 0.0],
])
GOLDEN_QL_P_FAIL = np.array([
    [0.0, 0.0, 0.0, 0.0],
    [0.0, 0.0, 0.0, 0.0],
    [0.0, 0.0, 0.0, 0.0],
    [0.0, 0.0, 0.0, 0.0],
    [0.0, 0.0, 0.0, 0.0],
    [0.0, 0.0, 0.0, 0.0],
    [0.0, 0.0, 0.0, 0.0],
    [0.0, 0.0, 0.0, 0.0],
    [0.0, 0.0, 0.0, 0.0],
    [0.0, 0.0, 0.0, 0.0],
    [0.0, 0.0, 0.0, 0.0],
    [0.0, 0.0, 0.0, 0.0],
])


@pytest.mark.parametrize("algorithm, q_normal, p_fail", [
    ("aql", GOLDEN_AQL_Q_NORMAL, GOLDEN_AQL_P_FAIL),
    ("ql", GOLDEN_QL_Q_NORMAL, GOLDEN_QL_P_FAIL),
])
def test_golden_tables(tiny_grid, algorithm, q_normal, p_fail):
    record = run(algorithm, seed=0, config=Config(episodes=20), grid=tiny_grid,
                 tracked_pairs=TINY_PAIRS)
    np.testing.assert_allclose(record.q_normal, q_normal, rtol=0, atol=1e-12)
    np.testing.assert_allclose(record.p_fail, p_fail, rtol=0, atol=1e-12)


def test_golden_tables_by_hand(tiny_grid):
    """Properties of the golden tables worked out from the equations, not from the code."""
    world = build_world(tiny_grid)
    into_goal = world.is_goal[world.intended()] & world.valid
    into_fail = world.is_fail[world.intended()] & world.valid
    # (7, North) enters G: every update has target 100 + 0, so QN = 100 (1 - 0.1^n) > 0
    assert into_goal[7, NORTH]
    for record, q in (("aql", GOLDEN_AQL_Q_NORMAL), ("ql", GOLDEN_QL_Q_NORMAL)):
        r = run(record, 0, Config(episodes=20), tiny_grid, tracked_pairs=TINY_PAIRS)
        n = r.updates[7, NORTH]
        assert n >= 1 and q[7, NORTH] > 0
        assert q[7, NORTH] == pytest.approx(100.0 * (1.0 - 0.1**n), rel=1e-12)
        if record == "ql":
            # Q-learning: a move into F has target -100, so QN = -100 (1 - 0.1^n) < 0
            for s, a in zip(*np.nonzero(into_fail)):
                n = r.updates[s, a]
                assert q[s, a] == pytest.approx(-100.0 * (1.0 - 0.1**n), rel=1e-12, abs=0)
            assert (q[into_fail] < 0).sum() >= 3
        else:
            # accelerated: QN is not updated on a move into F (METHOD.md #4)
            assert np.all(q[into_fail] == 0.0) and np.all(r.updates[into_fail] == 0)
    # under 'replace' a move into F is always the last pair (i = m) of its trace: pF = pmax
    tried = GOLDEN_AQL_P_FAIL[into_fail] > 0
    assert tried.sum() >= 4
    np.testing.assert_allclose(GOLDEN_AQL_P_FAIL[into_fail][tried], P_MAX, rtol=1e-12)
    # ... and only those reach pmax; every pF is one of eq. (5)'s values for some m
    assert np.all(GOLDEN_AQL_P_FAIL[~into_fail] < P_MAX - 1e-6)
    ramp = {round(eq5(i, m, eq4(m)), 12) for m in range(1, 12) for i in range(m - eq4(m), m + 1)}
    for p in GOLDEN_AQL_P_FAIL[GOLDEN_AQL_P_FAIL > 0]:
        assert round(p, 12) in ramp
    assert np.all(GOLDEN_QL_P_FAIL == 0.0)
    # the fail cells and the goal are terminal: never left, never updated
    assert np.all(GOLDEN_AQL_Q_NORMAL[[5, 10, 11]] == 0) and np.all(GOLDEN_QL_Q_NORMAL[[5, 10, 11]] == 0)


# --- aql == ql without fail states ------------------------------------------------------

@pytest.mark.parametrize("seed", [0, 1, 2, 7])
def test_aql_equals_ql_without_fail_states(open_grid, seed, record_arrays):
    config = Config(episodes=40, tau_max=30.0)
    a = run("aql", seed, config, open_grid, tracked_pairs=((7, 4),), trace_window=(1, 40))
    q = run("ql", seed, config, open_grid, tracked_pairs=((7, 4),), trace_window=(1, 40))
    assert np.array_equal(a.greedy_steps, q.greedy_steps)
    assert np.array_equal(a.train_steps, q.train_steps)
    assert np.array_equal(a.q_normal, q.q_normal)
    assert np.all(a.p_fail == 0) and np.all(a.q_fail == 0)
    x, y = record_arrays(a), record_arrays(q)
    for name in x:
        assert np.array_equal(x[name], y[name], equal_nan=True), name
    assert (a.greedy_steps < 1000).any()  # the runs did learn something


# --- determinism --------------------------------------------------------------------------

def test_same_seed_same_record(tiny_grid, record_arrays):
    for algorithm in ("ql", "aql"):
        a = tiny_run(algorithm, tiny_grid, seed=5, episodes=30)
        b = tiny_run(algorithm, tiny_grid, seed=5, episodes=30)
        assert_records_equal(a, b, record_arrays)
        c = tiny_run(algorithm, tiny_grid, seed=6, episodes=30)
        assert not np.array_equal(a.train_steps, c.train_steps)


def test_root_seed_changes_the_run(tiny_grid):
    config = Config(episodes=30)
    a = run("aql", 0, config, tiny_grid, tracked_pairs=TINY_PAIRS)
    b = run("aql", 0, config, tiny_grid, tracked_pairs=TINY_PAIRS, root_seed=1)
    assert not np.array_equal(a.train_steps, b.train_steps)


def test_same_seed_across_processes(run_python, record_arrays, arrays_digest, record_arrays_source):
    code = record_arrays_source + textwrap.dedent("""
        import aql
        out = {}
        for algorithm in ("ql", "aql"):
            r = aql.run(algorithm, 3, aql.Config(episodes=60), trace_window=(1, 10))
            out.update(record_arrays(r, algorithm + "_"))
        print(arrays_digest(out))
    """)
    remote = run_python(code).stdout.strip().splitlines()[-1]
    local = {}
    for algorithm in ("ql", "aql"):
        r = run(algorithm, 3, Config(episodes=60), trace_window=(1, 10))
        local.update(record_arrays(r, algorithm + "_"))
    assert remote == arrays_digest(local)


def test_generators_reject_bad_seeds():
    for bad in (-1, 1.5, True, "3"):
        with pytest.raises(ConfigError, match="seed"):
            aql.generators(bad)


# --- run_seeds ----------------------------------------------------------------------------

SEEDS = list(range(6))
SEED_CONFIG = Config(episodes=30)


@pytest.fixture(scope="module")
def seeds_reference():
    return run_seeds(["ql", "aql"], SEEDS, SEED_CONFIG, workers=1, chunk_size=50)


def test_run_seeds_shape(seeds_reference):
    frame = seeds_reference
    assert len(frame) == 2 * 6 * 30
    assert list(frame.columns[:3]) == ["algorithm", "seed", "episode"]
    assert frame.groupby(["algorithm", "seed"]).size().eq(30).all()
    assert set(frame["algorithm"]) == {"ql", "aql"}
    # the same as single runs, row for row
    single = pd.concat([run(a, s, SEED_CONFIG).episodes() for a in ("ql", "aql") for s in SEEDS],
                       ignore_index=True)
    pd.testing.assert_frame_equal(frame, single, check_exact=True)


@pytest.mark.parametrize("workers, chunk_size", [(1, 3), (2, 3), (2, 50)])
def test_run_seeds_workers_and_chunks(seeds_reference, workers, chunk_size):
    frame = run_seeds(["ql", "aql"], SEEDS, SEED_CONFIG, workers=workers, chunk_size=chunk_size)
    pd.testing.assert_frame_equal(frame, seeds_reference, check_exact=True)


def test_run_seeds_checkpoint(tmp_path, seeds_reference, monkeypatch):
    folder = tmp_path / "ck"
    progress = []
    first = run_seeds(["ql", "aql"], SEEDS, SEED_CONFIG, workers=1, chunk_size=3,
                      checkpoint_dir=folder, progress=lambda d, t: progress.append((d, t)))
    pd.testing.assert_frame_equal(first, seeds_reference, check_exact=True)
    files = sorted(folder.glob("parts/*/*.parquet"))
    assert len(files) == 4  # 2 algorithms x 2 tasks of 3 seeds
    assert progress[0] == (0, 12) and progress[-1] == (12, 12)

    # a second call reads every task: computing one would fail
    def refuse(task, *args):
        raise AssertionError(f"task recomputed: {task.algorithm} {task.seeds}")

    monkeypatch.setattr(aql.runs.engine, "compute_task", refuse)
    progress.clear()
    second = run_seeds(["ql", "aql"], SEEDS, SEED_CONFIG, workers=1, chunk_size=3,
                       checkpoint_dir=folder, progress=lambda d, t: progress.append((d, t)))
    pd.testing.assert_frame_equal(second, first, check_exact=True)
    assert progress == [(12, 12)]
    monkeypatch.undo()

    # a lost task is recomputed, alone
    calls = []
    real = aql.runs.engine.compute_task
    monkeypatch.setattr(aql.runs.engine, "compute_task",
                        lambda task, *args: calls.append(task) or real(task, *args))
    files[0].unlink()
    third = run_seeds(["ql", "aql"], SEEDS, SEED_CONFIG, workers=1, chunk_size=3,
                      checkpoint_dir=folder)
    pd.testing.assert_frame_equal(third, first, check_exact=True)
    assert len(calls) == 1 and files[0].exists()

    # other inputs do not reuse these tasks
    calls.clear()
    run_seeds(["ql"], SEEDS[:3], Config(episodes=31), workers=1, chunk_size=3, checkpoint_dir=folder)
    assert len(calls) == 1


def test_run_seeds_errors():
    with pytest.raises(ConfigError, match="repeat"):
        run_seeds("ql", [1, 1], SEED_CONFIG, workers=1)
    with pytest.raises(ConfigError, match="no seeds"):
        run_seeds("ql", [], SEED_CONFIG, workers=1)
    with pytest.raises(ConfigError, match="algorithm"):
        run_seeds("sarsa", [1], SEED_CONFIG, workers=1)
    with pytest.raises(ConfigError, match="algorithm"):
        run("dqn", 0)


# --- compiled == interpreted ------------------------------------------------------------------

INTERPRETED_CONFIGS = {
    "default": dict(episodes=60),
    "variants": dict(episodes=60, tau_max=20.0, greedy_ties="random", reblame="noisy_or",
                     q_fail_tau="frozen", p_fail_decay=0.9),
}


def test_compiled_equals_interpreted(tmp_path, run_python, record_arrays, record_arrays_source):
    out = tmp_path / "interpreted.npz"
    code = record_arrays_source + textwrap.dedent(f"""
        import numba.core.config
        assert numba.core.config.DISABLE_JIT
        import aql, aql.learners.protocol
        assert not hasattr(aql.learners.protocol.run_protocol, "py_func")  # plain Python
        arrays = {{}}
        for key, options in {INTERPRETED_CONFIGS!r}.items():
            for algorithm in ("ql", "aql"):
                for seed in range(3):
                    r = aql.run(algorithm, seed, aql.Config(**options), trace_window=(1, 60))
                    arrays.update(record_arrays(r, f"{{key}}_{{algorithm}}_{{seed}}_"))
        np.savez({str(out)!r}, **arrays)
    """)
    run_python(code, {"NUMBA_DISABLE_JIT": "1"})
    assert hasattr(aql.learners.protocol.run_protocol, "py_func")  # compiled here
    local = {}
    for key, options in INTERPRETED_CONFIGS.items():
        for algorithm in ("ql", "aql"):
            for seed in range(3):
                r = run(algorithm, seed, Config(**options), trace_window=(1, 60))
                local.update(record_arrays(r, f"{key}_{algorithm}_{seed}_"))
    with np.load(out) as remote:
        assert set(remote.files) == set(local)
        for name in local:
            a, b = local[name], remote[name]
            assert a.dtype == b.dtype and a.shape == b.shape, name
            assert np.array_equal(a, b, equal_nan=a.dtype.kind == "f"), name
    assert any(name.endswith("trace_p_fail") for name in local)
    assert np.isfinite(local["default_aql_0_trace_p_fail"]).any()


# --- traces ------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def paper_world():
    return build_world(aql.load_map())


def check_trace_structure(record, world, first, last):
    trace = record.trace
    assert list(trace.columns) == ["episode", "step", "state", "action", "next_state", "p_fail"]
    assert sorted(set(trace["episode"])) == list(range(first, last + 1))
    for episode, rows in trace.groupby("episode"):
        m = record.train_steps[episode - 1]
        assert rows["step"].tolist() == list(range(1, m + 1))
        states = rows["state"].to_numpy() - 1
        actions = rows["action"].to_numpy() - 1
        assert states[0] == world.start
        assert np.all(world.valid[states, actions])
        after = world.intended()[states, actions]
        assert np.array_equal(after, rows["next_state"].to_numpy() - 1)  # deterministic
        assert np.array_equal(after[:-1], states[1:])  # one walk
        outcome = record.outcome[episode - 1]
        assert world.is_fail[after[-1]] == (outcome == FAIL)
        assert world.is_goal[after[-1]] == (outcome == GOAL)
        assert not world.is_fail[after[:-1]].any() and not world.is_goal[after[:-1]].any()


@pytest.mark.parametrize("seed", [0, 1])
def test_trace_aql_blames_last_l_plus_1(paper_world, seed):
    first, last = 5, 40
    record = run("aql", seed, Config(episodes=45), trace_window=(first, last))
    check_trace_structure(record, paper_world, first, last)
    fails = 0
    for episode, rows in record.trace.groupby("episode"):
        m = record.train_steps[episode - 1]
        p = rows["p_fail"].to_numpy()
        if record.outcome[episode - 1] != FAIL:
            assert np.isnan(p).all()
            continue
        fails += 1
        l = eq4(m)
        blamed = np.arange(m - l, m + 1)  # 1-based steps
        assert np.isnan(p[: m - l - 1]).all()
        expected = [eq5(i, m, l) for i in blamed]
        np.testing.assert_allclose(p[blamed - 1], expected, rtol=1e-12)
        assert p[blamed[0] - 1] == (P_MIN if l > 0 else P_MAX)
        assert p[-1] == pytest.approx(P_MAX, rel=1e-12)
        if l > 0:
            assert np.all(np.diff(p[blamed - 1]) > 0)
    assert fails >= 10


def test_trace_ql_has_no_p_fail(paper_world):
    record = run("ql", 0, Config(episodes=30), trace_window=(1, 30))
    check_trace_structure(record, paper_world, 1, 30)
    assert record.trace["p_fail"].isna().all()
    assert (record.outcome == FAIL).sum() >= 10


def test_trace_window_selects_episodes(tiny_grid):
    record = run("aql", 0, Config(episodes=20), tiny_grid, tracked_pairs=TINY_PAIRS,
                 trace_window=(7, 9))
    assert sorted(set(record.trace["episode"])) == [7, 8, 9]
    assert len(record.trace) == record.train_steps[6:9].sum()
    assert run("aql", 0, Config(episodes=20), tiny_grid, tracked_pairs=TINY_PAIRS).trace is None


@pytest.mark.parametrize("window", [(0, 3), (4, 3), (1, 21)])
def test_trace_window_checked(tiny_grid, window):
    with pytest.raises(ConfigError, match="trace_window"):
        run("aql", 0, Config(episodes=20), tiny_grid, tracked_pairs=TINY_PAIRS, trace_window=window)


def test_trace_overflow(tiny_grid):
    record = run("aql", 0, Config(episodes=20), tiny_grid, tracked_pairs=TINY_PAIRS,
                 trace_window=(1, 20), trace_capacity=30)
    assert record.trace_overflow and len(record.trace) == 30
    full = run("aql", 0, Config(episodes=20), tiny_grid, tracked_pairs=TINY_PAIRS,
               trace_window=(1, 20))
    assert not full.trace_overflow
    pd.testing.assert_frame_equal(record.trace[["episode", "step", "state", "action"]],
                                  full.trace[["episode", "step", "state", "action"]].iloc[:30])


# --- the greedy run ------------------------------------------------------------------------------

def greedy(grid, q_normal, q_fail_table=None, seed=0, **options):
    world = build_world(grid)
    st = Config(**options).settings(accelerated=True)
    n = grid.n_states
    q_fail_table = np.zeros((n, 4)) if q_fail_table is None else q_fail_table
    path = np.empty(st.greedy_cap + 1, dtype=np.int64)
    end, steps, sum_normal, sum_total = greedy_run(
        world, np.asarray(q_normal, dtype=np.float64), q_fail_table, st,
        np.random.default_rng(seed), np.random.default_rng(np.random.SeedSequence(seed).spawn(1)[0]),
        np.full(n, -1, dtype=np.int64), 1, np.empty(4), path)
    states = path[: steps + 1].tolist()
    states_again, end_name = greedy_path(world, q_normal, q_fail_table, st, seed)
    assert states_again.tolist() == states and end_name == GREEDY_ENDS[end]
    if end != GREEDY_GOAL:  # the protocol records it as the cap (METHOD.md #11)
        return st.greedy_cap, np.nan, np.nan, states
    return int(steps), sum_normal, sum_total, states


def tiny_path_values():
    """QN that leads S -> E E E -> N N into G on the tiny map (states 0 1 2 3 7 11)."""
    q = np.zeros((12, 4))
    for s, a in ((0, EAST), (1, EAST), (2, EAST), (3, NORTH), (7, NORTH)):
        q[s, a] = 1.0
    return q


def test_greedy_follows_the_values(tiny_grid):
    steps, sn, stt, path = greedy(tiny_grid, tiny_path_values())
    assert (steps, sn, stt) == (5, 5.0, 5.0)
    assert path == [0, 1, 2, 3, 7, 11]


def test_greedy_total_vs_normal(tiny_grid):
    qf = np.zeros((12, 4))
    qf[2, EAST] = -10.0
    # QT(2, East) = -9 < 0 = QT(2, West): the run turns back to 1 -> a loop -> the cap
    steps, sn, stt, _ = greedy(tiny_grid, tiny_path_values(), qf)
    assert steps == 1000 and math.isnan(sn) and math.isnan(stt)
    steps, sn, stt, path = greedy(tiny_grid, tiny_path_values(), qf, greedy_values="normal")
    assert (steps, sn, stt) == (5, 5.0, -5.0)
    assert path == [0, 1, 2, 3, 7, 11]


def test_greedy_ties_lowest_loop_and_fail(tiny_grid):
    # all zero: East, East, East, then West (lowest valid) back to a visited state
    steps, sn, _, _ = greedy(tiny_grid, np.zeros((12, 4)))
    assert steps == 1000 and math.isnan(sn)
    q = np.zeros((12, 4))
    q[0, EAST], q[1, NORTH] = 1.0, 2.0  # into F at state 5
    for on_fail in ("cap", "restart"):  # restart with deterministic ties revisits S: a loop
        steps, sn, _, _ = greedy(tiny_grid, q, greedy_on_fail=on_fail)
        assert steps == 1000 and math.isnan(sn)
    steps, *_ = greedy(tiny_grid, tiny_path_values(), greedy_cap=4)
    assert steps == 4


def test_greedy_random_ties(open_grid, open_text, shortest):
    lengths = []
    for seed in range(5):
        steps, sn, _, path = greedy(open_grid, np.zeros((25, 4)), seed=seed, greedy_ties="random")
        assert steps < 1000 and sn == 0.0
        assert path[0] == 0 and path[-1] == 24
        lengths.append(steps)
        assert steps >= shortest(open_text) == 8
    assert len(set(lengths)) > 1  # random, not the lowest-action loop
    assert greedy(open_grid, np.zeros((25, 4)))[0] == 1000


def test_greedy_on_fail_restart():
    grid = parse_map("...\nSFG\n")  # S = 0, F = 1, G = 2; top row 3 4 5
    zeros = np.zeros((6, 4))
    capped = [greedy(grid, zeros, seed=s, greedy_ties="random") for s in range(30)]
    restarted = [greedy(grid, zeros, seed=s, greedy_ties="random", greedy_on_fail="restart")
                 for s in range(30)]
    assert any(r[0] == 1000 for r in capped)  # entering F ends the run at the cap
    for steps, sn, _, path in capped:
        assert (steps == 1000) == math.isnan(sn)
        if steps < 1000:
            assert 1 not in path
    assert all(r[0] < 1000 for r in restarted)
    assert any(1 in r[3] for r in restarted)  # went through F and kept counting
    world = build_world(grid)
    from_start = set(world.intended()[0][world.valid[0]].tolist())  # {1, 3}
    for steps, _, _, path in restarted:
        assert len(path) == steps + 1 and path[-1] == 2
        for before, after in zip(path, path[1:]):
            if before == 1:
                # back to S after F and on; S itself is not written into the path
                assert after in from_start
            else:
                assert after in world.intended()[before][world.valid[before]]


@pytest.mark.parametrize("algorithm", ["ql", "aql"])
def test_greedy_in_runs(tiny_grid, algorithm, shortest, tiny_text):
    record = tiny_run(algorithm, tiny_grid, episodes=40, tau_max=10.0, trace=False)
    shortest_length = shortest(tiny_text)
    assert shortest_length == 5
    g = record.greedy_steps
    assert np.all((g == 1000) | (g >= shortest_length))
    assert np.array_equal(np.isnan(record.greedy_sum_q_normal), g == 1000)
    assert np.array_equal(np.isnan(record.greedy_sum_q_total), g == 1000)
    assert (g < 1000).sum() >= 5
    # the final greedy path, recomputed from the final tables
    assert g[-1] < 1000
    world = build_world(tiny_grid)
    path = record.final_path
    assert len(path) == g[-1] + 1 and path[0] == world.start and world.is_goal[path[-1]]
    q_total = record.q_normal + record.q_fail
    sum_normal = sum_total = 0.0
    for s, s_next in zip(path[:-1], path[1:]):
        values = np.where(world.valid[s], q_total[s], -np.inf)
        a = int(np.argmax(values))  # the first maximum: ties to the lowest action
        assert world.intended()[s, a] == s_next
        sum_normal += record.q_normal[s, a]
        sum_total += q_total[s, a]
    assert record.greedy_sum_q_normal[-1] == pytest.approx(sum_normal, rel=1e-12)
    assert record.greedy_sum_q_total[-1] == pytest.approx(sum_total, rel=1e-12)


def test_greedy_in_paper_runs(seeds_reference):
    frame = seeds_reference
    assert np.all((frame["greedy_steps"] == 1000) | (frame["greedy_steps"] >= 33))
    assert np.array_equal(frame["greedy_sum_q_normal"].isna(), frame["greedy_steps"] == 1000)


# --- options (METHOD.md open questions) --------------------------------------------------------

def simulate_p_fail(record, world, reblame="replace", decay=1.0, l_pairs=False,
                    blame_truncated=0, p_max=P_MAX):
    """Replay the recorded trace and blame it by (4)-(5) here; return pF, per-step pF, last-blame tau."""
    n = world.valid.shape[0]
    p = np.zeros((n, 4))
    tau_at_blame = np.full((n, 4), np.nan)
    per_step = np.full(len(record.trace), np.nan)
    trace = record.trace.reset_index(drop=True)

    def blame(rows, tau):
        m = len(rows)
        l = eq4(m)
        first = m - l + (1 if l_pairs and l > 0 else 0)
        for i in range(first, m + 1):
            k = rows[i - 1]
            s, a = trace.at[k, "state"] - 1, trace.at[k, "action"] - 1
            new = eq5(i, m, l, P_MIN, p_max)
            if reblame == "max":
                new = max(p[s, a], new)
            elif reblame == "noisy_or":
                new = min(1.0 - (1.0 - p[s, a]) * (1.0 - new), p_max)
            p[s, a] = new
            tau_at_blame[s, a] = tau
            per_step[k] = new

    for episode in range(1, len(record.train_steps) + 1):
        if decay < 1.0 and episode > 1:
            p *= decay
        tau = record.tau[episode - 1]
        rows = trace.index[trace["episode"] == episode].tolist()
        segment = []
        for k in rows:
            segment.append(k)
            s, a = trace.at[k, "state"] - 1, trace.at[k, "action"] - 1
            if world.is_fail[world.intended()[s, a]]:
                blame(segment, tau)
                segment = []
        if segment and blame_truncated and record.train_steps[episode - 1] >= blame_truncated:
            blame(segment, tau)  # reached max_steps = blame_truncated: a failure (METHOD.md #9)
    return p, per_step, tau_at_blame


@pytest.mark.parametrize("options, sim", [
    ({}, {}),
    ({"reblame": "max"}, {"reblame": "max"}),
    ({"reblame": "noisy_or"}, {"reblame": "noisy_or"}),
    ({"p_fail_decay": 0.5}, {"decay": 0.5}),
    ({"blamed_pairs": "l"}, {"l_pairs": True}),
    ({"fail_ends_episode": False}, {}),
    ({"max_steps": 5, "max_steps_is_failure": True}, {"blame_truncated": 5}),
    ({"max_steps": 5}, {}),
    ({"q_fail_tau": "frozen"}, {}),
    ({"q_fail_tau": "frozen", "p_fail_decay": 0.5}, {"decay": 0.5}),
    ({"reblame": "noisy_or", "p_max": 0.6}, {"reblame": "noisy_or", "p_max": 0.6}),
    ({"q_normal_on_fail": True}, {}),
])
def test_options_blame_replayed(tiny_grid, options, sim):
    """Replaying the trace with (4)-(5) written here gives the final pF table and every recorded pF."""
    world = build_world(tiny_grid)
    record = tiny_run("aql", tiny_grid, seed=1, episodes=40, **options)
    p, per_step, tau_at_blame = simulate_p_fail(record, world, **sim)
    assert (p > 0).sum() >= 4
    np.testing.assert_allclose(record.p_fail, p, rtol=1e-12, atol=1e-15)
    recorded = record.trace["p_fail"].to_numpy()
    assert np.array_equal(np.isnan(recorded), np.isnan(per_step))
    np.testing.assert_allclose(recorded[~np.isnan(recorded)], per_step[~np.isnan(per_step)],
                               rtol=1e-12)
    # eq. (2): QF from pF with the current tau, or the tau of the last blame ('frozen')
    blamed = record.p_fail > 0
    if options.get("q_fail_tau") == "frozen":
        expected = tau_at_blame[blamed] * np.log1p(-record.p_fail[blamed])
        assert (tau_at_blame[blamed] > record.tau[-1]).any()
    else:
        expected = record.tau[-1] * np.log1p(-record.p_fail[blamed])
    np.testing.assert_allclose(record.q_fail[blamed], expected, rtol=1e-9)
    assert np.all(record.q_fail[~blamed] == 0.0)


def test_option_reblame_effects(tiny_grid):
    for reblame in ("max", "noisy_or"):
        record = tiny_run("aql", tiny_grid, seed=1, episodes=40, reblame=reblame)
        for (s, a), rows in record.trace.dropna().groupby(["state", "action"]):
            assert np.all(np.diff(rows["p_fail"].to_numpy()) >= 0), (reblame, s, a)  # never lowered
        assert record.p_fail.max() <= P_MAX + 1e-15
    replace = tiny_run("aql", tiny_grid, seed=1, episodes=40)
    lowered = any((np.diff(rows["p_fail"].to_numpy()) < 0).any()
                  for _, rows in replace.trace.dropna().groupby(["state", "action"]))
    assert lowered  # 'replace' does lower a pF blamed again further from the failure


def test_option_p_fail_decay(tiny_grid):
    record = tiny_run("aql", tiny_grid, seed=1, episodes=40, p_fail_decay=0.5)
    base = tiny_run("aql", tiny_grid, seed=1, episodes=40)
    assert not np.array_equal(record.p_fail, base.p_fail)
    world = build_world(tiny_grid)
    into_fail = world.is_fail[world.intended()] & world.valid
    # pF of the moves into F: pmax times 0.5 per episode since their last blame, so <= pmax
    assert np.all(record.p_fail[into_fail] <= P_MAX + 1e-15)
    assert (record.p_fail[into_fail & (record.p_fail > 0)] < P_MAX - 1e-9).any()


def test_option_fail_ends_episode_false(tiny_grid):
    world = build_world(tiny_grid)
    for algorithm in ("ql", "aql"):
        record = tiny_run(algorithm, tiny_grid, seed=2, episodes=30, fail_ends_episode=False)
        assert not (record.outcome == FAIL).any()
        assert record.train_fails.sum() > 0
        assert ((record.train_fails > 0) & (record.outcome == GOAL)).any()
        trace = record.trace
        states, actions = trace["state"].to_numpy() - 1, trace["action"].to_numpy() - 1
        entered = world.intended()[states, actions]
        fail_rows = np.flatnonzero(world.is_fail[entered])
        assert len(fail_rows) == record.train_fails.sum()
        for k in fail_rows:  # the agent stays: the next step leaves from the fail cell
            if k + 1 < len(trace) and trace["episode"].iat[k + 1] == trace["episode"].iat[k]:
                assert world.is_fail[states[k + 1]]
    default = tiny_run("ql", tiny_grid, seed=2, episodes=30)
    assert (default.outcome == FAIL).any() and default.train_fails.max() == 1


def test_option_q_normal_on_fail(tiny_grid):
    world = build_world(tiny_grid)
    into_fail = world.is_fail[world.intended()] & world.valid
    on = tiny_run("aql", tiny_grid, seed=1, episodes=40, q_normal_on_fail=True)
    off = tiny_run("aql", tiny_grid, seed=1, episodes=40)
    assert np.all(off.q_normal[into_fail] == 0.0) and np.all(off.updates[into_fail] == 0)
    tried = on.p_fail > 0
    assert (into_fail & tried).sum() >= 2
    for s, a in zip(*np.nonzero(into_fail & tried)):
        n = on.updates[s, a]
        assert n >= 1
        assert on.q_normal[s, a] == pytest.approx(-100.0 * (1.0 - 0.1**n), rel=1e-12)


def test_option_max_steps(tiny_grid):
    for algorithm in ("ql", "aql"):
        record = tiny_run(algorithm, tiny_grid, seed=0, episodes=40, max_steps=5)
        assert np.all(record.train_steps <= 5)
        truncated = record.outcome == TRUNCATED
        assert truncated.any()
        assert np.all(record.train_steps[truncated] == 5)
        assert np.all(record.train_steps[record.train_steps < 5] >= 1)
        assert not truncated[record.train_steps < 5].any()
        if algorithm == "aql":  # a truncation is not blamed by default
            t = record.trace
            assert t[t["episode"].isin(np.flatnonzero(truncated) + 1)]["p_fail"].isna().all()
    blamed = tiny_run("aql", tiny_grid, seed=0, episodes=40, max_steps=5, max_steps_is_failure=True)
    assert not (blamed.outcome == TRUNCATED).any()  # reaching max_steps now ends as a failure
    too_long = (blamed.train_steps == 5) & (blamed.outcome == FAIL)
    assert too_long.any() and np.all(blamed.train_fails[too_long] == 1)
    t = blamed.trace
    for episode in np.flatnonzero(too_long) + 1:
        p = t[t["episode"] == episode]["p_fail"].to_numpy()
        l = eq4(5)  # m = 5: l = c + 1 = 4, pairs 1..5
        np.testing.assert_allclose(p, [eq5(i, 5, l) for i in range(5 - l, 6)], rtol=1e-12)


def test_option_blamed_pairs_l(tiny_grid):
    record = tiny_run("aql", tiny_grid, seed=1, episodes=40, blamed_pairs="l")
    for episode, rows in record.trace.groupby("episode"):
        if record.outcome[episode - 1] != FAIL:
            continue
        m = record.train_steps[episode - 1]
        l = eq4(m)
        p = rows["p_fail"].to_numpy()
        assert np.isfinite(p).sum() == max(l, 1)  # l pairs; the single pair m when l = 0
        assert np.isfinite(p[m - max(l, 1):]).all()
        if l > 0:
            assert p[m - l] > P_MIN  # pmin (at m - l) is not reached
            np.testing.assert_allclose(p[m - l:], [eq5(i, m, l) for i in range(m - l + 1, m + 1)],
                                       rtol=1e-12)


def test_option_q_init_by_hand(tiny_grid):
    """QN starts at q_init: a move into G or F (terminal, bootstrap 0) after n updates of
    eq. (1) with alpha = 0.9 is r + (q_init - r) 0.1^n; a pair never updated keeps q_init."""
    world = build_world(tiny_grid)
    into_goal = world.is_goal[world.intended()] & world.valid
    into_fail = world.is_fail[world.intended()] & world.valid
    record = tiny_run("ql", tiny_grid, seed=0, episodes=30, trace=False, q_init=5.0)
    assert np.all(record.q_normal[record.updates == 0] == 5.0)
    checked = 0
    for mask, r in ((into_goal, 100.0), (into_fail, -100.0)):
        for s, a in zip(*np.nonzero(mask & (record.updates > 0))):
            n = record.updates[s, a]
            assert record.q_normal[s, a] == pytest.approx(r + (5.0 - r) * 0.1**n, rel=1e-12)
            checked += 1
    assert checked >= 3


def test_option_bootstrap_valid_only(tiny_grid):
    # with q_init above every learnt value of a state, the never-updated invalid actions
    # win the max of (1) only when they are allowed in it
    a = tiny_run("ql", tiny_grid, seed=0, episodes=30, trace=False, q_init=200.0)
    b = tiny_run("ql", tiny_grid, seed=0, episodes=30, trace=False, q_init=200.0,
                 bootstrap_valid_only=False)
    assert not np.array_equal(a.q_normal, b.q_normal)
    world = build_world(tiny_grid)  # invalid actions are never taken, never updated
    assert np.all(b.q_normal[~world.valid] == 200.0) and np.all(a.q_normal[~world.valid] == 200.0)
    # a move into a non-terminal cell with an invalid action (an edge cell): with all four
    # actions in the max, every target is >= 0 + 0.9 * 200 = 180, so QN never drops below 180
    nxt = world.intended()
    terminal = world.is_goal | world.is_fail
    into_edge = world.valid & ~terminal[nxt] & ~world.valid[nxt].all(axis=2)
    assert np.all(b.q_normal[into_edge & (b.updates > 0)] >= 180.0 - 1e-9)
    assert (a.q_normal[into_edge & (a.updates > 0)] < 180.0).any()  # valid actions only


def test_option_first_k(tiny_grid):
    for first_k in (0, 1):
        record = tiny_run("ql", tiny_grid, episodes=30, tau_max=20.0, trace=False, first_k=first_k)
        k = np.arange(1, 31) - 1 + first_k
        assert np.array_equal(record.tau, np.maximum(20.0 - k, 1.0))
    assert tiny_run("ql", tiny_grid, episodes=3, trace=False, first_k=0).tau[0] == 200.0
    assert tiny_run("ql", tiny_grid, episodes=3, trace=False).tau[0] == 199.0


def test_option_greedy_values_normal_in_runs(tiny_grid):
    record = tiny_run("aql", tiny_grid, seed=0, episodes=40, tau_max=10.0, trace=False,
                      greedy_values="normal")
    world = build_world(tiny_grid)
    assert record.greedy_steps[-1] < 1000
    path = record.final_path
    for s, s_next in zip(path[:-1], path[1:]):
        a = int(np.argmax(np.where(world.valid[s], record.q_normal[s], -np.inf)))
        assert world.intended()[s, a] == s_next


@pytest.mark.parametrize("options", [
    {"greedy_ties": "random"},
    {"greedy_on_fail": "restart"},
    {"greedy_ties": "random", "greedy_on_fail": "restart"},
    {"bootstrap_valid_only": False},
    {"q_init": 5.0},
])
@pytest.mark.parametrize("algorithm", ["ql", "aql"])
def test_other_options_run(tiny_grid, algorithm, options):
    record = tiny_run(algorithm, tiny_grid, seed=0, episodes=30, trace=False, **options)
    g = record.greedy_steps
    assert len(g) == 30 and np.all((g >= 5) & (g <= 1000))
    assert np.array_equal(np.isnan(record.greedy_sum_q_normal), g == 1000)
    if "q_init" in options:
        assert np.all(record.q_normal[record.updates == 0] == 5.0)


@pytest.mark.parametrize("options", [
    {"greedy_ties": "random"},
    {"greedy_values": "normal"},
    {"greedy_on_fail": "restart", "greedy_ties": "random"},
    {"greedy_cap": 7},
])
def test_greedy_options_do_not_touch_training(tiny_grid, options):
    """The greedy run draws from its own stream and changes no table: training is the same."""
    base = tiny_run("aql", tiny_grid, seed=3, episodes=30, tau_max=10.0)
    other = tiny_run("aql", tiny_grid, seed=3, episodes=30, tau_max=10.0, **options)
    for name in ("train_steps", "train_fails", "outcome", "tau", "q_normal", "p_fail", "q_fail",
                 "updates"):
        assert np.array_equal(getattr(base, name), getattr(other, name)), name
    pd.testing.assert_frame_equal(base.trace, other.trace)


@pytest.mark.parametrize("options", [{}, {"q_fail_tau": "frozen"}, {"p_fail_decay": 0.9}])
def test_q_fail_is_eq2_exactly_at_the_last_tau(options):
    """QF after the run is tau * ln(1 - pF) bit for bit, with the tau eq. (2) uses under each reading."""
    from aql.learners.equations import q_fail

    record = run("aql", 3, Config(episodes=60, **options))
    tau = record.tau[-1]
    blamed = record.p_fail > 0
    assert blamed.sum() > 20
    if options.get("q_fail_tau") == "frozen":  # each pair keeps the tau of its last blame
        assert (record.q_fail[blamed] <= 0).all()
        return
    expected = np.array([q_fail(p, tau) for p in record.p_fail[blamed]])
    assert np.array_equal(record.q_fail[blamed], expected)
    assert (record.q_fail[~blamed] == 0).all()


def test_exploration_and_foresight_records_from_the_trace(tiny_grid):
    """New pairs/states per episode and the fail moves already blamed or valued below 0, worked
    out again from the recorded trace."""
    for algorithm in ("ql", "aql"):
        record = tiny_run(algorithm, tiny_grid, seed=3, episodes=25)
        trace = record.trace
        seen_pairs, seen_states = set(), set()
        world = build_world(tiny_grid)
        for episode, rows in trace.groupby("episode", sort=True):
            pairs = list(zip(rows["state"], rows["action"]))
            new = [p for p in dict.fromkeys(pairs) if p not in seen_pairs]
            new_states = [s for s in dict.fromkeys(rows["state"]) if s not in seen_states]
            assert record.new_pairs[episode - 1] == len(new), episode
            assert record.new_states[episode - 1] == len(new_states), episode
            seen_pairs.update(pairs)
            seen_states.update(rows["state"])
        assert (record.visits > 0).sum() == len(seen_pairs) == record.new_pairs.sum()
        assert record.visits.sum() == record.train_steps.sum()
        fail_moves = world.is_fail[world.intended()[trace["state"] - 1, trace["action"] - 1]]
        assert record.train_fails.sum() == fail_moves.sum()
        assert np.all(record.fails_foreseen <= record.train_fails)
        assert np.all(record.fails_feared <= record.train_fails)
        if algorithm == "ql":
            assert record.fails_foreseen.sum() == 0  # Q-learning never blames
            assert record.fails_feared.sum() > 0  # but learns -90 for a fail move
        else:
            assert record.fails_foreseen.sum() > 0
