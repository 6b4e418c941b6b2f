"""A command line that never lies: damaged tables refused, outputs checked before any run,
bounds on what fits, one line for every kind of bad input."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from cli_errors import one_line_error
from aql.cli import main

ROOT = Path(__file__).resolve().parents[1]
TINY = "..FG\n.F..\nS...\n"




@pytest.fixture(scope="module")
def table(tmp_path_factory):
    """A small table written by aql run, with its sidecar: 2 algorithms x 3 seeds x 40 episodes."""
    folder = tmp_path_factory.mktemp("run")
    out = folder / "runs.csv"
    assert main(["run", "--algorithm", "ql", "--algorithm", "aql", "--seeds", "0-2", "--episodes",
                 "40", "--out", str(out), "--quiet"]) == 0
    return out


def copy_with(table: Path, folder: Path, text: str, sidecar: bool = True) -> Path:
    path = folder / "copy.csv"
    path.write_text(text)
    if sidecar:
        path.with_suffix(".json").write_text(table.with_suffix(".json").read_text())
    return path


# --- aql summary refuses what it cannot trust ---------------------------------------------------

def test_summary_of_a_good_table(table, capsys):
    assert main(["summary", str(table)]) == 0
    out = capsys.readouterr().out
    assert "Q-learning (ql), 3 seeds" in out and "accelerated Q-learning (aql), 3 seeds" in out


def test_a_table_cut_mid_line_is_refused(table, tmp_path, capsys):
    text = table.read_text()
    path = copy_with(table, tmp_path, text[: len(text) * 2 // 3])
    one_line_error(capsys, main(["summary", str(path)]), "truncated (the last line has no line end)")


def test_a_table_cut_inside_a_number_is_refused(table, tmp_path, capsys):
    """The last greedy length of the last seed, 1000, cut to '1' with the line end kept."""
    lines = table.read_text().splitlines()
    header = lines[0].split(",")
    last = lines[-1].split(",")
    column = header.index("greedy_steps")
    last = last[: column + 1]
    last[column] = last[column][:1]
    path = copy_with(table, tmp_path, "\n".join(lines[:-1] + [",".join(last)]) + "\n")
    code = main(["summary", str(path)])
    # pandas reads the short line with the missing fields empty: a value the table must have is missing
    err = capsys.readouterr().err
    assert code == 2 and err.startswith("aql: error:"), err


def test_a_cut_at_a_line_end_is_caught_by_the_sidecar(table, tmp_path, capsys):
    lines = table.read_text().splitlines(keepends=True)
    path = copy_with(table, tmp_path, "".join(lines[:-40]))  # the last seed loses its episodes
    one_line_error(capsys, main(["summary", str(path)]), "aql: seed 2 is missing (2 of 3 seeds)")


def test_duplicated_seeds_are_refused(table, tmp_path, capsys):
    lines = table.read_text().splitlines(keepends=True)
    path = copy_with(table, tmp_path, "".join(lines + lines[1:41]))
    one_line_error(capsys, main(["summary", str(path)]), "appears more than once")


def test_an_algorithm_missing_against_the_sidecar_is_refused(table, tmp_path, capsys):
    lines = table.read_text().splitlines(keepends=True)
    kept = [lines[0]] + [l for l in lines[1:] if l.startswith("ql,")]
    path = copy_with(table, tmp_path, "".join(kept))
    one_line_error(capsys, main(["summary", str(path)]), "its sidecar says aql, ql")


def test_concatenated_tables_and_non_numbers_are_refused(table, tmp_path, capsys):
    text = table.read_text()
    path = copy_with(table, tmp_path, text + text)
    one_line_error(capsys, main(["summary", str(path)]), "is not a number (two tables pasted together")
    bad = text.replace("\nql,1,7,", "\nql,one,7,", 1)
    path = copy_with(table, tmp_path, bad)
    one_line_error(capsys, main(["summary", str(path)]), "'one' in column seed is not a number")


def test_header_only_and_empty(table, tmp_path, capsys):
    path = copy_with(table, tmp_path, table.read_text().splitlines(keepends=True)[0])
    one_line_error(capsys, main(["summary", str(path)]), "no rows (only a header)")
    path.write_text("")
    one_line_error(capsys, main(["summary", str(path)]), "empty file")


def test_an_impossible_greedy_value_is_refused(table, tmp_path, capsys):
    lines = table.read_text().splitlines(keepends=True)
    header = lines[0].strip().split(",")
    i, j = header.index("greedy_steps"), header.index("greedy_end")
    row = lines[5].strip().split(",")
    row[i], row[j] = "1", "loop"  # a loop recorded with length 1 instead of the cap
    lines[5] = ",".join(row) + "\n"
    path = copy_with(table, tmp_path, "".join(lines))
    one_line_error(capsys, main(["summary", str(path)]), "cannot be (a damaged value?)")


def test_without_a_sidecar_the_assumption_is_said(table, tmp_path, capsys):
    path = copy_with(table, tmp_path, table.read_text(), sidecar=False)
    assert main(["summary", str(path)]) == 0
    err = capsys.readouterr().err
    assert "no sidecar" in err and "assuming the map is fig3_reconstruction.txt" in err


def test_a_parquet_table(tmp_path, capsys):
    out = tmp_path / "runs.parquet"
    assert main(["run", "--algorithm", "ql", "--seeds", "0-1", "--episodes", "30", "--out",
                 str(out), "--quiet"]) == 0
    assert main(["summary", str(out)]) == 0
    out.write_bytes(out.read_bytes()[:300])
    one_line_error(capsys, main(["summary", str(out)]), "not a Parquet table")


# --- aql run checks its outputs before any run --------------------------------------------------

@pytest.mark.parametrize("case, expected", [
    ("parent_is_file", "is a file, not a folder"),
    ("out_is_dir", "is a folder; give a file name"),
    ("sidecar_is_dir", "its sidecar"),
    ("missing_parent", "does not exist"),
    ("bad_suffix", "expected a .csv or .parquet file"),
    ("out_is_map", "is the map file itself"),
    ("episodes_twice", "--episodes and --option episodes=... both given"),
])
def test_run_refuses_bad_outputs_before_computing(case, expected, tmp_path, capsys, monkeypatch):
    import aql.runs.engine

    monkeypatch.setattr(aql.runs.engine, "run_sweep", lambda *a, **k: pytest.fail("it ran"))
    out = tmp_path / "out.csv"
    extra = []
    if case == "parent_is_file":
        (tmp_path / "file").write_text("x")
        out = tmp_path / "file" / "out.csv"
    elif case == "out_is_dir":
        out.mkdir()
    elif case == "sidecar_is_dir":
        out.with_suffix(".json").mkdir()
    elif case == "missing_parent":
        out = tmp_path / "nowhere" / "out.csv"
    elif case == "bad_suffix":
        out = tmp_path / "out.txt"
    elif case == "out_is_map":
        out = tmp_path / "map.csv"
        out.write_text(TINY)
        extra = ["--map", str(out)]
        before = out.read_text()
    elif case == "episodes_twice":
        extra = ["--episodes", "5", "--option", "episodes=7"]
    code = main(["run", "--algorithm", "ql", "--seeds", "0-1", "--out", str(out), *extra])
    one_line_error(capsys, code, expected)
    if case == "out_is_map":
        assert out.read_text() == before


def test_run_refuses_a_read_only_folder(tmp_path, capsys):
    if os.geteuid() == 0:
        pytest.skip("root can write anywhere")
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o500)
    try:
        one_line_error(capsys, main(["run", "--algorithm", "ql", "--seeds", "0", "--out",
                                     str(folder / "x.csv")]), "is not writable")
    finally:
        folder.chmod(0o700)


def test_run_refuses_a_read_only_output_file_even_as_root(tmp_path, capsys, monkeypatch):
    out = tmp_path / "out.csv"
    out.write_text("old\n")
    real = os.access
    monkeypatch.setattr(os, "access", lambda p, mode: False if Path(p) == out else real(p, mode))
    one_line_error(capsys, main(["run", "--algorithm", "ql", "--seeds", "0", "--out", str(out)]),
                   "is read-only")


# --- bounds: what cannot fit is refused, naming the parameter --------------------------------------

def test_a_run_too_large_for_memory_is_refused(tmp_path, capsys):
    code = main(["run", "--algorithm", "ql", "--seeds", "0", "--option", "greedy_cap=100000000000",
                 "--out", str(tmp_path / "x.csv")])
    # refused before any run starts computing, naming the parameter
    line = one_line_error(capsys, code, "greedy_cap=100000000000")
    assert "GiB" in line


def test_run_seeds_refuses_a_table_that_cannot_fit():
    import aql

    with pytest.raises(aql.ConfigError, match="1000000000 seeds x 1 algorithms x 500 episodes would need"):
        aql.run_seeds("ql", range(10**9))


def test_a_greedy_cap_below_the_shortest_path_is_warned_and_reported_as_cap(tmp_path, capsys):
    import warnings

    import aql

    grid = aql.parse_map(TINY, "<tiny>")
    with pytest.warns(UserWarning, match=r"greedy_cap=3 is below the shortest path of <tiny> \(5 actions\)"):
        record = aql.run("ql", 0, aql.Config(episodes=20, greedy_cap=3), grid, tracked_pairs=((1, 1),))
    from aql.learners.protocol import GREEDY_ENDS

    assert {GREEDY_ENDS[e] for e in record.greedy_end} <= {"cap", "loop", "fail"}
    assert "cap" in {GREEDY_ENDS[e] for e in record.greedy_end}
    map_file = tmp_path / "tiny.txt"
    map_file.write_text(TINY)
    out = tmp_path / "t.csv"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert main(["run", "--algorithm", "ql", "--seeds", "0-2", "--map", str(map_file),
                     "--episodes", "20", "--option", "greedy_cap=3", "--out", str(out), "--quiet"]) == 0
    assert main(["summary", str(out)]) == 0
    assert "most common: cap: 3" in capsys.readouterr().out


# --- signals and pipes ------------------------------------------------------------------------------

def test_a_closed_stdout_pipe_is_no_traceback(table):
    result = subprocess.run(f"{sys.executable} -m aql summary {table} | head -c 10", shell=True,
                            capture_output=True, text=True, timeout=120)
    assert "Traceback" not in result.stderr, result.stderr


def test_ctrl_c_while_the_modules_load_is_one_line():
    process = subprocess.Popen([sys.executable, "-m", "aql", "run", "--algorithm", "ql", "--seeds",
                                "0-99", "--out", "/dev/null/x.csv"], stderr=subprocess.PIPE, text=True,
                               env=dict(os.environ, PYTHONPROFILEIMPORTTIME="1"))
    time.sleep(0.15)  # inside the imports (numba, numpy, pandas take longer than this)
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=60)
    lines = [l for l in err.splitlines() if not l.startswith("import time:")]
    assert "Traceback" not in err
    # 2 if the imports had already finished; -SIGINT if the signal came while the interpreter
    # was exiting after the error line (Python then ends by the signal, as a shell expects)
    assert process.returncode in (130, 2, -signal.SIGINT), err
    assert lines and lines[-1].startswith("aql:"), lines
