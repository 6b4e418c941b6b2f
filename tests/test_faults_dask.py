"""A Dask scheduler that fails: bad waits in the environment, an address where something else
listens (a bare TCP listener, an HTTP server), a scheduler killed during a sweep. Each ends in one
line and exit code 2 within a bounded time, never a traceback or a hang."""

from __future__ import annotations

import http.server
import json
import os
import re
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pandas as pd
import pytest
import yaml

from cli_errors import one_line_error
from aql.cli import main
from aql.runs import distributed as dask_runs
from aql.runs import engine
from aql.runs.store import StoreError

TINY = "..FG\n.F..\nS...\n"
VARIABLES = (dask_runs.NO_WORKER_VARIABLE, dask_runs.CONNECT_VARIABLE)
BAD_SECONDS = ("abc", "nan", "inf", "-1", "0", "1e300")


def tiny_spec(folder: Path) -> Path:
    (folder / "tiny.txt").write_text(TINY)
    spec = folder / "spec.yaml"
    spec.write_text(yaml.safe_dump({"maps": ["tiny.txt"], "algorithms": ["ql"], "seeds": "0-1",
                                    "episodes": 5}))
    return spec


def sweep_args(spec: Path, store: Path, *extra: str) -> list[str]:
    return ["sweep", str(spec), "--out", str(store), "--quiet", *extra]


# --- the waits in the environment ------------------------------------------------------------------

@pytest.mark.parametrize("value", BAD_SECONDS)
@pytest.mark.parametrize("variable", VARIABLES)
def test_a_bad_wait_is_one_line_before_anything_starts(variable, value, tmp_path, capsys,
                                                       monkeypatch):
    import distributed

    made = []
    monkeypatch.setattr(distributed, "LocalCluster", lambda *a, **k: made.append(1))
    monkeypatch.setenv(variable, value)
    spec = tiny_spec(tmp_path)
    started = time.perf_counter()
    for scheduler in ("local", "tcp://127.0.0.1:1"):
        code = main(sweep_args(spec, tmp_path / "store", "--scheduler", scheduler))
        line = one_line_error(capsys, code, f"{variable}={value!r}: expected a number of seconds > 0")
        assert "\n" not in line
    assert not made  # refused before a LocalCluster is made, or a scheduler contacted
    assert time.perf_counter() - started < 10
    assert sorted(p.name for p in tmp_path.iterdir()) == ["spec.yaml", "tiny.txt"]  # no store


def test_a_bad_wait_is_one_line_for_aql_run_too(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv(dask_runs.NO_WORKER_VARIABLE, "nan")
    code = main(["run", "--algorithm", "ql", "--seeds", "0-3", "--episodes", "10", "--workers",
                 "1", "--batch-seeds", "2", "--out", str(tmp_path / "x.csv"), "--quiet",
                 "--scheduler", "tcp://127.0.0.1:1"])
    one_line_error(capsys, code, "AQL_DASK_NO_WORKER_SECONDS='nan': expected a number of seconds")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("value, expected", [(None, 120.0), ("", 120.0), ("  ", 120.0),
                                             ("2.5", 2.5), (" 3 ", 3.0), ("1e7", 1e7)])
def test_the_no_worker_wait_is_a_number_of_seconds(value, expected, monkeypatch):
    if value is None:
        monkeypatch.delenv(dask_runs.NO_WORKER_VARIABLE, raising=False)
    else:
        monkeypatch.setenv(dask_runs.NO_WORKER_VARIABLE, value)
    assert dask_runs.no_worker_seconds() == expected


def test_the_connect_wait_defaults_to_its_constant(monkeypatch):
    monkeypatch.delenv(dask_runs.CONNECT_VARIABLE, raising=False)
    monkeypatch.setattr(dask_runs, "CONNECT_SECONDS", 4.0)
    assert dask_runs.connect_seconds() == 4.0
    monkeypatch.setenv(dask_runs.CONNECT_VARIABLE, "1e8")
    with pytest.raises(StoreError, match="AQL_DASK_CONNECT_SECONDS='1e8'"):
        dask_runs.connect_seconds()


# --- something else listens at the address ---------------------------------------------------------

class BareListener:
    """A TCP port that accepts connections and never answers (nor closes them)."""

    def __init__(self):
        self.socket = socket.socket()
        self.socket.bind(("127.0.0.1", 0))
        self.socket.listen(16)
        self.port = self.socket.getsockname()[1]
        self.held: list[socket.socket] = []
        threading.Thread(target=self._accept, daemon=True).start()

    def _accept(self):
        while True:
            try:
                connection, _ = self.socket.accept()
            except OSError:  # closed
                return
            self.held.append(connection)

    def close(self):
        self.socket.close()
        for connection in self.held:
            connection.close()


class QuietHandler(http.server.BaseHTTPRequestHandler):
    def log_message(self, *args):  # the server's own log is not the command's stderr
        pass


class HttpListener:
    """An HTTP server: it answers the client's handshake with "400 Bad request", which a Dask
    client waits after for ever."""

    def __init__(self):
        self.server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), QuietHandler)
        self.server.daemon_threads = True
        self.port = self.server.server_address[1]
        threading.Thread(target=self.server.serve_forever, daemon=True).start()

    def close(self):
        self.server.shutdown()
        self.server.server_close()


def io_loops() -> int:
    return sum(1 for thread in threading.enumerate() if thread.name == "IO loop")


@pytest.mark.parametrize("listener, how", [(BareListener, "variable"), (BareListener, "constant"),
                                           (HttpListener, "variable")])
def test_something_else_listening_is_one_line_within_the_wait(listener, how, tmp_path, capsys,
                                                             monkeypatch):
    if how == "variable":
        monkeypatch.setenv(dask_runs.CONNECT_VARIABLE, "1")
    else:
        monkeypatch.delenv(dask_runs.CONNECT_VARIABLE, raising=False)
        monkeypatch.setattr(dask_runs, "CONNECT_SECONDS", 1.0)
    monkeypatch.setenv(dask_runs.NO_WORKER_VARIABLE, "10")
    spec = tiny_spec(tmp_path)
    server = listener()
    address = f"tcp://127.0.0.1:{server.port}"
    loops = io_loops()
    try:
        started = time.perf_counter()
        code = main(sweep_args(spec, tmp_path / "store", "--scheduler", address))
        elapsed = time.perf_counter() - started
    finally:
        server.close()
    one_line_error(capsys, code, f"--scheduler {address}: no Dask scheduler answered within 1 s")
    assert elapsed < 1 + dask_runs.CONNECT_SLACK_SECONDS + 5, elapsed
    assert sorted(p.name for p in tmp_path.iterdir()) == ["spec.yaml", "tiny.txt"]  # no store
    assert io_loops() <= loops  # the client given up on is closed, its event loop stopped


# --- the scheduler is lost during the sweep --------------------------------------------------------

KILLED = {"name": "killed", "maps": ["fig3_reconstruction"], "algorithms": ["ql"],
          "seeds": "0-119", "episodes": 2000, "batch_seeds": 1}  # ~4 s on one worker


def partitions(store: Path) -> list[Path]:
    return list((store / "parts").glob("*/*.parquet"))


def wait_until(condition, seconds: float, what: str):
    deadline = time.monotonic() + seconds
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"{what}: not within {seconds} s")
        time.sleep(0.05)


def stop(process: subprocess.Popen) -> None:
    """SIGKILL the process group this test started (a `dask worker` and its nanny's child)."""
    if process.poll() is None:
        os.killpg(process.pid, signal.SIGKILL)
    process.wait(timeout=30)


def test_a_scheduler_killed_mid_sweep_is_one_line_and_a_rerun_completes(tmp_path, capsys):
    dask = str(Path(sys.executable).parent / "dask")
    spec = tmp_path / "spec.yaml"
    spec.write_text(yaml.safe_dump(KILLED))
    info = tmp_path / "scheduler.json"
    env = {**os.environ, dask_runs.CONNECT_VARIABLE: "3", dask_runs.NO_WORKER_VARIABLE: "20"}
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL, "cwd": tmp_path,
             "env": env, "start_new_session": True}
    scheduler = subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", "0",
                                  "--no-dashboard", "--scheduler-file", str(info)], **quiet)
    worker = sweep = None
    try:
        wait_until(lambda: info.exists() and info.stat().st_size > 0, 30, "the scheduler's file")
        address = json.loads(info.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        worker = subprocess.Popen([dask, "worker", address, "--host", "127.0.0.1", "--nworkers",
                                   "1", "--nthreads", "1", "--no-dashboard", "--local-directory",
                                   str(tmp_path / "dask-worker")], **quiet)
        store = tmp_path / "store"
        sweep = subprocess.Popen([sys.executable, "-m", "aql", "sweep", str(spec), "--out",
                                  str(store), "--quiet", "--scheduler", address],
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                 cwd=tmp_path, env=env)
        wait_until(lambda: partitions(store) or sweep.poll() is not None, 60, "a first partition")
        assert sweep.poll() is None, sweep.communicate()  # still going
        scheduler.send_signal(signal.SIGKILL)
        killed = time.monotonic()
        _, err = sweep.communicate(timeout=60)
        elapsed = time.monotonic() - killed
    finally:
        if sweep is not None and sweep.poll() is None:
            sweep.kill()
            sweep.wait(timeout=30)
        for process in (worker, scheduler):  # the worker, with its nanny's child, stops writing
            if process is not None:
                stop(process)
    sys.stderr.write(err)
    line = one_line_error(capsys, sweep.returncode,
                          f"--scheduler {address}: the Dask scheduler was lost")
    done = re.search(r"; (\d+) of 120 tasks are done and kept in the store: rerun", line)
    assert done and 1 <= int(done.group(1)) <= len(partitions(store)) < 120, line
    assert elapsed < 15, elapsed
    # the rerun, without --scheduler, computes what is missing: the table is a clean run's (each
    # in a process of its own: this one has Dask's threads, and the local workers fork)
    clean = tmp_path / "clean"
    for folder in (store, clean):
        result = subprocess.run([sys.executable, "-m", "aql", *sweep_args(spec, folder, "--jobs",
                                                                          "2")],
                                capture_output=True, text=True, cwd=tmp_path, timeout=120)
        assert result.returncode == 0 and not result.stderr, result.stderr
    pd.testing.assert_frame_equal(engine.load_runs(store), engine.load_runs(clean),
                                  check_exact=True)


# --- _gather on its own: a fake client whose futures were cancelled by a lost scheduler -------------

class FakeFuture:
    def __init__(self, key, error=None):
        self.key, self.error = key, error
        self.status = "cancelled" if error else "finished"

    def result(self, timeout=None):
        assert timeout is not None  # every wait on the scheduler is bounded
        if self.error:
            raise self.error
        return self.key, 2, 0.0


class FakeClient:
    def __init__(self, workers=1, silent=False):
        self.workers, self.silent = workers, silent
        self.scheduler = self

    def identity(self, n_workers=-1):
        return {"n_workers": self.workers}

    def sync(self, func, *args, callback_timeout=None, **kwargs):
        assert callback_timeout is not None
        if self.silent:
            raise TimeoutError(f"timed out after {callback_timeout} s.")
        return func(*args, **kwargs)


class FakeCompleted:
    def __init__(self, futures):
        self.futures = list(futures)

    def is_empty(self):
        return not self.futures

    def next_batch(self, block=True):
        batch, self.futures = self.futures[:1], self.futures[1:]
        return batch


def test_gather_turns_a_lost_scheduler_into_one_store_error(monkeypatch):
    import distributed
    from distributed.client import FutureCancelledError

    monkeypatch.setattr(distributed, "as_completed", FakeCompleted)
    lost = FutureCancelledError(key="aql-task-c", reason="scheduler-connection-lost",
                                msg="Client lost the connection to the scheduler.\nRerun.")
    futures = [FakeFuture("a"), FakeFuture("b"), FakeFuture("aql-task-c", lost), FakeFuture("d")]
    stored = []
    with pytest.raises(StoreError) as raised:
        dask_runs._gather(FakeClient(), futures, "tcp://h:1", 8, lambda d, t: None, stored.append,
                          limit=10, seconds=1)
    message = str(raised.value)
    assert message == ("--scheduler tcp://h:1: the Dask scheduler was lost (scheduler-connection-"
                       "lost); 2 of 4 tasks are done and kept in the store: rerun (once a "
                       "scheduler answers there, or without --scheduler) to compute the rest")
    assert stored == ["a", "b"]


def test_gather_turns_a_silent_scheduler_into_one_store_error(monkeypatch):
    import distributed

    monkeypatch.setattr(distributed, "as_completed", FakeCompleted)
    monkeypatch.setattr(dask_runs, "WORKER_CHECK_SECONDS", 0.0)
    with pytest.raises(StoreError, match=r"was lost \(no answer within 1 s\); 1 of 2 tasks"):
        dask_runs._gather(FakeClient(silent=True), [FakeFuture("a"), FakeFuture("b")],
                          "tcp://h:1", 4, lambda d, t: None, limit=10, seconds=1)
    # the tasks in the store, when more were written than gathered
    with pytest.raises(StoreError, match=r"was lost \(no answer within 1 s\); 2 of 2 tasks"):
        dask_runs._gather(FakeClient(silent=True), [FakeFuture("a"), FakeFuture("b")],
                          "tcp://h:1", 4, lambda d, t: None, limit=10, seconds=1,
                          kept=lambda: 2)


def test_gather_passes_a_tasks_own_error_through(monkeypatch):
    import distributed

    monkeypatch.setattr(distributed, "as_completed", FakeCompleted)
    failed = FakeFuture("a", OSError(28, "No space left on device"))
    failed.status = "error"  # raised on the worker: not a lost scheduler
    with pytest.raises(OSError, match="No space left"):
        dask_runs._gather(FakeClient(), [failed], "tcp://h:1", 2, lambda d, t: None,
                          limit=10, seconds=1)
