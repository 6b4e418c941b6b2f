"""Gymnasium: FailGridEnv (aql/FailGrid-v0), worlds read from FrozenLake / CliffWalking, run_env."""

from __future__ import annotations

import re
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium import spaces
from gymnasium.envs.toy_text.frozen_lake import generate_random_map
from gymnasium.error import ResetNeeded
from gymnasium.utils.env_checker import check_env

import aql
from aql import Config, ConfigError, MapError, World, build_world, load_map
from aql.learners.env_loop import env_seed, run_env
from aql.paths import PAPER_MAP
from aql.world.external import (
    UnsupportedEnvError,
    cliff_failure,
    cliff_walking_world,
    frozen_lake_failure,
    frozen_lake_world,
    world_from_env,
)
from aql.world.grid import EAST, NORTH, SOUTH, WEST
from aql.world.gym_env import ENV_ID, MAX_EPISODE_STEPS, FailGridEnv, register
from aql.world.transitions import INTO_FAIL, INTO_GOAL, PLAIN

# FrozenLake's actions (not aql's): 0 Left, 1 Down, 2 Right, 3 Up
LEFT, DOWN, RIGHT, UP = 0, 1, 2, 3
# CliffWalking's: 0 Up, 1 Right, 2 Down, 3 Left
CW_UP, CW_RIGHT, CW_DOWN, CW_LEFT = 0, 1, 2, 3
COMPARED = ("train_steps", "train_fails", "outcome", "tau", "greedy_steps", "greedy_end",
            "greedy_sum_q_normal", "greedy_sum_q_total", "greedy_success", "greedy_mean_steps",
            "tracked_q", "tracked_updates", "new_pairs", "new_states", "fails_foreseen",
            "fails_feared", "q_normal", "p_fail", "q_fail", "updates", "visits", "final_path")
GOAL, FAIL, TRUNCATED = 0, 1, 2  # aql.learners.protocol.OUTCOMES


@pytest.fixture
def tiny_file(tmp_path, tiny_text):
    path = tmp_path / "tiny.txt"
    path.write_text(tiny_text)
    return path


@pytest.fixture(scope="module")
def lake4():
    return frozen_lake_world("4x4")


def assert_same_records(a, b):
    for name in COMPARED:
        x, y = getattr(a, name), getattr(b, name)
        assert np.array_equal(x, y, equal_nan=np.asarray(x).dtype.kind == "f"), name


def assert_world_matches_table(world, table, is_failure):
    """Every entry of a toy_text table, in order, is the world's outcome k (independent walk)."""
    n_states, n_actions = world.valid.shape
    for s in range(n_states):
        for a in range(n_actions):
            entries = table[s][a]
            assert world.n_outcomes[s, a] == len(entries)
            cumulative = 0.0
            for k, (p, s_next, r, terminated) in enumerate(entries):
                cumulative += p
                assert world.next_state[s, a, k] == s_next
                assert world.reward[s, a, k] == r
                assert world.cum_prob[s, a, k] == pytest.approx(cumulative, abs=1e-12)
                expected = (INTO_FAIL if is_failure(s, a, s_next, r, terminated)
                            else INTO_GOAL if terminated else PLAIN)
                assert world.kind[s, a, k] == expected
            assert world.cum_prob[s, a, len(entries) - 1] == 1.0


# --- FailGridEnv: the Gymnasium API ---------------------------------------------------------

def test_check_env_passes():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for kwargs in ({}, {"render_mode": "ansi"}, {"slip": 0.2, "slip_model": "perpendicular"}):
            check_env(gymnasium.make(ENV_ID, **kwargs).unwrapped)
    # the made env too; its only complaint is that it is wrapped (check_env recommends .unwrapped)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.filterwarnings("ignore", message=".*different from the unwrapped version.*")
        check_env(gymnasium.make(ENV_ID))


def test_spaces_and_the_reconstruction():
    env = gymnasium.make(ENV_ID)
    assert env.observation_space == spaces.Discrete(400)
    assert env.action_space == spaces.Discrete(4)
    assert env.unwrapped.grid.source == str(PAPER_MAP)
    assert env.metadata["render_modes"] == ["human", "ansi", "rgb_array"]  # toy_text's
    assert env.metadata["render_fps"] == 4
    obs, info = env.reset(seed=0)
    assert obs == 0 and isinstance(obs, int)  # the paper's state 1 (obs + 1), bottom-left
    assert info["prob"] == 1.0


def test_make_with_another_map(tiny_file):
    env = gymnasium.make(ENV_ID, map_file=str(tiny_file), slip=0.25, slip_model="perpendicular")
    base = env.unwrapped
    assert env.observation_space == spaces.Discrete(12)
    assert base.grid.source == str(tiny_file)
    assert (base.slip, base.slip_model) == (0.25, "perpendicular")
    assert base.world.stochastic


def test_import_registers_and_register_is_idempotent():
    assert ENV_ID in gymnasium.registry  # import aql did it
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        register()
        register()
    spec = gymnasium.spec(ENV_ID)
    assert spec.entry_point == "aql.world.gym_env:FailGridEnv"
    # the protocol's training limit (METHOD.md #9), not an undocumented 1,000
    assert spec.max_episode_steps == MAX_EPISODE_STEPS == Config().max_steps == 100_000


def test_time_limit_truncates_through_make():
    env = gymnasium.make(ENV_ID, max_episode_steps=5)
    env.reset(seed=0)
    flags = [env.step(SOUTH)[2:4] for _ in range(5)]  # South at S: off the grid, a no-op
    assert flags == [(False, False)] * 4 + [(False, True)]
    env = gymnasium.make(ENV_ID)  # the registered limit: Config.max_steps, where run_protocol stops
    env.reset(seed=0)
    truncated = [env.step(WEST)[3] for _ in range(MAX_EPISODE_STEPS)]
    assert not any(truncated[:-1]) and truncated[-1]
    assert len(truncated) == Config().max_steps


def test_the_env_never_truncates_by_itself():
    env = FailGridEnv()
    env.reset(seed=0)
    assert not any(env.step(SOUTH)[3] for _ in range(3000))


def test_off_grid_move_is_masked_and_a_no_op():
    for slip in (0.0, 0.5):
        env = FailGridEnv(slip=slip)
        obs, info = env.reset(seed=1)
        assert info["action_mask"].tolist() == [1, 0, 0, 1]  # at S: East, North only
        for action in (WEST, SOUTH):
            for _ in range(20):
                obs, reward, terminated, truncated, info = env.step(action)
                assert (obs, reward, terminated, truncated) == (0, 0.0, False, False)
                assert info["prob"] == 1.0
        assert env.P[0][WEST] == [(1.0, 0, 0.0, False)]


def test_action_mask_dtype_and_sampling():
    env = FailGridEnv()
    _, info = env.reset(seed=0)
    mask = info["action_mask"]
    assert mask.dtype == np.int8 and mask.shape == (4,)
    env.action_space.seed(3)
    drawn = {env.action_space.sample(mask) for _ in range(200)}
    assert drawn == {EAST, NORTH}
    obs, *_, info = env.step(EAST)
    assert obs == 1 and info["action_mask"].tolist() == [1, 1, 0, 1]  # bottom edge: no South
    assert info["action_mask"] is not env.action_mask(1)  # a fresh array each time


def test_transition_table_golden_and_world():
    env = FailGridEnv()
    assert env.P[0][EAST] == [(1.0, 1, 0.0, False)]
    assert env.P[0][SOUTH] == [(1.0, 0, 0.0, False)]
    assert env.P[393][EAST] == [(1.0, 394, 100.0, True)]  # paper 394 East into goal 395
    fail_cell = 4 * 20 + 0  # row 5 (paper 81) is fail from column 0; 61 North enters it
    assert env.P[60][NORTH] == [(1.0, fail_cell, -100.0, True)]
    assert_world_matches_table(env.world, env.P, env.is_failure)
    slippery = FailGridEnv(slip=0.3, slip_model="perpendicular")
    # East from S: East (0.7); South (off the grid: stays) and North (0.15 each)
    assert [(round(p, 12), s, r, t) for p, s, r, t in slippery.P[0][EAST]] == [
        (0.7, 1, 0.0, False), (0.15, 0, 0.0, False), (0.15, 20, 0.0, False)]
    assert_world_matches_table(slippery.world, slippery.P, slippery.is_failure)
    uniform = FailGridEnv(slip=0.3)
    assert [(round(p, 12), s) for p, s, _, _ in uniform.P[0][EAST]] == [(0.7, 1), (0.3, 20)]


def test_table_round_trips_through_world_from_env(tiny_file):
    for slip, model in ((0.0, "uniform"), (0.3, "uniform"), (0.2, "perpendicular")):
        env = FailGridEnv(tiny_file, slip, model)
        read = world_from_env(env, env.is_failure, valid=env.world.valid,
                              goal_states=np.flatnonzero(env.world.is_goal),
                              fail_states=np.flatnonzero(env.world.is_fail))
        built = build_world(load_map(tiny_file), slip, model)
        for name in World._fields:
            x, y = getattr(read, name), getattr(built, name)
            if name == "cum_prob":
                assert np.allclose(x, y, rtol=0, atol=1e-12)
            else:
                assert np.array_equal(x, y), name


def test_step_follows_the_table():
    env = FailGridEnv()
    env.reset(seed=0)
    for s in range(0, 400, 7):
        for a in range(4):
            env.s, env.ended = s, False
            obs, reward, terminated, _, _ = env.step(a)
            assert [(1.0, obs, reward, terminated)] == env.P[s][a]
    # slippery: outcome frequencies from one state match P
    slippery = FailGridEnv(slip=0.4)
    slippery.reset(seed=5)
    counts = {}
    for _ in range(4000):
        slippery.s, slippery.ended = 21, False  # paper 22: all four moves valid
        obs = slippery.step(EAST)[0]
        counts[obs] = counts.get(obs, 0) + 1
    for p, s_next, _, _ in slippery.P[21][EAST]:
        assert counts[s_next] / 4000 == pytest.approx(p, abs=0.03)


def test_reset_seed_reproducible_on_a_slippery_map():
    def trajectory(env, seed):
        obs, _ = env.reset(seed=seed)
        states = [obs]
        for a in [EAST, NORTH] * 15:
            obs, _, terminated, _, _ = env.step(a)
            states.append(obs)
            if terminated:
                break
        return states

    env = FailGridEnv(slip=0.4)
    first = trajectory(env, 7)
    assert trajectory(env, 7) == first
    assert trajectory(FailGridEnv(slip=0.4), 7) == first
    assert any(trajectory(env, seed) != first for seed in range(8, 12))


def test_ansi_render(tiny_file):
    env = FailGridEnv(tiny_file, render_mode="ansi")
    env.reset(seed=0)
    assert env.render() == "..FG\n.F..\nA...\n"
    env.step(EAST)
    assert env.render() == "  (East)\n..FG\n.F..\nSA..\n"  # S stays on the map
    quiet = FailGridEnv(tiny_file)
    quiet.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode='human', 'ansi' or 'rgb_array'"):
        assert quiet.render() is None


def test_episode_ends_at_goal_and_fail(tiny_file):
    env = FailGridEnv(tiny_file)
    env.reset(seed=0)
    assert env.step(EAST)[:3] == (1, 0.0, False)
    assert env.step(NORTH)[:3] == (5, -100.0, True)  # (row 1, col 1) is a fail cell
    with pytest.raises(ResetNeeded, match="terminated"):
        env.step(EAST)
    env.reset()
    for a in (EAST, EAST, EAST, NORTH, NORTH):
        obs, reward, terminated, _, _ = env.step(a)
    assert (obs, reward, terminated) == (11, 100.0, True)


def test_env_errors(tmp_path):
    with pytest.raises(MapError, match="no such map file"):
        FailGridEnv(tmp_path / "missing.txt")
    with pytest.raises(ValueError, match=r"slip must be a probability in \[0, 1\), got 1.5"):
        FailGridEnv(slip=1.5)
    with pytest.raises(ValueError, match=r"slip must be a probability in \[0, 1\), got 1.5"):
        gymnasium.make(ENV_ID, slip=1.5)
    with pytest.raises(ValueError, match="slip_model must be one of uniform, perpendicular"):
        FailGridEnv(slip_model="sideways")
    with pytest.raises(ValueError, match="render_mode must be None, 'human', 'ansi' or 'rgb_array', got 'video'"):
        FailGridEnv(render_mode="video")
    bad = tmp_path / "bad.txt"
    bad.write_text("S.X\n..G\n")
    with pytest.raises(MapError, match="unknown cell 'X'"):
        FailGridEnv(bad)
    env = FailGridEnv()
    with pytest.raises(ResetNeeded, match="reset"):
        env.step(EAST)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action must be 0..3"):
        env.step(7)


# --- worlds read from toy_text tables ---------------------------------------------------------

def test_frozen_lake_4x4_by_hand(lake4):
    # SFFF / FHFH / FFFH / HFFG: states 0..15 row by row from the top-left
    world = lake4.world
    assert world.start == 0 and not world.stochastic and world.valid.all()
    assert np.flatnonzero(world.is_fail).tolist() == [5, 7, 11, 12]
    assert np.flatnonzero(world.is_goal).tolist() == [15]
    cases = {  # (s, a): (next state, reward, kind)
        (0, LEFT): (0, 0.0, PLAIN),  # the edge: stays put
        (0, DOWN): (4, 0.0, PLAIN),
        (0, UP): (0, 0.0, PLAIN),
        (1, DOWN): (5, -100.0, INTO_FAIL),
        (10, RIGHT): (11, -100.0, INTO_FAIL),
        (14, RIGHT): (15, 100.0, INTO_GOAL),
        (10, DOWN): (14, 0.0, PLAIN),
        (3, UP): (3, 0.0, PLAIN),
    }
    for (s, a), (s_next, reward, kind) in cases.items():
        assert (world.next_state[s, a, 0], world.reward[s, a, 0], world.kind[s, a, 0]) == (
            s_next, reward, kind), (s, a)
        assert world.n_outcomes[s, a] == 1 and world.cum_prob[s, a, 0] == 1.0
    assert lake4.config_changes == {} and lake4.config() == Config()
    assert "H a hole: the fail state" in lake4.description


def test_frozen_lake_4x4_slippery_by_hand():
    world = frozen_lake_world("4x4", is_slippery=True).world
    third = 1.0 / 3.0
    assert world.stochastic
    # P order is (a - 1) % 4, a, (a + 1) % 4: for Left, Up, Left, Down
    assert world.next_state[0, LEFT].tolist() == [0, 0, 4]
    assert np.allclose(world.cum_prob[0, LEFT], [third, 2 * third, 1.0])
    # Down from 1: Left to 0, Down into the hole 5, Right to 2
    assert world.next_state[1, DOWN].tolist() == [0, 5, 2]
    assert world.kind[1, DOWN].tolist() == [PLAIN, INTO_FAIL, PLAIN]
    assert world.reward[1, DOWN].tolist() == [0.0, -100.0, 0.0]
    # Down from 14: Left to 13, Down (the edge) stays, Right into the goal
    assert world.next_state[14, DOWN].tolist() == [13, 14, 15]
    assert world.kind[14, DOWN].tolist() == [PLAIN, PLAIN, INTO_GOAL]


def test_cliff_walking_by_hand():
    cliff = cliff_walking_world()
    world = cliff.world
    assert world.start == 36 and not world.stochastic and world.valid.all()
    assert np.flatnonzero(world.is_fail).tolist() == list(range(37, 47))
    assert np.flatnonzero(world.is_goal).tolist() == [47]
    # Right from the start: into the cliff, -100, back to the start, not the end of the episode
    assert (world.next_state[36, CW_RIGHT, 0], world.reward[36, CW_RIGHT, 0],
            world.kind[36, CW_RIGHT, 0]) == (36, -100.0, INTO_FAIL)
    assert cliff.env.unwrapped.P[36][CW_RIGHT] == [(1.0, 36, -100, False)]
    assert (world.next_state[36, CW_UP, 0], world.reward[36, CW_UP, 0]) == (24, -1.0)
    assert (world.next_state[35, CW_DOWN, 0], world.kind[35, CW_DOWN, 0]) == (47, INTO_GOAL)
    assert (world.next_state[24, CW_LEFT, 0], world.kind[24, CW_LEFT, 0]) == (24, PLAIN)
    assert cliff.config_changes == {"fail_ends_episode": False}
    assert cliff.config(Config(episodes=3)) == Config(episodes=3, fail_ends_episode=False)
    assert "without ending the episode" in cliff.description


@pytest.mark.parametrize("make", [
    lambda: frozen_lake_world("8x8"),
    lambda: frozen_lake_world("8x8", is_slippery=True),
    lambda: frozen_lake_world(desc=generate_random_map(size=6, seed=3), is_slippery=True,
                              success_rate=0.8),
    lambda: cliff_walking_world(),
    lambda: cliff_walking_world(is_slippery=True),
], ids=["lake8", "lake8-slippery", "lake-random", "cliff", "cliff-slippery"])
def test_world_agrees_with_the_table(make):
    read = make()
    assert_world_matches_table(read.world, read.env.unwrapped.P, read.is_failure)


@pytest.mark.parametrize("algorithm", ["ql", "aql"])
@pytest.mark.parametrize("make, episodes", [
    (lambda: frozen_lake_world("8x8"), 150),
    (lambda: frozen_lake_world("8x8", is_slippery=True), 150),
    (lambda: frozen_lake_world(desc=generate_random_map(size=6, seed=3)), 150),
    (lambda: cliff_walking_world(), 30),
], ids=["lake8", "lake8-slippery", "lake-random", "cliff"])
def test_compiled_runs_on_external_worlds(make, episodes, algorithm):
    read = make()
    config = read.config(Config(episodes=episodes))
    record = aql.run(algorithm, 2, config, world=read.world)
    again = aql.run(algorithm, 2, config, world=read.world)
    assert_same_records(record, again)
    assert record.q_normal.shape == read.world.valid.shape
    assert set(np.unique(record.outcome)) <= {GOAL, FAIL}
    if config.fail_ends_episode:  # FrozenLake: one failure ends an episode
        assert np.array_equal(record.train_fails, (record.outcome == FAIL).astype(np.int64))
    else:  # CliffWalking: the episode goes on past the cliff, to the goal
        assert (record.outcome == GOAL).all() and record.train_fails.sum() > 0
    if algorithm == "ql":
        assert not record.p_fail.any()
    else:
        assert record.p_fail.max() == pytest.approx(config.p_max)


def test_frozen_lake_4x4_is_learned(lake4):
    for algorithm in ("ql", "aql"):
        record = aql.run(algorithm, 0, Config(episodes=300), world=lake4.world)
        assert record.greedy_steps[-1] == 6  # the shortest hole-free path, S to G
        assert record.final_path.tolist()[-1] == 15


def test_external_errors():
    with pytest.raises(UnsupportedEnvError, match="observation space must be Discrete"):
        world_from_env(gymnasium.make("CartPole-v1"), cliff_failure)
    with pytest.raises(UnsupportedEnvError, match="start is not a single state"):
        world_from_env(gymnasium.make("Taxi-v4"), cliff_failure)
    taxi = world_from_env(gymnasium.make("Taxi-v4"), cliff_failure, start=0)
    assert taxi.start == 0 and taxi.valid.shape == (500, 6)
    with pytest.raises(UnsupportedEnvError, match="no transition table P"):
        world_from_env(Corridor(), cliff_failure)
    leaky = Corridor()
    leaky.P = {s: {a: [(0.5, s, 0.0, False)] for a in range(2)} for s in range(5)}
    with pytest.raises(UnsupportedEnvError, match=r"outcomes of P\[0\]\[0\] sum to 0.5"):
        world_from_env(leaky, cliff_failure, start=2)
    with pytest.raises(UnsupportedEnvError, match="cannot tell the start state"):
        leaky.P = {s: {a: [(1.0, s, 0.0, False)] for a in range(2)} for s in range(5)}
        world_from_env(leaky, cliff_failure)
    with pytest.raises(ValueError, match="map_name must be one of 4x4, 8x8"):
        frozen_lake_world("5x5")
    with pytest.raises(ValueError, match="unknown cell 'X'"):
        frozen_lake_world(desc=["SFX", "FFG"])
    with pytest.raises(ValueError, match="reward_schedule must be"):
        frozen_lake_world("4x4", reward_schedule=(1, 0))


# --- run_env: the plain path ---------------------------------------------------------------

class Corridor(gymnasium.Env):
    """Five cells in a row and no table: start 2; 0 is a fail (-100), 4 the goal (+100).

    Actions 0 left, 1 right; both end the episode. Written here, for run_env.
    """

    observation_space = spaces.Discrete(5)
    action_space = spaces.Discrete(2)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.s = 2
        return self.s, {}

    def step(self, action):
        self.s += 1 if action == 1 else -1
        reward = {0: -100.0, 4: 100.0}.get(self.s, 0.0)
        return self.s, reward, self.s in (0, 4), False, {}


def corridor_world() -> World:
    """The Corridor's world, written out by hand."""
    next_state = np.array([[0, 0], [0, 2], [1, 3], [2, 4], [4, 4]])[:, :, None]
    reward = np.zeros((5, 2, 1))
    reward[1, 0, 0], reward[3, 1, 0] = -100.0, 100.0
    kind = np.zeros((5, 2, 1), dtype=np.int8)
    kind[1, 0, 0], kind[3, 1, 0] = INTO_FAIL, INTO_GOAL
    return World(next_state, np.ones((5, 2, 1)), reward, kind, np.ones((5, 2), dtype=np.int64),
                 np.ones((5, 2), dtype=bool), np.eye(5, dtype=bool)[4], np.eye(5, dtype=bool)[0],
                 2, False)


@pytest.mark.parametrize("algorithm", ["ql", "aql"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_plain_equals_compiled_on_frozen_lake(lake4, algorithm, seed):
    config = Config(episodes=60)
    compiled = aql.run(algorithm, seed, config, world=lake4.world)
    plain = run_env(algorithm, lake4.env, seed, config, is_failure=lake4.is_failure,
                    deterministic=True)
    assert set(compiled.outcome.tolist()) == {GOAL, FAIL}  # both kinds of episode occur
    assert_same_records(compiled, plain)
    assert plain.trace is None


@pytest.mark.parametrize("options", [
    {"greedy_ties": "random", "greedy_rollouts": 3},
    {"q_normal_on_fail": True, "reblame": "noisy_or", "p_fail_decay": 0.95},
    {"q_fail_tau": "frozen", "blamed_pairs": "l", "first_k": 0, "q_init": 1.0},
    {"max_steps": 4, "max_steps_is_failure": True},
    {"max_steps": 4, "greedy_values": "normal", "greedy_on_fail": "restart", "greedy_cap": 40},
], ids=["ties", "reblame", "frozen", "too-long", "restart"])
def test_plain_equals_compiled_with_options(lake4, options):
    config = Config(episodes=40, **options)
    for algorithm in ("ql", "aql"):
        compiled = aql.run(algorithm, 5, config, world=lake4.world)
        plain = run_env(algorithm, lake4.env, 5, config, is_failure=lake4.is_failure,
                        deterministic=True)
        assert_same_records(compiled, plain)


@pytest.mark.parametrize("algorithm", ["ql", "aql"])
def test_plain_equals_compiled_on_fail_grid(tiny_file, tiny_grid, algorithm):
    """The env's action masks stand for the grid's valid moves: the same records."""
    config = Config(episodes=40)
    compiled = aql.run(algorithm, 3, config, tiny_grid, tracked_pairs=((1, 1),))
    env = gymnasium.make(ENV_ID, map_file=str(tiny_file))
    plain = run_env(algorithm, env, 3, config, is_failure=env.unwrapped.is_failure,
                    tracked_pairs=((1, 1),), deterministic=True)
    assert_same_records(compiled, plain)


def test_plain_equals_compiled_on_cliff_walking():
    cliff = cliff_walking_world()
    config = cliff.config(Config(episodes=6))
    for algorithm in ("ql", "aql"):
        compiled = aql.run(algorithm, 0, config, world=cliff.world)
        plain = run_env(algorithm, cliff.env, 0, config, is_failure=cliff.is_failure,
                        deterministic=True)
        assert compiled.train_fails.sum() > 0
        assert_same_records(compiled, plain)


def test_plain_on_an_env_without_a_table():
    config = Config(episodes=30)
    for algorithm in ("ql", "aql"):
        compiled = aql.run(algorithm, 4, config, world=corridor_world(), tracked_pairs=((3, 2),))
        plain = run_env(algorithm, Corridor(), 4, config, tracked_pairs=((3, 2),),
                        is_failure=lambda s, a, s_next, r, terminated: s_next == 0,
                        deterministic=True)
        assert_same_records(compiled, plain)
    assert plain.q_normal[3, 1] == pytest.approx(100.0 * (1 - 0.1 ** plain.updates[3, 1]))


@pytest.mark.parametrize("resets", [True, False])
def test_plain_equals_compiled_on_failures_inside_an_episode(resets):
    """METHOD.md #23 either way, on CliffWalking, whose cliff leaves the agent in its episode."""
    cliff = cliff_walking_world()
    config = cliff.config(Config(episodes=6)).replace(fail_resets_trace=resets)
    for algorithm in ("ql", "aql"):
        compiled = aql.run(algorithm, 1, config, world=cliff.world)
        plain = run_env(algorithm, cliff.env, 1, config, is_failure=cliff.is_failure,
                        deterministic=True)
        assert compiled.train_fails.sum() > compiled.outcome.size  # episodes with two or more
        assert compiled.new_pairs.sum() > 0
        assert_same_records(compiled, plain)
    assert compiled.fails_foreseen.sum() > 0  # the accelerated agent fell where it had blamed


def test_plain_refuses_a_return_to_start_it_cannot_make(lake4):
    config = Config(episodes=3, fail_ends_episode=False, fail_returns_to_start=True)
    with pytest.raises(aql.ConfigError, match="fail_returns_to_start"):
        run_env("aql", lake4.env, 0, config, is_failure=lake4.is_failure)


def test_plain_without_deterministic_runs_greedy_loops_to_the_cap(lake4):
    config = Config(episodes=20)
    compiled = aql.run("ql", 0, config, world=lake4.world)
    plain = run_env("ql", lake4.env, 0, config, is_failure=lake4.is_failure)
    assert np.array_equal(compiled.greedy_steps, plain.greedy_steps)
    assert np.array_equal(compiled.q_normal, plain.q_normal)
    loops = compiled.greedy_end == 2  # GREEDY_ENDS: goal, fail, loop, cap
    assert loops.any() and (plain.greedy_end[loops] == 3).all()


def test_plain_on_slippery_is_reproducible():
    lake = frozen_lake_world("4x4", is_slippery=True)
    config = Config(episodes=30)
    first = run_env("aql", lake.env, 1, config, is_failure=lake.is_failure)
    assert_same_records(first, run_env("aql", lake.env, 1, config, is_failure=lake.is_failure))
    other = run_env("aql", lake.env, 1, config, is_failure=lake.is_failure, root_seed=7)
    assert not np.array_equal(first.train_steps, other.train_steps)
    assert env_seed(1) == env_seed(1) != env_seed(1, 7) != env_seed(2)


def test_time_limit_unwrapped_or_as_truncation():
    env = gymnasium.make("FrozenLake-v1", map_name="4x4", is_slippery=False,
                         reward_schedule=(100, -100, 0), max_episode_steps=5)
    is_failure = frozen_lake_failure(env)
    lake = world_from_env(env, is_failure)
    config = Config(episodes=40)
    # default: the unwrapped env, so the TimeLimit does not cut episodes
    plain = run_env("aql", env, 0, config, is_failure=is_failure, deterministic=True)
    assert_same_records(aql.run("aql", 0, config, world=lake), plain)
    assert plain.train_steps.max() > 5
    # unwrap=False: a truncation ends an episode as max_steps does (and a greedy run as the cap)
    wrapped = run_env("aql", env, 0, config.replace(greedy_cap=5), is_failure=is_failure,
                      deterministic=True, unwrap=False)
    limited = aql.run("aql", 0, config.replace(max_steps=5, greedy_cap=5), world=lake)
    assert_same_records(limited, wrapped)
    assert (wrapped.outcome == TRUNCATED).any() and wrapped.train_steps.max() == 5


def test_plain_follows_foreign_action_masks():
    """Taxi gives info['action_mask']: run_env never takes a masked action."""
    env = gymnasium.make("Taxi-v4")
    config = Config(episodes=2, fail_ends_episode=False, max_steps=3000)
    record = run_env("aql", env, 0, config, tracked_pairs=(),
                     is_failure=lambda s, a, s_next, r, terminated: r == -10)
    taxi = env.unwrapped
    visited = np.flatnonzero(record.updates.sum(axis=1))
    masks = np.array([taxi.action_mask(s) for s in visited])
    assert len(visited) > 20
    assert (record.updates[visited][masks == 0] == 0).all()


def test_run_env_errors(lake4):
    with pytest.raises(UnsupportedEnvError, match="observation space must be Discrete"):
        run_env("ql", gymnasium.make("CartPole-v1"), 0, is_failure=cliff_failure)
    with pytest.raises(UnsupportedEnvError, match="expected a gymnasium.Env"):
        run_env("ql", object(), 0, is_failure=cliff_failure)
    with pytest.raises(ConfigError, match="algorithm must be one of"):
        run_env("sarsa", lake4.env, 0, is_failure=lake4.is_failure)
    with pytest.raises(ConfigError, match="seed must be a non-negative integer"):
        run_env("ql", lake4.env, -1, is_failure=lake4.is_failure)
    with pytest.raises(ConfigError, match="slip applies to aql's grid maps"):
        run_env("ql", lake4.env, 0, Config(slip=0.1), is_failure=lake4.is_failure)
    with pytest.raises(ConfigError, match="is_failure must be a function"):
        run_env("ql", lake4.env, 0, is_failure=None)
    with pytest.raises(ConfigError, match="fail_ends_episode is False"):
        run_env("aql", lake4.env, 0, Config(fail_ends_episode=False),
                is_failure=lake4.is_failure)
    with pytest.raises(ConfigError, match="tracked pair"):
        run_env("ql", lake4.env, 0, is_failure=lake4.is_failure, tracked_pairs=((17, 1),))


def test_rgb_array_frames_by_hand_and_through_make(tiny_file):
    env = FailGridEnv(tiny_file, render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    size = FailGridEnv.CELL_PIXELS
    assert frame.shape == (3 * size, 4 * size, 3) and frame.dtype == np.uint8
    middle = lambda row, column: tuple(frame[row * size + size // 2, column * size + size // 2])  # noqa: E731
    corner = lambda row, column: tuple(frame[row * size + 2, column * size + 2])  # noqa: E731
    # the file's rows, top first: "..FG", ".F..", "S..." with the agent on S
    assert corner(0, 3) == FailGridEnv.COLOURS["G"] and corner(0, 2) == FailGridEnv.COLOURS["F"]
    assert corner(1, 1) == FailGridEnv.COLOURS["F"] and corner(1, 0) == FailGridEnv.COLOURS["."]
    assert corner(2, 0) == FailGridEnv.COLOURS["S"] and middle(2, 0) == FailGridEnv.AGENT_COLOUR
    env.step(EAST)
    moved = env.render()
    assert tuple(moved[2 * size + size // 2, size // 2]) == FailGridEnv.COLOURS["S"]
    assert tuple(moved[2 * size + size // 2, size + size // 2]) == FailGridEnv.AGENT_COLOUR

    from gymnasium.wrappers import RenderCollection

    made = RenderCollection(gymnasium.make(ENV_ID, render_mode="rgb_array"))
    made.reset(seed=0)
    made.step(EAST)
    frames = made.render()
    assert len(frames) == 2 and frames[0].shape == (20 * size, 20 * size, 3)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(gymnasium.make(ENV_ID, render_mode="rgb_array").unwrapped)


def test_max_episode_steps_minus_one_means_no_time_limit():
    from gymnasium.wrappers import TimeLimit

    env = gymnasium.make(ENV_ID, max_episode_steps=-1)
    wrappers = []
    while isinstance(env, gymnasium.Wrapper):
        wrappers.append(type(env))
        env = env.env
    assert TimeLimit not in wrappers and wrappers
    assert TimeLimit in [type(w) for w in iter_wrappers(gymnasium.make(ENV_ID))]


def test_reset_and_step_info_have_taxis_keys_and_types():
    taxi = gymnasium.make("Taxi-v4").unwrapped
    obs, info = taxi.reset(seed=0)
    env = FailGridEnv()
    mine, my_info = env.reset(seed=0)
    assert type(mine) is type(obs) is int
    assert set(my_info) == set(info) and type(my_info["prob"]) is type(info["prob"]) is float
    assert my_info["action_mask"].dtype == info["action_mask"].dtype == np.int8
    step_info, my_step_info = taxi.step(0)[4], env.step(EAST)[4]
    assert set(my_step_info) == set(step_info) and type(my_step_info["prob"]) is float


def iter_wrappers(env):
    while isinstance(env, gymnasium.Wrapper):
        yield env
        env = env.env


# --- the readings that shape an episode (METHOD.md #3, #24) --------------------------------------

def test_readings_through_make(tiny_file):
    """A fail cell ends the episode (#3's default), or not, the agent going on from it (#24's
    default) or from S (#24's alternative, CliffWalking's cliff)."""
    cases = {(): (5, True), (("fail_ends_episode", False),): (5, False),
             (("fail_ends_episode", False), ("fail_returns_to_start", True)): (0, False)}
    for kwargs, (where, terminated) in cases.items():
        env = gymnasium.make(ENV_ID, map_file=str(tiny_file), **dict(kwargs))
        env.reset(seed=0)
        assert env.step(EAST)[:3] == (1, 0.0, False)
        obs, reward, ended, truncated, info = env.step(NORTH)  # into the fail cell 5
        assert (obs, reward, ended, truncated) == (where, -100.0, terminated, False), kwargs
        assert info["action_mask"].tolist() == env.unwrapped.action_mask(where).tolist()
        assert env.unwrapped.is_failure(1, NORTH, obs, reward, ended)
        assert not env.unwrapped.is_failure(0, EAST, 1, 0.0, False)
        if not terminated:  # the episode goes on, to the goal
            path = (EAST, EAST, NORTH) if where == 5 else (EAST, EAST, EAST, NORTH, NORTH)
            for a in path:
                obs, reward, ended, _, _ = env.step(a)
            assert (obs, reward, ended) == (11, 100.0, True), kwargs
        entries = env.unwrapped.P[1][NORTH]
        assert entries == [(1.0, where, -100.0, terminated)]
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            check_env(env.unwrapped)


@pytest.mark.parametrize("kwargs, message", [
    ({"fail_ends_episode": "no"}, "fail_ends_episode must be True or False, got 'no'"),
    ({"fail_returns_to_start": 1}, "fail_returns_to_start must be True or False, got 1"),
    ({"fail_returns_to_start": True}, "fail_returns_to_start=True needs fail_ends_episode=False"),
])
def test_readings_are_checked(kwargs, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        gymnasium.make(ENV_ID, **kwargs)


@pytest.mark.parametrize("returns", [False, True])
def test_a_made_reading_gives_the_compiled_runs_of_that_reading(tiny_file, tiny_grid, returns):
    """The env under #3's alternative, read through its table or stepped by run_env, gives the
    records of the compiled engine on the grid with the same readings (#24 either way)."""
    env = gymnasium.make(ENV_ID, map_file=str(tiny_file), fail_ends_episode=False,
                         fail_returns_to_start=returns)
    config = Config(episodes=30, fail_ends_episode=False)
    on_grid = config.replace(fail_returns_to_start=returns)
    world = world_from_env(env, env.unwrapped.is_failure, valid=env.unwrapped.world.valid)
    for algorithm in ("ql", "aql"):
        compiled = aql.run(algorithm, 2, on_grid, tiny_grid, tracked_pairs=((1, 1),))
        assert (compiled.train_fails > 1).any()  # two failures or more inside an episode
        assert_same_records(compiled, aql.run(algorithm, 2, config, world=world,
                                              tracked_pairs=((1, 1),)))
        plain = run_env(algorithm, env, 2, config, is_failure=env.unwrapped.is_failure,
                        tracked_pairs=((1, 1),), deterministic=True)
        assert_same_records(compiled, plain)


# --- render_mode="human" ------------------------------------------------------------------------

def test_human_render_draws_each_step_in_a_matplotlib_window(tiny_file, monkeypatch):
    import time

    import matplotlib
    import matplotlib.pyplot as plt

    assert matplotlib.get_backend().lower() == "agg"  # no window here: drawn, not shown
    monkeypatch.delenv("DISPLAY", raising=False)  # headless: matplotlib stays quiet
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    env = gymnasium.make(ENV_ID, map_file=str(tiny_file), render_mode="human")
    base = env.unwrapped
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        started = time.perf_counter()
        env.reset(seed=0)  # toy_text's human mode: reset and step draw, render() returns None
        figure, image = base.window
        assert np.array_equal(image.get_array(), base.frame())
        env.step(EAST)
        assert np.array_equal(image.get_array(), base.frame())
        assert base.window[0] is figure and env.render() is None
        assert time.perf_counter() - started < 0.75  # no 1/4 s pause per frame without a window
    pixels = np.asarray(figure.canvas.buffer_rgba())
    assert pixels.shape[2] == 4 and pixels[..., :3].std() > 0  # the map was drawn
    env.close()
    assert base.window is None and not plt.fignum_exists(figure.number)


def test_rendering_imports_matplotlib_only_for_human():
    import subprocess
    import sys

    code = ("import sys, gymnasium, aql\n"
            "for mode in (None, 'ansi', 'rgb_array'):\n"
            "    env = gymnasium.make('aql/FailGrid-v0', render_mode=mode); env.reset(seed=0)\n"
            "    env.step(0); env.render() if mode else None\n"
            "print('matplotlib' in sys.modules)\n")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            timeout=120)
    assert result.stdout.split() == ["False"], result.stderr
