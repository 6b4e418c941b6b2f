"""What the command line says about itself: plain help, examples that exist, --version, and a
progress line that moves with time and ends without a stale time left."""

from __future__ import annotations

import io
import re
import shlex
import subprocess
import sys
import time
from pathlib import Path

import pytest

from aql.cli import EXAMPLES, build_parser
from aql.cli.progress import ProgressBar
from aql.notebook import reproduce

ROOT = Path(__file__).resolve().parents[1]
COMMANDS = ([], ["run"], ["summary"], ["sweep"], ["maps"], ["maps", "generate"], ["reproduce"])


def help_text(words) -> str:
    result = subprocess.run([sys.executable, "-m", "aql", *words, "--help"], cwd=ROOT,
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    return result.stdout


@pytest.mark.parametrize("words", COMMANDS, ids=lambda w: " ".join(w) or "aql")
def test_help_is_plain_text(words):
    text = help_text(words)
    assert not re.search(r"``|:func:|:mod:|:class:|:data:", text), text


@pytest.mark.parametrize("words", COMMANDS, ids=lambda w: " ".join(w) or "aql")
def test_every_file_a_help_text_names_exists(words):
    for path in re.findall(r"\b(?:data|notebooks|aql)/[\w/.-]+\.(?:yaml|parquet|txt|ipynb)\b", help_text(words)):
        if re.search(r"[A-Z]{3,}", path):  # a placeholder, data/sweeps/NAME.parquet
            continue
        assert (ROOT / path).exists(), f"aql {' '.join(words)} --help names {path}, which does not exist"


def test_the_examples_parse_and_name_files_that_exist():
    lines = [line.strip() for line in EXAMPLES.splitlines()[1:] if line.strip()]
    assert len(lines) >= 4
    for line in lines:
        words = shlex.split(line)[1:]
        if words[0] == "reproduce":
            assert all(name in {p.stem for p in reproduce.notebooks()} for name in words[1:])
            continue
        build_parser().parse_args(words)  # raises UsageError on a bad example
        for word in words:
            if word.endswith(".yaml"):
                assert (ROOT / word).exists(), word


def test_reproduce_help_lists_every_notebook():
    text = help_text(["reproduce"])
    for path in reproduce.notebooks():
        assert re.search(rf"^  {path.stem}$", text, re.M), path.stem


def test_version():
    result = subprocess.run([sys.executable, "-m", "aql", "--version"], capture_output=True, text=True)
    assert result.returncode == 0 and re.fullmatch(r"aql \d+\.\d+\.\d+\n", result.stdout), result.stdout


class Terminal(io.StringIO):
    def isatty(self):
        return True


def test_the_progress_line_moves_with_time_before_any_task_ends():
    stream = Terminal()
    bar = ProgressBar("ql", stream=stream, tick=0.1)
    bar(0, 100)
    time.sleep(1.35)
    lines = stream.getvalue().split("\r")
    assert len(lines) >= 5, lines  # redrawn by the clock, not only when a task ends
    assert "0/100 runs, 1 s" in lines[-1] and "known after the first task" in lines[-1]
    bar(50, 100)
    assert re.search(r"50/100 runs, 1 s, ~1 s left", stream.getvalue().split("\r")[-1])
    bar(100, 100)
    bar.close()
    last = stream.getvalue().split("\r")[-1]
    assert "100/100 runs" in last and "left" not in last and last.endswith("\n")


def test_the_last_line_has_no_stale_time_left_when_stopped_early():
    stream = Terminal()
    bar = ProgressBar("sweep", stream=stream, unit="runs computed", tick=10)
    bar(0, 10)
    bar(4, 10)
    assert "left" in stream.getvalue().split("\r")[-1]
    bar.close()
    last = stream.getvalue().split("\r")[-1]
    assert "4/10 runs computed" in last and "left" not in last


def test_a_log_gets_a_line_per_tenth():
    stream = io.StringIO()
    bar = ProgressBar("ql", stream=stream)
    for done in range(0, 101, 5):
        bar(done, 100)
    bar.close()
    lines = stream.getvalue().splitlines()
    assert lines[0] == "ql: 5/100 runs, 0 s" and len(lines) == 11 and lines[-1].startswith("ql: 100/100 runs")


def test_a_bare_make_lists_the_targets_and_builds_nothing():
    dry = subprocess.run(["make", "-n"], cwd=ROOT, capture_output=True, text=True)
    assert dry.returncode == 0 and "venv" not in dry.stdout and "pip" not in dry.stdout, dry.stdout
    shown = subprocess.run(["make"], cwd=ROOT, capture_output=True, text=True).stdout
    for target in ("help", "reproduce", "test", "studies", "benchmark"):
        assert re.search(rf"^  {target} +\S", shown, re.M), target
