"""Config validation, the command line (in-process and once as ``python -m aql``), analysis rules."""

from __future__ import annotations

import dataclasses
import json
import math
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

import aql
from aql import Config, ConfigError
from aql.analysis.convergence import converged_path_q_sum, per_seed
from aql.learners.convergence import convergence_episode
from aql.cli import main
from aql.paths import PAPER_MAP, ROOT

# --- Config ---------------------------------------------------------------------------------


def test_config_defaults_are_the_papers():
    c = Config()
    assert (c.c, c.p_min, c.p_max, c.alpha, c.gamma) == (3, 0.1, 0.9, 0.9, 0.9)
    assert (c.episodes, c.tau_max, c.tau_min, c.greedy_cap) == (500, 200.0, 1.0, 1000)
    assert c.fail_ends_episode and not c.q_normal_on_fail and c.reblame == "replace"
    assert c.blamed_pairs == "l+1" and c.first_k == 1 and c.greedy_values == "total"


@pytest.mark.parametrize("changes, name", [
    ({"c": "3"}, "c"),
    ({"c": 3.0}, "c"),
    ({"episodes": 1.5}, "episodes"),
    ({"episodes": True}, "episodes"),
    ({"alpha": "0.9"}, "alpha"),
    ({"alpha": True}, "alpha"),
    ({"fail_ends_episode": 1}, "fail_ends_episode"),
    ({"reblame": 1}, "reblame"),
])
def test_config_wrong_type(changes, name):
    with pytest.raises(ConfigError, match=rf"^{name} must be"):
        Config(**changes)


@pytest.mark.parametrize("changes, name", [
    ({"p_min": 0.0}, "p_min"), ({"p_min": 1.0}, "p_min"), ({"p_min": -0.1}, "p_min"),
    ({"p_min": 1.5}, "p_min"), ({"p_max": 1.0}, "p_max"), ({"p_max": 0.0}, "p_max"),
    ({"p_max": 1.2}, "p_max"), ({"p_min": float("nan")}, "p_min"),
    ({"c": 0}, "c"), ({"c": -2}, "c"), ({"episodes": 0}, "episodes"),
    ({"alpha": 0.0}, "alpha"), ({"alpha": 1.5}, "alpha"), ({"gamma": 1.1}, "gamma"),
    ({"tau_min": 0.0}, "tau_min"), ({"tau_max": 0.5}, "tau_max"),
    ({"greedy_cap": 0}, "greedy_cap"), ({"p_fail_decay": 0.0}, "p_fail_decay"),
    ({"p_fail_decay": 1.5}, "p_fail_decay"), ({"max_steps": 0}, "max_steps"),
    ({"first_k": 2}, "first_k"),
])
def test_config_out_of_range(changes, name):
    with pytest.raises(ConfigError, match=rf"^{name} must"):
        Config(**changes)


@pytest.mark.parametrize("p_min, p_max", [(0.5, 0.5), (0.9, 0.1), (0.6, 0.5)])
def test_config_p_min_below_p_max(p_min, p_max):
    with pytest.raises(ConfigError, match=r"p_min must be below p_max"):
        Config(p_min=p_min, p_max=p_max)


@pytest.mark.parametrize("name, value", [
    ("reblame", "min"), ("q_fail_tau", "past"), ("blamed_pairs", "2c"),
    ("greedy_values", "QF"), ("greedy_ties", "highest"), ("greedy_on_fail", "ignore"),
])
def test_config_unknown_choice(name, value):
    with pytest.raises(ConfigError, match=rf"^{name} must be one of .*{value!r}"):
        Config(**{name: value})


def test_config_replace():
    with pytest.raises(ConfigError, match=r"unknown parameter unknown"):
        Config().replace(unknown=1)
    with pytest.raises(ConfigError, match=r"^c must"):
        Config().replace(c=0)
    changed = Config().replace(c=2, reblame="max")
    assert (changed.c, changed.reblame) == (2, "max") and Config().c == 3
    with pytest.raises(dataclasses.FrozenInstanceError):
        Config().c = 4  # type: ignore[misc]


def test_config_int_for_float():
    c = Config(alpha=1, tau_max=50)
    assert c.alpha == 1.0 and isinstance(c.alpha, float) and isinstance(c.tau_max, float)


def test_config_error_is_value_error():
    assert issubclass(ConfigError, ValueError)


def test_parse_value():
    assert Config.parse_value("c", "4") == 4
    assert Config.parse_value("p_min", "0.2") == 0.2
    assert Config.parse_value("fail_ends_episode", "no") is False
    assert Config.parse_value("fail_ends_episode", "True") is True
    assert Config.parse_value("reblame", "max") == "max"
    with pytest.raises(ConfigError, match="option c must be int"):
        Config.parse_value("c", "three")
    with pytest.raises(ConfigError, match="fail_ends_episode"):
        Config.parse_value("fail_ends_episode", "maybe")
    with pytest.raises(ConfigError, match="unknown option 'nope'"):
        Config.parse_value("nope", "1")


# --- the command line ------------------------------------------------------------------------

TINY = "..FG\n.F..\nS...\n"
RUN = ["run", "--algorithm", "ql", "--algorithm", "aql", "--seeds", "0-2", "--episodes", "20",
       "--workers", "1", "--quiet"]


@pytest.fixture(scope="module")
def cli_csv(tmp_path_factory):
    folder = tmp_path_factory.mktemp("cli")
    out = folder / "run.csv"
    assert main(RUN + ["--out", str(out)]) == 0
    return out


def test_cli_run_writes_tidy_csv(cli_csv):
    table = pd.read_csv(cli_csv)
    assert list(table.columns[:3]) == ["algorithm", "seed", "episode"]
    for column in ("greedy_steps", "greedy_sum_q_normal", "greedy_sum_q_total", "outcome", "tau",
                   "train_steps", "q_394_1", "updates_67_1"):
        assert column in table.columns
    assert len(table) == 2 * 3 * 20
    keys = table[["algorithm", "seed", "episode"]]
    assert not keys.duplicated().any()
    assert set(map(tuple, keys.itertuples(index=False))) == {
        (a, s, e) for a in ("ql", "aql") for s in range(3) for e in range(1, 21)}
    sidecar = json.loads(cli_csv.with_suffix(".json").read_text())
    assert sidecar["parameters"]["config"]["episodes"] == 20
    assert sidecar["parameters"]["seeds"] == "0-2"
    assert sidecar["parameters"]["seed_ranges"] == "0-2"  # compact, not one seed a line
    assert "seed_list" not in sidecar["parameters"]
    assert not cli_csv.with_name(cli_csv.name + ".checkpoint").exists()
    # the same rows as the library gives
    frame = aql.run_seeds(["ql", "aql"], [0, 1, 2], Config(episodes=20), workers=1)
    np.testing.assert_array_equal(table["greedy_steps"], frame["greedy_steps"])
    np.testing.assert_array_equal(table["train_steps"], frame["train_steps"])


def test_cli_rerun_is_byte_identical(cli_csv, tmp_path):
    again = tmp_path / "again.csv"
    assert main(RUN + ["--out", str(again)]) == 0
    assert again.read_bytes() == cli_csv.read_bytes()


def test_cli_run_with_a_map_file(tmp_path, cli_csv):
    # the paper map given as a file: the same numbers as the default
    copy = tmp_path / "copy.txt"
    copy.write_text(PAPER_MAP.read_text())
    out = tmp_path / "copy.csv"
    assert main(RUN + ["--map", str(copy), "--out", str(out)]) == 0
    assert out.read_bytes() == cli_csv.read_bytes()


def test_cli_run_tiny_map(tmp_path, capsys):
    """`aql run --map <a 12-state map>` writes its CSV, like any other map.

    Known failure: run_seeds checks the default tracked pairs (paper states 394, 191, 67),
    which do not exist on a small map, and raises a bare ValueError: the CLI dies with a
    traceback. No command-line flag sets the tracked pairs.
    """
    tiny = tmp_path / "tiny.txt"
    tiny.write_text(TINY)
    out = tmp_path / "tiny.csv"
    try:
        code = main(RUN + ["--map", str(tiny), "--out", str(out)])
    except Exception as error:  # noqa: BLE001
        pytest.fail(f"aql run --map tiny.txt raised {error!r} instead of writing a CSV")
    assert code == 0, capsys.readouterr().err
    table = pd.read_csv(out)
    assert len(table) == 2 * 3 * 20


def test_cli_summary_prints_the_papers_numbers(cli_csv, capsys):
    capsys.readouterr()
    assert main(["summary", str(cli_csv)]) == 0
    printed = capsys.readouterr().out
    for number in ("287", "35", "81", "33"):
        assert f"paper: {number}" in printed, number
    assert "Q-learning (ql), 3 seeds" in printed
    assert "accelerated Q-learning (aql), 3 seeds" in printed
    assert main(["summary", str(cli_csv), "--convergence", "first_goal"]) == 0
    assert "first_goal" in capsys.readouterr().out


def bad_map(tmp_path):
    path = tmp_path / "bad.txt"
    path.write_text("S.X\n..G\n")
    return path


BAD_ARGUMENTS = {
    "unknown option": (["--option", "foo=1"], "foo"),
    "unknown flag": (["--bogus"], "--bogus"),
    "p_min=1.5": (["--option", "p_min=1.5"], "p_min"),
    "p_min >= p_max": (["--option", "p_min=0.9"], "p_min must be below p_max"),
    "p_min > p_max": (["--option", "p_min=0.5", "--option", "p_max=0.4"], "p_min"),
    "c=0": (["--option", "c=0"], "c must be >= 1"),
    "c not int": (["--option", "c=x"], "option c must be int"),
    "bool option": (["--option", "fail_ends_episode=perhaps"], "fail_ends_episode"),
    "seeds 5-2": (["--seeds", "5-2"], "5-2"),
    "seeds a-b": (["--seeds", "a-b"], "a-b"),
    "seeds repeated": (["--seeds", "1,1"], "repeated"),
    "missing map": (["--map", "{tmp}/nowhere.txt"], "nowhere.txt"),
    "invalid map": (["--map", "{bad}"], "bad.txt:1:3: unknown cell"),
    "option without =": (["--option", "p_min"], "NAME=VALUE"),
    "unknown algorithm": (["--algorithm", "sarsa"], "sarsa"),
    "episodes not int": (["--episodes", "many"], "episodes"),
    "episodes 0": (["--episodes", "0"], "episodes"),
    "workers 0": (["--workers", "0"], "workers"),
    "out not csv": (["--out", "{tmp}/out.txt"], "csv"),
    "out folder missing": (["--out", "{tmp}/no/such/out.csv"], "does not exist"),
    # Known failure: a negative --root-seed reaches numpy's SeedSequence, whose ValueError
    # ("expected non-negative integer") is not caught: a traceback and exit 1.
    "root seed negative": (["--root-seed", "-1"], "root"),
}


def bad_argv(case, tmp_path):
    extra, _ = BAD_ARGUMENTS[case]
    extra = [a.format(tmp=tmp_path, bad=bad_map(tmp_path)) for a in extra]
    argv = ["run", "--algorithm", "ql", "--seeds", "0-1", "--episodes", "2", "--workers", "1",
            "--quiet", "--out", str(tmp_path / "out.csv")]
    return argv + extra  # later flags override earlier ones


@pytest.mark.parametrize("case", sorted(BAD_ARGUMENTS))
def test_cli_bad_argument(case, tmp_path, capsys):
    _, expected = BAD_ARGUMENTS[case]
    try:
        code = main(bad_argv(case, tmp_path))
    except Exception as error:  # noqa: BLE001
        pytest.fail(f"{case}: main raised {error!r}; expected exit 2 and one 'aql: error:' line")
    captured = capsys.readouterr()
    assert code == 2
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    assert lines[0].startswith("aql: error:")
    assert "Traceback" not in captured.err
    assert expected in lines[0], lines[0]
    assert not (tmp_path / "out.csv").exists()


@pytest.mark.parametrize("argv, expected", [
    ([], "command"),
    (["summary", "{tmp}/none.csv"], "no such file"),
    (["summary", "{tmp}/other.csv"], "missing"),
    (["summary", "{tmp}/empty.csv"], "empty file"),
])
def test_cli_bad_summary(argv, expected, tmp_path, capsys):
    (tmp_path / "other.csv").write_text("a,b\n1,2\n")
    (tmp_path / "empty.csv").write_text("")
    code = main([a.format(tmp=tmp_path) for a in argv])
    err = capsys.readouterr().err
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and err.startswith("aql: error:"), err
    assert expected in err


def test_cli_subprocess(tmp_path, cli_csv):
    env_python = [sys.executable, "-m", "aql"]
    out = tmp_path / "sub.csv"
    good = subprocess.run(env_python + RUN + ["--out", str(out)], cwd=ROOT, capture_output=True,
                          text=True, timeout=120)
    assert good.returncode == 0, good.stderr
    assert out.read_bytes() == cli_csv.read_bytes()
    bad = subprocess.run(env_python + bad_argv("p_min >= p_max", tmp_path), cwd=ROOT,
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2
    assert bad.stderr.startswith("aql: error:") and len(bad.stderr.strip().splitlines()) == 1
    assert "Traceback" not in bad.stderr
    assert bad.stdout == ""


# --- analysis ----------------------------------------------------------------------------------

CAP = 1000


@pytest.mark.parametrize("steps, stable, first_goal", [
    ([1000, 1000, 40, 35, 33, 33, 33], 5, 3),
    ([1000, 1000, 1000], math.nan, math.nan),  # never reaches a goal
    ([33, 33, 33, 33], 1, 1),  # converged from episode 1
    ([35], 1, 1),
    ([33, 1000, 33], 3, 1),
    ([33, 33, 1000], math.nan, 1),  # the final run fails: never converged
    ([1000, 50, 1000, 50, 50], 4, 2),
    ([1000, 1000, 999], 3, 3),  # 999 actions still reach the goal
])
def test_convergence_episode(steps, stable, first_goal):
    for rule, expected in (("stable", stable), ("first_goal", first_goal)):
        got = convergence_episode(np.array(steps), cap=CAP, rule=rule)
        if math.isnan(expected):
            assert math.isnan(got), (rule, got)
        else:
            assert got == expected, rule
    assert convergence_episode(np.array(steps)) == stable or math.isnan(stable)


def test_convergence_episode_cap_and_rule():
    assert convergence_episode(np.array([50, 20, 20]), cap=20) != convergence_episode(
        np.array([50, 20, 20]), cap=1000)
    assert math.isnan(convergence_episode(np.array([50, 20, 20]), cap=20))
    with pytest.raises(ConfigError, match="convergence rule"):
        convergence_episode(np.array([1, 2]), rule="median")


def test_converged_path_q_sum():
    # METHOD.md #13: sum_j 100 * 0.9^j for j = 0..n-1
    for n in (1, 2, 33, 35):
        assert converged_path_q_sum(n) == pytest.approx(sum(100 * 0.9**j for j in range(n)))
    assert round(converged_path_q_sum(35), 1) == 975.0
    assert round(converged_path_q_sum(33), 1) == 969.1


def test_per_seed_by_hand():
    frame = pd.DataFrame({
        "algorithm": ["ql"] * 4 + ["aql"] * 4,
        "seed": [0] * 4 + [0] * 4,
        "episode": [1, 2, 3, 4] * 2,
        "greedy_steps": [1000, 40, 35, 35, 1000, 33, 33, 33],
        "greedy_sum_q_normal": [np.nan, 1.0, 2.0, 3.0, np.nan, 4.0, 5.0, 6.0],
        "greedy_sum_q_total": [np.nan, 1.0, 2.0, 3.0, np.nan, 4.0, 5.0, 6.0],
        "outcome": ["fail", "goal", "goal", "fail", "fail", "fail", "goal", "goal"],
    })
    rows = per_seed(frame).set_index("algorithm")
    assert rows.loc["ql", "convergence_episode"] == 3 and rows.loc["aql", "convergence_episode"] == 2
    assert rows.loc["ql", "final_greedy_steps"] == 35 and rows.loc["aql", "final_greedy_steps"] == 33
    assert rows.loc["ql", "training_goals"] == 2 and rows.loc["aql", "training_goals"] == 2
    assert rows.loc["aql", "final_sum_q_normal"] == 6.0
    assert bool(rows.loc["ql", "reaches_goal"])


def test_settle_episode_is_the_stable_rule_for_q_values():
    from aql.analysis.convergence import settle_episode

    values = np.array([
        [0, 50, 99.5, 100, 100],  # within 1% from episode 3
        [0, 100, 0, 100, 100],    # leaves and comes back: from episode 4
        [0, 0, 0, 0, 50],         # ends outside: NaN
        [100, 100, 100, 100, 100],  # close all along: episode 1
    ])
    np.testing.assert_array_equal(settle_episode(values, 100.0), [3, 4, np.nan, 1])
    np.testing.assert_array_equal(settle_episode(-values, -100.0), [3, 4, np.nan, 1])
