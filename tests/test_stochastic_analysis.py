"""aql.analysis.stochastic: the world's references, the per-run measures and the summaries on
hand-made inputs with hand-worked answers, and the store's tables end to end on a tiny sweep."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

import aql
from aql.analysis import stochastic as st
from aql.report import stochastic as report
from aql.world.grid import EAST, WEST
from aql.world.transitions import build_world

CORRIDOR = "S.G\n"  # one row: S (state 0), a free cell, the goal
# Two rows, top first: a fail row over S . G. Moving East along the bottom row with the
# perpendicular slip p: North into a fail cell with p/2, South off the grid (stays) with p/2.
UNDER_FAILS = "FFF\nS.G\n"


def test_success_probability_in_a_corridor_within_a_horizon():
    # Perpendicular slips leave the grid, so a slip keeps the agent in place (p = 0.5 in all).
    world = build_world(aql.parse_map(CORRIDOR, "<corridor>"), 0.5, "perpendicular")
    two = st.success_probability(world, None, horizon=2)
    # From the free cell: the goal within 2 moves unless both slip: 1 - 0.5^2.
    assert two[1] == pytest.approx(0.75)
    # From S: both moves must go: 0.5^2.
    assert two[0] == pytest.approx(0.25)
    # No horizon to speak of: it gets there in the end.
    assert st.success_probability(world, None, horizon=1000)[0] == pytest.approx(1.0)


def test_success_probability_under_a_row_of_fail_cells():
    p = 0.2
    world = build_world(aql.parse_map(UNDER_FAILS, "<under fails>"), p, "perpendicular")
    # From the cell next to the goal: x1 = (1 - p) + (p/2) x1; from S: x0 = (1 - p) x1 + (p/2) x0.
    x1 = (1 - p) / (1 - p / 2)
    x0 = (1 - p) * x1 / (1 - p / 2)
    best = st.success_probability(world, None)
    assert best[1] == pytest.approx(x1)
    assert best[0] == pytest.approx(x0)  # (0.8 / 0.9) ** 2 = 0.790...
    assert x0 == pytest.approx(0.790123, abs=1e-6)
    always_east = np.full(world.valid.shape[0], EAST)
    assert st.success_probability(world, always_east)[0] == pytest.approx(x0)
    always_west = np.full(world.valid.shape[0], WEST)  # S has no West: it never moves
    assert st.success_probability(world, always_west)[0] == pytest.approx(0.0)


def test_outcome_probabilities_sum_to_one_over_the_outcomes():
    world = build_world(aql.parse_map(UNDER_FAILS, "<under fails>"), 0.2, "uniform")
    probability = st.outcome_probabilities(world)
    assert probability.sum(axis=2) == pytest.approx(np.ones(world.valid.shape))
    # S (state 0): East (to 1) or North (into F): East intended with 0.8, North by a slip 0.2.
    assert probability[0, EAST, :2] == pytest.approx([0.8, 0.2])


def test_optimal_q_in_the_deterministic_corridor():
    world = build_world(aql.parse_map(CORRIDOR, "<corridor>"))
    q = st.optimal_q(world, gamma=0.9)
    assert q[1, EAST] == pytest.approx(100.0)
    assert q[0, EAST] == pytest.approx(90.0)  # gamma * 100
    assert q[1, WEST] == pytest.approx(81.0)  # gamma * Q(0, East)
    assert np.isnan(q[0, WEST])  # no move leaves the grid
    assert list(st.greedy_policy(q)) == [EAST, EAST, WEST]  # the goal has only West


def test_optimal_q_under_a_row_of_fail_cells():
    p, gamma = 0.2, 0.9
    world = build_world(aql.parse_map(UNDER_FAILS, "<under fails>"), p, "perpendicular")
    q = st.optimal_q(world, gamma)
    # V1 = (1-p) 100 + (p/2)(-100) + (p/2) gamma V1; V0 = (1-p) gamma V1 + (p/2)(-100) + (p/2) gamma V0
    v1 = (100 * (1 - p) - 100 * p / 2) / (1 - gamma * p / 2)
    v0 = ((1 - p) * gamma * v1 - 100 * p / 2) / (1 - gamma * p / 2)
    assert q[1, EAST] == pytest.approx(v1)  # 70 / 0.91 = 76.92
    assert q[0, EAST] == pytest.approx(v0)
    assert v1 == pytest.approx(76.923077, abs=1e-5)


def test_optimal_q_when_a_fail_state_does_not_end_the_episode():
    world = build_world(aql.parse_map(UNDER_FAILS, "<under fails>"))
    north = 3  # 0-based North
    assert st.optimal_q(world, 0.9)[0, north] == pytest.approx(-100.0)
    # The agent goes on from the fail cell over S (state 3): South to S, then East twice,
    # so V(3) = 0.9 * V(0) = 0.9 * 90 = 81 and Q(0, North) = -100 + 0.9 * 81.
    goes_on = st.optimal_q(world, 0.9, fail_terminal=False)
    assert goes_on[0, north] == pytest.approx(-100.0 + 0.9 * 81.0)
    assert goes_on[0, EAST] == pytest.approx(90.0)


def test_late_success_and_late_mean_steps():
    assert st.late_success(np.array([0.0, 0.0, 0.5, 1.0]), late=2) == pytest.approx(0.75)
    success = np.array([1.0, 0.0, 0.5, 1.0])
    steps = np.array([99.0, np.nan, 40.0, 34.0])
    # the last 3 episodes: (0.5 * 40 + 1 * 34) / 1.5 = 36
    assert st.late_mean_steps(success, steps, late=3) == pytest.approx(36.0)
    assert math.isnan(st.late_mean_steps(np.zeros(3), np.full(3, np.nan), late=3))


def test_policy_variance_by_hand():
    # A share that never moves: var(x) = 0, so (0 - 0.5 * 0.5 / 2) / (1 - 1/2) = -0.25.
    assert st.policy_variance(np.full(6, 0.5), rollouts=2, late=6) == pytest.approx(-0.25)
    # 1, 0, 1, 0 with K = 2: var(x) = 1/3, m (1 - m) / K = 0.125, (1/3 - 0.125) / 0.5 = 5/12.
    assert st.policy_variance(np.array([1.0, 0.0, 1.0, 0.0]), rollouts=2, late=4) == pytest.approx(5 / 12)
    # only the window counts
    assert st.policy_variance(np.array([0.0, 1.0, 1.0, 1.0]), rollouts=4, late=3) == pytest.approx(0.0)
    assert math.isnan(st.policy_variance(np.ones(5), rollouts=1))


def test_late_q_by_hand():
    q = np.array([0.0, 10.0, 10.0, 4.0, 4.0])
    # window for late = 3: [10, 10, 4, 4], steps 0, 6, 0
    out = st.late_q(q, late=3)
    assert out["movement"] == pytest.approx(2.0)
    assert out["moved"] == pytest.approx(1 / 3)
    assert out["step"] == pytest.approx(6.0)  # the one change
    assert out["mean"] == pytest.approx(6.0)  # mean of 10, 4, 4
    assert out["sd"] == pytest.approx(math.sqrt(8.0))  # ((4)^2 + 2^2 + 2^2) / 3 = 8
    settled = st.late_q(np.full(10, 7.0), late=5)
    assert math.isnan(settled.pop("step"))
    assert settled == {"movement": 0.0, "moved": 0.0, "mean": 7.0, "sd": 0.0}


def test_run_measures_names_every_column():
    row = st.run_measures(np.array([0.0, 1.0]), np.array([np.nan, 33.0]),
                          {"q_394_1": np.array([0.0, 90.0])}, rollouts=2, late=1)
    assert row["mean_success"] == 0.5 and row["late_success"] == 1.0
    assert row["late_mean_steps"] == 33.0
    assert row["q_394_1_movement"] == 90.0 and row["q_394_1_moved"] == 1.0
    assert math.isnan(row["policy_variance"])  # one episode in the window


def test_curve_frame_by_hand():
    success = np.array([[0.0, 1.0], [1.0, 1.0]])
    steps = np.array([[np.nan, 30.0], [40.0, 34.0]])
    frame = st.curve_frame({"map": "m", "algorithm": "ql"}, success, steps)
    assert list(frame.columns[:2]) == ["map", "algorithm"]
    assert frame["episode"].tolist() == [1, 2]
    assert frame["runs"].tolist() == [2, 2]
    assert frame["success_mean"].tolist() == pytest.approx([0.5, 1.0])
    assert frame["success_sd"].tolist() == pytest.approx([math.sqrt(0.5), 0.0])
    assert frame["steps_mean"].tolist() == pytest.approx([40.0, 32.0])
    assert frame["steps_runs"].tolist() == [1, 2]


def runs_table():
    return pd.DataFrame({
        "algorithm": ["ql"] * 4,
        "episodes": [500] * 4,
        "convergence_success": [10.0, 20.0, np.nan, np.nan],
        "final_success": [1.0, 0.9, 0.0, 0.5],
        "final_mean_steps": [33.0, 35.0, np.nan, 41.0],
    })


def test_convergence_table_by_hand():
    row = st.convergence_table(runs_table(), ["algorithm"]).iloc[0]
    assert row["runs"] == 4
    assert row["share_converged"] == 0.5
    # never counts as episode 501: median of 10, 20, 501, 501 = 260.5
    assert row["convergence_median"] == 260.5
    assert row["converged_median"] == 15.0
    assert row["final_success"] == pytest.approx(0.6)
    assert row["final_mean_steps_median"] == 35.0
    never = runs_table().assign(convergence_success=[10.0, np.nan, np.nan, np.nan])
    assert math.isnan(st.convergence_table(never, ["algorithm"]).iloc[0]["convergence_median"])


def test_paired_difference():
    assert st.paired_difference(np.array([0.1, 0.2, 0.3]), np.array([0.3, 0.4, 0.5])) == \
        pytest.approx((0.2, 0.2, 0.2))
    mean, low, high = st.paired_difference(np.zeros(20), np.arange(20) / 10.0, seed=1)
    assert mean == pytest.approx(0.95)
    assert low < mean < high
    assert (mean, low, high) == st.paired_difference(np.zeros(20), np.arange(20) / 10.0, seed=1)


def measures_table():
    rows = []
    for seed in range(3):
        for algorithm, success in (("ql", 0.2 + 0.1 * seed), ("aql", 0.3 + 0.1 * seed)):
            rows.append({"map": "m", "slip": 0.1, "slip_model": "uniform", "reading": "default",
                         "algorithm": algorithm, "alpha": 0.9, "seed": seed,
                         "mean_success": success, "late_success": 0.5,
                         "policy_variance": 0.01 * seed,
                         "q_394_1_movement": 2.0 * seed, "q_394_1_moved": 0.5,
                         "q_394_1_step": 4.0 * seed if seed else np.nan,
                         "q_394_1_sd": 3.0, "q_394_1_mean": 80.0 + seed})
    return pd.DataFrame(rows)


def test_acceleration_by_hand():
    table = st.acceleration(measures_table(), ["map", "slip", "reading"])
    row = table.iloc[0]
    assert row["seeds"] == 3
    assert row["ql"] == pytest.approx(0.3) and row["aql"] == pytest.approx(0.4)
    assert (row["difference"], row["low"], row["high"]) == pytest.approx((0.1, 0.1, 0.1))
    assert row["aql_higher"] == 1.0 and row["better"] == "aql"
    flipped = measures_table().replace({"algorithm": {"ql": "aql", "aql": "ql"}})
    assert st.acceleration(flipped, ["map"]).iloc[0]["better"] == "ql"
    # a sure difference of 0.1 below the margin counts for neither
    assert st.acceleration(measures_table(), ["map"], margin=0.15).iloc[0]["better"] == "neither"
    assert st.acceleration(measures_table(), ["map"], margin=0.099).iloc[0]["better"] == "aql"


def test_oscillation_table_by_hand():
    references = pd.DataFrame({"map": ["m"], "slip": [0.1], "slip_model": ["uniform"],
                               "q_star_394_1": [80.0], "target_sd_394_1": [30.0],
                               "p_fail_394_1": [0.05]})
    table = st.oscillation_table(measures_table(), references, "q_394_1")
    ql = table[table["algorithm"] == "ql"].iloc[0]
    assert ql["runs"] == 3 and ql["q_star"] == 80.0
    assert ql["movement"] == pytest.approx(2.0)  # mean of 0, 2, 4
    assert ql["step"] == pytest.approx(6.0) and ql["step_runs"] == 2  # mean of 4, 8 (seed 0 never moved)
    assert ql["late_mean"] == pytest.approx(81.0) and ql["bias"] == pytest.approx(1.0)
    # per run sqrt(bias^2 + 3^2) for bias 0, 1, 2, averaged
    assert ql["rms_from_q_star"] == pytest.approx(np.mean([3.0, math.sqrt(10), math.sqrt(13)]))
    assert ql["policy_variance"] == pytest.approx(0.01)
    assert ql["target_sd"] == 30.0 and ql["p_fail"] == 0.05
    assert ql["sd_expected"] == pytest.approx(30.0 * math.sqrt(0.9 / 1.1))


def test_smoothed_sd_by_hand():
    assert st.smoothed_sd(10.0, 1.0) == pytest.approx(10.0)  # QN is the last target
    assert st.smoothed_sd(10.0, 0.5) == pytest.approx(10.0 / math.sqrt(3.0))
    # simulated: exponential smoothing of independent targets
    rng = np.random.default_rng(3)
    q, values = 0.0, []
    for t in rng.normal(50.0, 10.0, 200_000):
        q += 0.1 * (t - q)
        values.append(q)
    assert np.std(values[1000:]) == pytest.approx(st.smoothed_sd(10.0, 0.1), rel=0.03)


def test_trend():
    assert st.trend([1, 2, 3]) == "rises"
    assert st.trend([3, 2, 1]) == "falls"
    assert st.trend([1, 3, 2]) == "mixed"
    assert st.trend([1, 1, 2]) == "mixed"


# --- end to end: a tiny sweep, its store, the tables -----------------------------------------

TINY_SPEC = """\
name: tiny_stochastic
maps: [tiny.txt]
algorithms: [ql, aql]
seeds: 0-3
root_seed: 7
episodes: 30
readings:
  - {name: default}
  - {name: "alpha 0.5", alpha: 0.5}
options:
  slip: [0.0, 0.2]
  slip_model: [uniform, perpendicular]
  greedy_rollouts: 3
  greedy_cap: 50
record_episodes: [greedy_success, greedy_mean_steps, tracked_q]
track: [[1, 1], [7, 4]]
batch_seeds: 3
"""


@pytest.fixture(scope="module")
def tiny_sweep(tmp_path_factory, tiny_text):
    from aql.runs.engine import run_sweep
    from aql.runs.spec import load_spec

    folder = tmp_path_factory.mktemp("tiny_stochastic")
    (folder / "tiny.txt").write_text(tiny_text)
    (folder / "spec.yaml").write_text(TINY_SPEC)
    spec = load_spec(folder / "spec.yaml")
    sweep = run_sweep(spec, folder / "store", jobs=1)
    return folder, sweep


def direct_runs(tiny_text, algorithm, slip, model, alpha):
    grid = aql.parse_map(tiny_text, "<tiny>")
    config = aql.Config(episodes=30, slip=slip, slip_model=model, greedy_rollouts=3,
                        greedy_cap=50, alpha=alpha)
    return [aql.run(algorithm, seed, config, grid, root_seed=7, tracked_pairs=((1, 1), (7, 4)))
            for seed in range(4)]


def test_curves_of_a_tiny_sweep_match_the_runs(tiny_sweep, tiny_text):
    _, sweep = tiny_sweep
    table = st.curves(sweep)
    # 2 readings x 3 worlds (p = 0 once) x 2 algorithms, 30 episodes each
    assert len(table) == 2 * 3 * 2 * 30
    assert not ((table["slip"] == 0.0) & (table["slip_model"] == "perpendicular")).any()
    for algorithm, slip, model, alpha in (("aql", 0.2, "perpendicular", 0.9), ("ql", 0.2, "uniform", 0.5),
                                          ("ql", 0.0, "uniform", 0.9)):
        records = direct_runs(tiny_text, algorithm, slip, model, alpha)
        rows = table[(table["algorithm"] == algorithm) & (table["slip"] == slip)
                     & (table["slip_model"] == model) & (table["alpha"] == alpha)]
        assert rows["episode"].tolist() == list(range(1, 31))
        assert (rows["runs"] == 4).all()
        success = np.array([r.greedy_success for r in records])
        steps = np.array([r.greedy_mean_steps for r in records])
        assert rows["success_mean"].to_numpy() == pytest.approx(success.mean(axis=0), abs=1e-6)
        has = ~np.isnan(steps)
        for e in range(30):
            if has[:, e].any():
                assert rows["steps_mean"].iloc[e] == pytest.approx(steps[has[:, e], e].mean(), rel=1e-6)
            else:
                assert math.isnan(rows["steps_mean"].iloc[e])
            assert rows["steps_runs"].iloc[e] == has[:, e].sum()


def test_measures_of_a_tiny_sweep_match_the_runs(tiny_sweep, tiny_text):
    _, sweep = tiny_sweep
    table = st.measures(sweep, late=10)
    assert len(table) == 2 * 3 * 2 * 4
    rows = table[(table["algorithm"] == "ql") & (table["slip"] == 0.2)
                 & (table["slip_model"] == "uniform") & (table["alpha"] == 0.9)].sort_values("seed")
    for row, record in zip(rows.itertuples(), direct_runs(tiny_text, "ql", 0.2, "uniform", 0.9)):
        expected = st.run_measures(record.greedy_success, record.greedy_mean_steps,
                                   {"q_1_1": record.tracked_q[:, 0], "q_7_4": record.tracked_q[:, 1]},
                                   3, 10)
        for name, value in expected.items():
            got = getattr(row, name)
            assert (math.isnan(got) and math.isnan(value)) or got == pytest.approx(value), name


def test_the_command_line_writes_the_tables(tiny_sweep):
    folder, sweep = tiny_sweep
    out = folder / "curves.parquet"
    assert st.main(["curves", str(folder / "store"), str(out)]) == 0
    pd.testing.assert_frame_equal(pd.read_parquet(out), st.curves(sweep))
    measures_out = folder / "measures.parquet"
    assert st.main(["measures", str(folder / "store"), str(measures_out), "--late", "10"]) == 0
    pd.testing.assert_frame_equal(pd.read_parquet(measures_out), st.measures(sweep, 10))
    examples_out = folder / "examples.parquet"
    assert st.main(["examples", str(folder / "store"), str(examples_out), "--seed", "2"]) == 0
    examples = pd.read_parquet(examples_out)
    assert set(examples["seed"]) == {2} and len(examples) == 2 * 3 * 2 * 30
    assert {"q_1_1", "q_7_4", "greedy_success"} <= set(examples.columns)


def test_the_command_line_refuses_an_unfinished_store(tmp_path, capsys):
    assert st.main(["curves", str(tmp_path / "nothing"), str(tmp_path / "out.parquet"),
                    "--spec", str(tmp_path / "missing.yaml")]) == 1
    assert "no such spec file" in capsys.readouterr().err


def test_verdict_counts_by_hand():
    worlds = [(0.0, "uniform"), (0.1, "uniform")]
    maps = ["a", "b"]
    cells = [("a", 0.0, "aql"), ("a", 0.1, "aql"), ("b", 0.0, "neither"), ("b", 0.1, "ql")]
    acceleration = pd.DataFrame([
        {"reading": "default", "map": m, "slip": p, "slip_model": "uniform", "better": b,
         "difference": {"aql": 0.2, "ql": -0.1, "neither": 0.0}[b],
         "ql_convergence_median": 300.0, "aql_convergence_median": 200.0 if m == "a" else np.nan}
        for m, p, b in cells])
    convergence = pd.DataFrame([
        {"reading": "default", "map": m, "slip": p, "slip_model": "uniform", "algorithm": alg,
         "share_converged": share, "late_success": share / 2}
        for m in maps for p in (0.0, 0.1) for alg, share in (("ql", 0.5), ("aql", 0.25))])
    references = pd.DataFrame({"map": ["a", "a", "b", "b"], "slip": [0.0, 0.1, 0.0, 0.1],
                               "slip_model": ["uniform"] * 4, "best_success": [1.0, 0.8, 1.0, 0.95],
                               "q_star_success": [1.0, 0.0, 1.0, 0.9]})
    oscillation = pd.DataFrame([
        {"map": m, "slip": p, "slip_model": "uniform", "algorithm": alg, "alpha": alpha,
         "movement": (alpha * 10 if p > 0 else 0.0) if m == "a" else 0.0,
         "moved": 0.5 if m == "a" else 0.0, "step": alpha * 20 if m == "a" else np.nan,
         "sd": 3.0, "rms_from_q_star": 5.0 - alpha, "target_sd": 30.0 if m == "a" else 5.0,
         "p_fail": 0.05 if m == "a" else 0.0,
         "policy_variance": alpha / 10 if m == "b" else 0.01, "late_success": 0.5 - alpha / 10}
        for m in maps for p in (0.0, 0.1) for alg in ("ql", "aql") for alpha in (0.1, 0.9)])
    example = pd.DataFrame({"algorithm": ["ql", "ql", "aql"], "alpha": [0.1, 0.9, 0.9],
                            "slip": [0.1, 0.1, 0.1], "slip_model": ["uniform"] * 3,
                            "late_min": [10.0, -80.0, 0.0], "late_max": [50.0, 100.0, 0.0],
                            "last": [50.0, -80.0, 0.0], "seed": [0, 0, 0]})
    result = report.verdict(acceleration, convergence, references, oscillation, maps, worlds,
                            ["default"], [], "default", 20, 100, 500, 0.01, example)
    facts = dict(zip(result.facts["fact"], result.facts["value"]))
    assert facts["noisy_cells"] == "2"
    assert facts["ceiling_below_threshold"] == "1"  # a at p = 0.1: 0.8 < 0.9
    assert facts["q_star_never"] == "1"
    assert facts["default_p0_aql_maps"] == "1" and facts["default_p0_aql_map_names"] == "a"
    assert facts["default_noisy_aql"] == "1" and facts["default_noisy_ql"] == "1"
    assert (facts["default_survive"], facts["default_survive_of"]) == ("1", "1")
    assert facts["default_answer"] == "it survives in most worlds"
    assert facts["ql_q_cells"] == "1"  # only map a moves, at both alphas
    assert facts["ql_step_rises"] == "1" and facts["ql_sd_rises"] == "0"  # sd is flat
    assert facts["scatter_cells"] == "1" and facts["scatter_cell_maps"] == "a"
    assert facts["ql_q_cells_scattered"] == "1"
    assert facts["ql_step_alpha_0.1_scattered"] == "2.0"  # one cell: one value
    assert facts["ql_step_alpha_0.9_scattered"] == "18.0"
    assert facts["sd_expected_alpha_0.9"] == str(round(30.0 * math.sqrt(0.9 / 1.1), 1))
    assert facts["remark_holds_for_q"] == "False"  # the sd does not rise
    # both noisy cells have late success 0.49 / 0.41 >= 0.05; policy variance rises only on b
    assert facts["ql_policy_cells"] == "2" and facts["ql_policy_variance_rises"] == "1"
    assert facts["ql_policy_variance_higher_at_high_alpha"] == "1"
    assert facts["ql_low_alpha_more_success"] == "2"
    assert facts["ql_late_success_alpha_0.9"] == "0.41"
    assert facts["default_reconstruction_noisy_late_max_ql"] == "0.25"  # map a is maps[0]
    assert facts["reconstruction_noisy_late_max"] == "0.25"
    assert facts["reconstruction_noisy_late_max_where"] == "Q-learning, default, uniform p = 0.1"
    assert facts["default_noisy_aql_by_slip"] == "p = 0.1: 1"
    assert facts["default_both_converge"] == "1" and facts["default_both_converge_aql_earlier"] == "1"
    assert facts["example_world"] == "seed 0, a uniform p = 0.1"
    assert facts["example_alpha_0.9_late"] == "-80.0 to 100.0" and facts["example_alpha_0.9_last"] == "-80.0"
    assert "at alpha 0.1 from 10.0 to 50.0, ending at 50.0" in result.text
    assert "it survives in most worlds" in result.text
    assert result.text.startswith("**Does the acceleration survive noise?**")


def test_target_sd_by_hand():
    p, gamma = 0.2, 0.9
    world = build_world(aql.parse_map(UNDER_FAILS, "<under fails>"), p, "perpendicular")
    q = st.optimal_q(world, gamma)
    spread = st.target_sd(world, q, gamma)
    # East from the cell next to the goal: 100 with 0.8, -100 (fail) with 0.1, gamma V1 with 0.1
    v1 = q[1, EAST]
    targets, weights = np.array([100.0, -100.0, gamma * v1]), np.array([0.8, 0.1, 0.1])
    mean = (weights * targets).sum()
    assert mean == pytest.approx(v1)  # the mean target is Q* itself
    assert spread[1, EAST] == pytest.approx(math.sqrt((weights * (targets - mean) ** 2).sum()))
    deterministic = build_world(aql.parse_map(CORRIDOR, "<corridor>"))
    assert st.target_sd(deterministic, st.optimal_q(deterministic))[0, EAST] == pytest.approx(0.0)


def test_favoured_verdict_by_hand():
    """Two maps, the paper's world 'p' and another 'q', the deterministic world and one with slips:
    who is ahead is read from ``better`` cell by cell, the counts and the answer by hand."""
    worlds = [(0.0, "uniform"), (0.1, "uniform")]
    fav, dflt = "#4 and #10", "default readings"
    rows = []
    for reading, better in ((fav, {("p", 0.0): "aql", ("p", 0.1): "aql", ("q", 0.0): "ql", ("q", 0.1): "neither"}),
                            (dflt, {("p", 0.0): "ql", ("p", 0.1): "ql", ("q", 0.0): "ql", ("q", 0.1): "ql"})):
        for (map_name, slip), b in better.items():
            rows.append({"reading": reading, "map": map_name, "slip": slip, "slip_model": "uniform",
                         "difference": {"aql": 0.2, "ql": -0.2, "neither": 0.0}[b], "low": -0.1, "high": 0.3,
                         "better": b})
    acceleration = pd.DataFrame(rows)
    convergence = pd.DataFrame([{"reading": fav, "map": "p", "slip": s, "slip_model": "uniform", "algorithm": a,
                                 "convergence_median": m}
                                for s, a, m in ((0.0, "ql", 300.0), (0.0, "aql", 90.0), (0.1, "ql", np.nan),
                                                (0.1, "aql", 150.0))])
    lines, facts = report.favoured_verdict(acceleration, convergence, ["p", "q"], worlds, fav, dflt, "p", 0.01)
    assert facts["favoured|paper_world|noisy_aql"] == 1 and facts["favoured|favoured|noisy_ql"] == 0
    text = "\n\n".join(lines)
    assert "ahead on 1 of 2 maps (p)" in text  # the favoured reading at p = 0
    assert "with slips it is ahead in 1 of the 2 cells and Q-learning in 0" in text
    assert "0 of 2 at p = 0; with slips 0 and 2" in text  # the default reading
    assert "it survives in every world with slips: ahead in 1 of its 1 worlds with slips, behind in 0" in text
    assert "p = 0: +0.200 [-0.100, +0.300], accelerated ahead; median convergence Q-learning 300, accelerated 90" in text
    assert "uniform p = 0.1: +0.200" in text and "Q-learning never, accelerated 150" in text
    # no lead at p = 0: nothing to survive
    lost = acceleration.assign(better=lambda t: np.where((t["map"] == "p") & (t["slip"] == 0.0), "ql", t["better"]))
    lines, _ = report.favoured_verdict(lost, convergence, ["p", "q"], worlds, fav, dflt, "p", 0.01)
    assert "there is no acceleration to survive" in lines[-1]
