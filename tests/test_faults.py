"""Faults a careful user or an attacker meets: signals at any moment, a process killed outright, a
store of another spec, inputs beyond every bound. Each ends in one line and a clean exit code,
leaves nothing half-written, and a rerun of the same command gives the identical table.

The signal trials send SIGINT or SIGTERM at moments drawn from a seeded generator (so a failure
can be replayed), to ``aql run`` computing in its own process (one task, or work below the size
that starts workers) and with worker processes.
"""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from cli_errors import one_line_error
from aql.cli import main

ROOT = Path(__file__).resolve().parents[1]
TINY = "..FG\n.F..\nS...\n"
SEEDS = "0-119"  # about 1.3 s of Q-learning on the reconstruction, in one process
STOP_WITHIN = 2.0  # seconds from the signal to the exit (about 0.2 s measured; slack for CI)


def aql_command(*args: str) -> list[str]:
    return [sys.executable, "-m", "aql", *args]


def run_args(out: Path, *extra: str) -> list[str]:
    return ["run", "--algorithm", "ql", "--seeds", SEEDS, "--out", str(out), "--quiet", *extra]


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> bytes:
    """The table of an uninterrupted run (its bytes)."""
    out = tmp_path_factory.mktemp("reference") / "r.csv"
    subprocess.run(aql_command(*run_args(out, "--workers", "1")), check=True, cwd=ROOT, timeout=300)
    return out.read_bytes()


def debris(folder: Path) -> list[str]:
    """Temporary files left in ``folder`` (and under it)."""
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*") if ".tmp" in p.name)


def signalled(argv: list[str], sig: int, delay: float, cwd: Path):
    """Start the command, send ``sig`` after ``delay`` s; (exit code, stderr, seconds from the
    signal to the exit, or None if it had ended before the signal)."""
    process = subprocess.Popen(argv, cwd=cwd, stderr=subprocess.PIPE, text=True)
    time.sleep(delay)
    sent = time.perf_counter()
    if process.poll() is not None:
        return process.returncode, process.communicate()[1], None
    process.send_signal(sig)
    try:
        err = process.communicate(timeout=30)[1]
    except subprocess.TimeoutExpired:
        process.kill()
        raise AssertionError(f"no exit within 30 s of {signal.Signals(sig).name}")
    return process.returncode, err, time.perf_counter() - sent


TRIALS = random.Random(2008)
SIGNAL_CASES = [
    (name, sig, extra, round(TRIALS.uniform(0.2, 2.4), 2))
    for name, extra in (("one process, tasks of 30", ("--workers", "1", "--batch-seeds", "30")),
                        ("one process, one task", ("--workers", "1", "--batch-seeds", "120")),
                        ("two workers", ("--workers", "2", "--batch-seeds", "15")))
    for sig in (signal.SIGINT, signal.SIGTERM)
]


@pytest.mark.parametrize("name,sig,extra,delay", SIGNAL_CASES,
                         ids=[f"{c[0]}-{signal.Signals(c[1]).name}-{c[3]}s" for c in SIGNAL_CASES])
def test_a_signal_at_any_moment_ends_cleanly_and_a_rerun_gives_the_same_table(
        name, sig, extra, delay, reference, tmp_path):
    out = tmp_path / "r.csv"
    argv = aql_command(*run_args(out, *extra))
    code, err, seconds = signalled(argv, sig, delay, tmp_path)
    if code == 0 and seconds is not None:  # the signal came once the command had finished: named,
        # or, once the process had set it to be ignored as it exits, nothing at all
        assert err.strip().splitlines() in ([f"aql: {signal.Signals(sig).name} came after the "
                                             "command had finished; its output is complete"], []), err
        assert out.read_bytes() == reference
    elif seconds is not None:  # the signal came while it ran
        lines = err.strip().splitlines()
        assert code == (130 if sig == signal.SIGINT else 143), err
        assert len(lines) == 1 and lines[0].startswith("aql: "), err
        assert "Traceback" not in err
        assert seconds < STOP_WITHIN, f"{seconds:.2f} s from the signal to the exit"
        assert not out.exists() or out.with_suffix(".json").exists(), "a table without its sidecar"
    else:
        assert code == 0, err
    assert debris(tmp_path) == []
    subprocess.run(argv, check=True, cwd=tmp_path, timeout=120)
    assert out.read_bytes() == reference
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.csv", "r.json"]


def test_a_signal_during_the_check_of_a_large_map_is_not_lost(tmp_path):
    """The breadth-first check of a 600 x 600 map takes about half a second: a SIGTERM meanwhile
    was once swallowed by a comparison of numpy scalars, and the run went on to exit 0."""
    rows = ["." * 600 for _ in range(600)]
    rows[0] = "." * 599 + "G"
    rows[-1] = "S" + "." * 599
    big = tmp_path / "big.txt"
    big.write_text("\n".join(rows) + "\n")
    argv = aql_command("run", "--algorithm", "ql", "--seeds", "0", "--episodes", "1", "--map",
                       str(big), "--out", str(tmp_path / "b.csv"), "--quiet")
    for delay in (0.7, 1.0):
        code, err, seconds = signalled(argv, signal.SIGTERM, delay, tmp_path)
        assert seconds is not None and code == 143, err
        assert not (tmp_path / "b.csv").exists() and debris(tmp_path) == []


def test_kill_9_leaves_no_debris_after_the_next_run(reference, tmp_path):
    """A run killed outright cannot clean up; the next run of the same command removes what it
    left (the table's temporary file) and finishes the table from the tasks it kept."""
    out = tmp_path / "r.csv"
    argv = aql_command(*run_args(out, "--workers", "1", "--batch-seeds", "30"))
    process = subprocess.Popen(argv, cwd=tmp_path)
    deadline = time.monotonic() + 30
    while not debris(tmp_path) and time.monotonic() < deadline:  # the table is being written
        time.sleep(0.02)
    process.kill()
    process.wait()
    left = debris(tmp_path)
    subprocess.run(argv, check=True, cwd=tmp_path, timeout=120)
    assert debris(tmp_path) == [], f"left by kill -9: {left}"
    assert out.read_bytes() == reference
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.csv", "r.json"]


def test_a_stale_temporary_of_a_killed_run_is_removed_and_a_live_ones_kept(tmp_path):
    from aql.runs.store import remove_stale_temporaries

    out = tmp_path / "r.csv"
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    (tmp_path / f".r.csv.tmp-{dead.pid}").write_text("half")
    (tmp_path / f".r.csv.tmp-{os.getppid()}").write_text("a live process's")
    (tmp_path / ".other.csv.tmp-1").write_text("not this output's")
    assert remove_stale_temporaries(out) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([
        f".r.csv.tmp-{os.getppid()}", ".other.csv.tmp-1"])


# --- a stored table is its own ----------------------------------------------------------------

def a_store(tmp_path: Path, root_seed: int):
    (tmp_path / "tiny.txt").write_text(TINY)
    spec = {"maps": ["tiny.txt"], "algorithms": ["ql"], "seeds": "0-3", "episodes": 5,
            "root_seed": root_seed}
    path = tmp_path / f"root{root_seed}.yaml"
    path.write_text(yaml.safe_dump(spec))
    return path


def tree(folder: Path):
    return sorted((str(p.relative_to(folder)), p.read_bytes() if p.is_file() else b"")
                  for p in folder.rglob("*"))


def test_as_stored_refuses_a_store_of_another_root_seed_and_writes_nothing(tmp_path, capsys):
    store = tmp_path / "S2"
    assert main(["sweep", str(a_store(tmp_path, 99)), "--out", str(store), "--quiet",
                 "--jobs", "1"]) == 0
    before = tree(tmp_path)
    other = a_store(tmp_path, 2008)
    before = tree(tmp_path)
    for extra in ([], ["--table", str(tmp_path / "x.parquet")]):
        one_line_error(capsys, main(["sweep", str(other), "--out", str(store), "--as-stored",
                                     "--quiet", *extra]),
                       "its runs are of root_seed 99, the spec's of 2008")
        assert tree(tmp_path) == before


def test_as_stored_is_a_pure_read_and_needs_no_git(tmp_path, capsys, monkeypatch):
    import aql.provenance

    spec = a_store(tmp_path, 99)
    store = tmp_path / "S"
    assert main(["sweep", str(spec), "--out", str(store), "--quiet", "--jobs", "1"]) == 0
    before = tree(store)
    assert main(["sweep", str(spec), "--out", str(store), "--as-stored", "--quiet"]) == 0
    assert tree(store) == before  # not even DIR/runs.parquet
    monkeypatch.setattr(subprocess, "run", lambda *a, **k: pytest.fail("git was called"))
    table = tmp_path / "t.parquet"
    assert main(["sweep", str(spec), "--out", str(store), "--as-stored", "--quiet",
                 "--table", str(table)]) == 0
    assert tree(store) == before
    sidecar = json.loads(table.with_suffix(".json").read_text())
    manifest = json.loads((store / "manifest.json").read_text())
    assert sidecar["parameters"]["result_code_fingerprint"] == manifest["code"]
    assert sidecar["parameters"]["computed_by_code"] == manifest["code_fingerprint"]
    assert sidecar["code_fingerprint"] == aql.provenance.code_fingerprint()
    assert sidecar["parameters"]["root_seed"] == 99


# --- a sidecar belongs to its table -----------------------------------------------------------

def small_run(out: Path) -> list[str]:
    return ["run", "--algorithm", "ql", "--seeds", "0-1", "--episodes", "5", "--workers", "1",
            "--out", str(out), "--quiet"]


def test_a_parquet_table_never_replaces_the_sidecar_of_a_csv_one(tmp_path, capsys):
    assert main(small_run(tmp_path / "R.csv")) == 0
    before = tree(tmp_path)
    one_line_error(capsys, main(small_run(tmp_path / "R.parquet")),
                   "R.json, which exists and is the sidecar of R.csv")
    assert tree(tmp_path) == before
    assert main(["summary", str(tmp_path / "R.csv")]) == 0


def test_a_users_json_of_the_same_name_is_never_overwritten(tmp_path, capsys):
    (tmp_path / "F.json").write_text('{"mine": true}\n')
    before = tree(tmp_path)
    one_line_error(capsys, main(small_run(tmp_path / "F.csv")), "not a sidecar of aql's")
    assert tree(tmp_path) == before
    spec = a_store(tmp_path, 5)
    before = tree(tmp_path)
    one_line_error(capsys, main(["sweep", str(spec), "--out", str(tmp_path / "S"), "--quiet",
                                 "--table", str(tmp_path / "F.parquet")]), "not a sidecar of aql's")
    assert tree(tmp_path) == before


def test_a_table_rewritten_keeps_its_own_sidecar(tmp_path):
    assert main(small_run(tmp_path / "R.csv")) == 0
    assert main(small_run(tmp_path / "R.csv")) == 0  # its own sidecar: replaced, not refused


# --- bounds on every input --------------------------------------------------------------------

HUGE = str(2**63)


@pytest.mark.parametrize("option,expected", [
    (f"max_steps={HUGE}", "max_steps must be a 64-bit integer"),
    (f"c={HUGE}", "c must be a 64-bit integer"),
    (f"c={2**62}", "c must be below 2**62"),
    (f"greedy_rollouts={HUGE}", "greedy_rollouts must be a 64-bit integer"),
    (f"greedy_rollouts={2**62}", "episodes x greedy_rollouts must be below 2**63"),
    (f"greedy_cap={HUGE}", "greedy_cap must be a 64-bit integer"),
    (f"episodes=-{HUGE}1", "episodes must be a 64-bit integer"),
    ("c=1000000000000", "c=1000000000000"),  # its trace would not fit in memory
])
def test_an_integer_beyond_its_type_is_one_line_naming_the_option(option, expected, tmp_path, capsys):
    out = tmp_path / "o.csv"
    one_line_error(capsys, main(["run", "--algorithm", "aql", "--seeds", "0", "--option", option,
                                 "--out", str(out), "--quiet"]), expected)
    assert list(tmp_path.iterdir()) == []


def test_an_integer_beyond_its_type_in_a_spec_is_one_line(tmp_path, capsys):
    (tmp_path / "tiny.txt").write_text(TINY)
    spec = tmp_path / "s.yaml"
    spec.write_text(f"maps: [tiny.txt]\nalgorithms: [aql]\nseeds: 0\noptions: {{max_steps: {HUGE}}}\n")
    one_line_error(capsys, main(["sweep", str(spec), "--out", str(tmp_path / "S")]),
                   "max_steps must be a 64-bit integer")
    assert not (tmp_path / "S").exists()


@pytest.mark.parametrize("text", [
    "maps: " + "[" * 5000 + "]" * 5000 + "\n",
    "maps: " + "[" * 40 + "]" * 40 + "\nalgorithms: [ql]\nseeds: 0\n",
    "a:\n" + "".join("  " * i + "k:\n" for i in range(1, 300)),
])
def test_a_spec_nested_too_deeply_is_one_line(text, tmp_path, capsys):
    spec = tmp_path / "deep.yaml"
    spec.write_text(text)
    one_line_error(capsys, main(["sweep", str(spec), "--out", str(tmp_path / "S")]),
                   "nested more deeply than a spec can be")
    assert not (tmp_path / "S").exists()


def test_a_spec_too_large_is_refused_before_it_is_parsed(tmp_path, capsys):
    spec = tmp_path / "big.yaml"
    spec.write_text("description: " + "x" * (2**20) + "\n")
    one_line_error(capsys, main(["sweep", str(spec), "--out", str(tmp_path / "S")]),
                   "larger than 1 MiB")


@pytest.fixture()
def fifo(tmp_path):
    path = tmp_path / "fifo"
    os.mkfifo(path)
    return path


@pytest.mark.parametrize("where", ["/dev/zero", "fifo", "folder"])
def test_a_file_of_no_regular_kind_is_refused_before_it_is_read(where, fifo, tmp_path, capsys):
    """/dev/zero would be read forever, a FIFO blocks the read: both are refused first."""
    path = {"/dev/zero": Path("/dev/zero"), "fifo": fifo, "folder": tmp_path}[where]
    one_line_error(capsys, main(["sweep", str(path), "--out", str(tmp_path / "S")]),
                   "sweep spec" if where != "folder" else "folder")
    one_line_error(capsys, main(["run", "--algorithm", "ql", "--seeds", "0", "--map", str(path),
                                 "--out", str(tmp_path / "z.csv"), "--quiet"]), "map file")
    (tmp_path / "s.yaml").write_text(yaml.safe_dump({"maps": [{"glob": "fif*"}],
                                                     "algorithms": ["ql"], "seeds": 0}))
    if where == "fifo":
        one_line_error(capsys, main(["sweep", str(tmp_path / "s.yaml"), "--out",
                                     str(tmp_path / "S")]), "not a regular file")
    assert not (tmp_path / "S").exists() and not (tmp_path / "z.csv").exists()


def test_a_map_too_large_is_refused_before_it_is_read(tmp_path, capsys, monkeypatch):
    import aql.world.grid as grid

    monkeypatch.setattr(grid, "MAP_FILE_LIMIT", 2**20)
    big = tmp_path / "big.txt"
    big.write_text(("." * 1023 + "\n") * 1100)
    one_line_error(capsys, main(["run", "--algorithm", "ql", "--seeds", "0", "--map", str(big),
                                 "--out", str(tmp_path / "z.csv"), "--quiet"]), "larger than 1 MiB")


def test_a_signal_once_the_command_has_finished_stops_nothing_and_is_named(tmp_path):
    """A Ctrl-C that comes as a finished command exits: exit 0 and one line, not a -2 death.
    (Sent to the process: another thread may take it, as OpenBLAS's would.)"""
    script = ("import os, signal, sys, aql.cli as cli\n"
              "finished = cli._finished\n"
              "def finished_then_signalled(code, finishing):\n"
              "    code = finished(code, finishing)\n"
              "    os.kill(os.getpid(), signal.SIGINT)\n"
              "    return code\n"
              "cli._finished = finished_then_signalled\n"
              "sys.argv[1:] = ['run', '--algorithm', 'ql', '--seeds', '0', '--episodes', '2',\n"
              "                '--out', 'x.csv', '--quiet']\n"
              "sys.exit(cli.main())\n")
    done = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stderr.splitlines() == ["aql: SIGINT came after the command had finished; its "
                                        "output is complete"]
    assert (tmp_path / "x.csv").exists() and (tmp_path / "x.json").exists()
