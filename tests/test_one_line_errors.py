"""One line and exit code 2, never a traceback: a full disk, a folder that cannot hold files, a
bad scheduler address, a worker with other code, a damaged store layout, SIGTERM while the table
is written, no Dask worker at all; and a bool is not an action."""

from __future__ import annotations

import errno
import os
import shutil
import signal
import subprocess
import time

import pytest
import yaml

from cli_errors import one_line_error
from aql.cli import main

TINY = "..FG\n.F..\nS...\n"




def run_args(out, *extra):
    return ["run", "--algorithm", "ql", "--seeds", "0-3", "--episodes", "10", "--workers", "1",
            "--batch-seeds", "2", "--out", str(out), "--quiet", *extra]


def temporaries(folder):
    return [p for p in folder.rglob("*") if ".tmp" in p.name]


def test_a_full_disk_while_a_partition_is_written(tmp_path, capsys, monkeypatch):
    import pyarrow.parquet as pq

    def full(table, sink, **kwargs):
        sink.write(b"PAR1 half")
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(pq, "write_table", full)
    one_line_error(capsys, main(run_args(tmp_path / "x.csv")), "no space left on the device")
    assert temporaries(tmp_path) == [] and list(tmp_path.iterdir()) == []


class FullDisk:
    """A CSV writer on a disk that is full."""

    def __init__(self, *args, **kwargs):
        pass

    def write_table(self, table):
        raise OSError(errno.ENOSPC, "No space left on device")

    def close(self):
        pass


def test_a_full_disk_while_the_table_is_written(tmp_path, capsys, monkeypatch):
    import pyarrow.csv as pacsv

    real = pacsv.CSVWriter
    monkeypatch.setattr(pacsv, "CSVWriter", FullDisk)
    one_line_error(capsys, main(run_args(tmp_path / "x.csv")), "no space left on the device")
    assert temporaries(tmp_path) == [] and not (tmp_path / "x.csv").exists()
    assert (tmp_path / "x.csv.store").is_dir()  # the finished tasks are kept for the rerun
    monkeypatch.setattr(pacsv, "CSVWriter", real)
    assert main(run_args(tmp_path / "x.csv")) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.csv", "x.json"]


@pytest.mark.parametrize("argv", [
    ["run", "--algorithm", "ql", "--seeds", "0", "--episodes", "5", "--out", "/proc/x.csv"],
    ["maps", "generate", "--count", "1", "--out", "/proc/mg"],
])
def test_a_folder_that_cannot_hold_files_is_one_line(argv, capsys):
    one_line_error(capsys, main(argv), "/proc/")


@pytest.mark.parametrize("address", ["foo", "tcp://127.0.0.1", "http://host:8786", "tcp://:8786"])
def test_a_bad_scheduler_address_is_one_line(address, tmp_path, capsys):
    one_line_error(capsys, main(run_args(tmp_path / "x.csv", "--scheduler", address)),
                   "expected 'local' or a Dask scheduler address tcp://HOST:PORT")
    assert list(tmp_path.iterdir()) == []


def test_a_worker_with_other_code_is_one_line(tmp_path, capsys, monkeypatch):
    import aql.runs.engine as engine

    fingerprints = iter(["the client's"] + ["the worker's"] * 100)
    monkeypatch.setattr(engine, "_code_fingerprint", lambda: next(fingerprints))
    one_line_error(capsys, main(run_args(tmp_path / "x.csv")),
                   "a worker's aql code differs from the client's")


def test_parts_replaced_by_a_file_is_one_line(tmp_path, capsys):
    (tmp_path / "tiny.txt").write_text(TINY)
    spec = tmp_path / "spec.yaml"
    spec.write_text(yaml.safe_dump({"maps": ["tiny.txt"], "algorithms": ["ql"], "seeds": "0-1",
                                    "episodes": 5}))
    store = tmp_path / "store"
    assert main(["sweep", str(spec), "--out", str(store), "--quiet", "--jobs", "1"]) == 0
    shutil.rmtree(store / "parts")
    (store / "parts").write_text("not a folder")
    one_line_error(capsys, main(["sweep", str(spec), "--out", str(store), "--quiet"]),
                   "parts: is not a folder")


def test_sigterm_while_the_table_is_written_is_one_line(tmp_path, capsys, monkeypatch):
    import aql.cli.run as run

    real = run.TableWriter.finish  # the table's last tasks and its rename into place

    def terminated(writer):
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(5)
        return real(writer)

    before = signal.getsignal(signal.SIGTERM)
    monkeypatch.setattr(run.TableWriter, "finish", terminated)
    one_line_error(capsys, main(run_args(tmp_path / "x.csv")), "terminated (SIGTERM)", status=143)
    assert signal.getsignal(signal.SIGTERM) == before  # main puts the handler back
    assert temporaries(tmp_path) == [] and not (tmp_path / "x.csv").exists()


def test_no_dask_worker_for_the_documented_time_is_one_line(tmp_path, capsys, monkeypatch):
    from distributed import LocalCluster

    monkeypatch.setenv("AQL_DASK_NO_WORKER_SECONDS", "3")
    cluster = LocalCluster(n_workers=0, host="127.0.0.1", dashboard_address=None, silence_logs=40)
    try:
        started = time.perf_counter()
        code = main(run_args(tmp_path / "x.csv", "--scheduler", cluster.scheduler_address))
        one_line_error(capsys, code, "no Dask worker connected for 3 s; 0 of 2 tasks are done")
        assert time.perf_counter() - started < 60
    finally:
        cluster.close()


def test_a_local_cluster_listens_on_localhost_only(monkeypatch):
    import distributed

    from aql.runs.distributed import connect

    client, cluster = connect("local", 1)
    try:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        workers = client.scheduler_info()["workers"]
        assert workers and all(address.startswith("tcp://127.0.0.1:") for address in workers)
        # the quieter diagnostics reach the worker processes, and the client's own config is back
        import dask

        from aql.runs.distributed import LOCAL_CLUSTER_CONFIG

        seen = client.run(lambda: {k: dask.config.get(k) for k in LOCAL_CLUSTER_CONFIG})
        assert list(seen.values()) == [LOCAL_CLUSTER_CONFIG]
        assert dask.config.get("distributed.worker.profile.enabled") is True
    finally:
        client.close()
        cluster.close()
    assert distributed  # the module the README's Dask section documents


def test_a_bool_is_not_an_action():
    from aql.world.gym_env import FailGridEnv

    env = FailGridEnv()
    env.reset(seed=0)
    for action in (True, False):
        with pytest.raises(ValueError, match="action must be 0..3"):
            env.step(action)
    env.step(1)


def self_signed(folder):
    """A throwaway certificate for 127.0.0.1 (its own CA), made with openssl."""
    key, cert = folder / "key.pem", folder / "cert.pem"
    subprocess.run(["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", str(key),
                    "-out", str(cert), "-days", "1", "-subj", "/CN=127.0.0.1",
                    "-addext", "subjectAltName=IP:127.0.0.1"], check=True, capture_output=True)
    return str(cert), str(key)


@pytest.mark.skipif(shutil.which("openssl") is None, reason="needs openssl to make a certificate")
def test_a_tls_scheduler_is_reached_with_dasks_security_config(tmp_path, capsys):
    """The README's TLS recipe: a scheduler that requires TLS, and the client's certificates in
    Dask's configuration (distributed.comm.tls.*): the same table as local processes give."""
    import dask
    from distributed import LocalCluster
    from distributed.security import Security

    cert, key = self_signed(tmp_path)
    security = Security(tls_ca_file=cert, tls_scheduler_cert=cert, tls_scheduler_key=key,
                        tls_worker_cert=cert, tls_worker_key=key, tls_client_cert=cert,
                        tls_client_key=key, require_encryption=True)
    cluster = LocalCluster(n_workers=1, threads_per_worker=1, processes=False, protocol="tls://",
                           host="127.0.0.1", security=security, dashboard_address=None,
                           silence_logs=40)
    try:
        assert cluster.scheduler_address.startswith("tls://127.0.0.1:")
        one_line_error(capsys, main(run_args(tmp_path / "no.csv", "--scheduler",
                                             cluster.scheduler_address)),
                       "TLS needs Dask's security configuration")
        plain = cluster.scheduler_address.replace("tls://", "tcp://")
        one_line_error(capsys, main(run_args(tmp_path / "no.csv", "--scheduler", plain)),
                       "cannot reach a Dask scheduler there")
        config = {"distributed.comm.tls.ca-file": cert, "distributed.comm.tls.client.cert": cert,
                  "distributed.comm.tls.client.key": key, "distributed.comm.require-encryption": True}
        with dask.config.set(config):
            assert main(run_args(tmp_path / "tls.csv", "--scheduler", cluster.scheduler_address)) == 0
    finally:
        cluster.close()
    assert main(run_args(tmp_path / "plain.csv")) == 0
    assert (tmp_path / "tls.csv").read_bytes() == (tmp_path / "plain.csv").read_bytes()
