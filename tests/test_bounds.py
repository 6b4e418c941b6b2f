"""Bounded everything: seeds, root seeds, grid size, generated maps and episodes are checked
against the documented limits (aql.runs.spec) before anything is planned, generated or run."""

from __future__ import annotations

import subprocess
import sys
import time

import pytest

from cli_errors import one_line_error
from aql.cli import main
from aql.runs.spec import MAX_GRID_POINTS, MAX_SEEDS, SpecError, parse_spec

BASE = {"maps": ["fig3_reconstruction"], "algorithms": ["ql"], "seeds": "0-1"}




def refused_quickly(data, message, seconds=5.0):
    started = time.perf_counter()
    with pytest.raises(SpecError, match=message):
        parse_spec(data)
    assert time.perf_counter() - started < seconds


@pytest.mark.parametrize("seeds, message", [
    ("0-99999999999", r"seeds: 100,000,000,000 seeds \(0-99999999999\); at most 1,000,000"),
    ({"first": 0, "count": 10**7}, r"seeds: 10,000,000 seeds .*at most 1,000,000"),
    ([2**63], r"seed 9223372036854775808 is too large; seeds must be below 2\*\*63"),
    (f"{2**63 - 1}-{2**63}", r"seed 9223372036854775808 is too large"),
])
def test_too_many_or_too_large_seeds_are_refused_before_a_list_is_made(seeds, message):
    refused_quickly(dict(BASE, seeds=seeds), message)
    assert len(parse_spec(dict(BASE, seeds={"first": 2**63 - 2, "count": 2})).seeds) == 2
    assert MAX_SEEDS == 1_000_000


@pytest.mark.parametrize("root_seed", [10**38, 2**63])
def test_a_root_seed_beyond_int64_is_refused(root_seed, tmp_path, capsys):
    refused_quickly(dict(BASE, root_seed=root_seed), r"root_seed: \d+ is too large; a root seed "
                                                     r"must be below 2\*\*63")
    code = main(["run", "--algorithm", "ql", "--seeds", "0", "--root-seed", str(root_seed),
                 "--out", str(tmp_path / "x.csv")])
    one_line_error(capsys, code, "--root-seed: ")
    assert list(tmp_path.iterdir()) == []
    code = main(["maps", "generate", "--count", "1", "--root-seed", str(root_seed), "--out",
                 str(tmp_path / "maps")])
    one_line_error(capsys, code, "a root seed must be below 2**63")


def test_a_huge_option_grid_is_refused_before_planning():
    options = {"alpha": [round(0.01 * i, 2) for i in range(1, 101)],
               "gamma": [round(0.01 * i, 2) for i in range(0, 100)],
               "tau_max": [float(i) for i in range(1, 1001)]}  # 10^7 combinations
    refused_quickly(dict(BASE, options=options), rf"the grid has 10,000,000 points .* at most "
                                                 rf"{MAX_GRID_POINTS:,}: split the sweep")
    refused_quickly(dict(BASE, seeds="0-999999", batch_seeds=1, options={"alpha": [0.5, 0.9]}),
                    r"make 2,000,000 tasks; at most 100,000: raise batch_seeds")


def test_a_huge_generate_block_is_refused_before_generating(tmp_path, capsys):
    refused_quickly(dict(BASE, maps=[{"generate": {"count": 1_000_000}}]),
                    r"the grid has 4,000,000 points \(4000000 worlds")  # counted, not generated
    with pytest.raises(SpecError, match=r"generate.count: 10001 maps per family; at most 10,000"):
        from aql.runs.spec import resolve_maps

        resolve_maps([{"generate": {"count": 10_001}}], tmp_path)
    started = time.perf_counter()
    code = main(["maps", "generate", "--count", "1000000", "--out", str(tmp_path / "maps")])
    one_line_error(capsys, code, "--count 1000000: at most 10,000 maps per family")
    assert time.perf_counter() - started < 5 and not (tmp_path / "maps").exists()


def test_too_many_episodes_are_refused_before_any_run(tmp_path, capsys):
    started = time.perf_counter()
    code = main(["run", "--algorithm", "ql", "--seeds", "0", "--episodes", "10000000",
                 "--out", str(tmp_path / "x.csv")])
    one_line_error(capsys, code, "episodes=10000000: at most 1,000,000 episodes per run")
    assert time.perf_counter() - started < 10 and list(tmp_path.iterdir()) == []


def test_a_task_too_large_for_memory_is_refused(tmp_path, capsys, monkeypatch):
    import psutil

    class Little:
        available = 2**30

    monkeypatch.setattr(psutil, "virtual_memory", lambda: Little)
    code = main(["run", "--algorithm", "ql", "--seeds", "0-49", "--episodes", "1000000",
                 "--out", str(tmp_path / "x.csv")])
    one_line_error(capsys, code, "one task of 50 seeds x 1000000 episodes")


def test_huge_seeds_on_the_command_line_are_one_line_and_quick():
    started = time.perf_counter()
    result = subprocess.run([sys.executable, "-m", "aql", "run", "--algorithm", "ql", "--seeds",
                             "0-99999999999", "--out", "/tmp/never.csv"], capture_output=True,
                            text=True, timeout=120)
    assert result.returncode == 2 and len(result.stderr.strip().splitlines()) == 1, result.stderr
    assert "at most 1,000,000 per sweep" in result.stderr
    assert time.perf_counter() - started < 60
