"""The sweep's tasks on a Dask cluster: ``--scheduler local`` or ``--scheduler tcp://HOST:8786``.

The same :func:`aql.runs.engine.compute_task` runs on the workers, which write
their own partitions into the store (so a remote cluster's workers must see
the store folder at the same path, e.g. on a shared file system); the client
gathers only each task's key and run count. A task lost with its worker is
resubmitted by Dask (``retries``); its partition, written only when whole,
is the same whichever worker computes it.

What a scheduler exposes: anyone who can connect to it can run any Python
code on its workers (tasks are pickled functions), and a client unpickles
what comes back. ``local`` therefore binds its scheduler and workers to
127.0.0.1 only. For a remote cluster give a ``tls://HOST:PORT`` address: the
client then takes its certificates from Dask's own security configuration
(``distributed.comm.tls.ca-file``, ``distributed.comm.tls.client.cert`` and
``.key``, e.g. through ``DASK_DISTRIBUTED__COMM__TLS__CA_FILE``; see
:class:`distributed.security.Security`), and the scheduler must be started
with TLS too (``dask scheduler --tls-ca-file ... --tls-cert ... --tls-key ...``).

With no worker connected for :data:`NO_WORKER_SECONDS` (or
``$AQL_DASK_NO_WORKER_SECONDS``) the sweep stops with one line, keeping every
finished task in the store.
"""

from __future__ import annotations

import os
import time
from pathlib import Path
from urllib.parse import urlsplit

NO_WORKER_SECONDS = 120.0
NO_WORKER_VARIABLE = "AQL_DASK_NO_WORKER_SECONDS"
SCHEMES = ("tcp", "tls")
# A LocalCluster shares the cores its workers compute on with its scheduler, nannies and their
# event loops: without the statistical profiler (a stack sample every 10 ms in each worker) and
# with health checks once a second instead of every 20 ms, that overhead stays small. Diagnostics
# only; what the workers compute is the same.
LOCAL_CLUSTER_CONFIG = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "5s",
    "distributed.worker.memory.monitor-interval": "1s",
}
WORKER_CHECK_SECONDS = 1.0  # how often the client asks the scheduler whether a worker is connected
POLL_SECONDS = 0.02  # the client's sleep while no task has finished


def check_scheduler(address: str) -> None:
    """StoreError (one line) unless ``address`` is ``local`` or ``tcp://HOST:PORT`` /
    ``tls://HOST:PORT``."""
    from .store import StoreError

    if address == "local":
        return
    parts = urlsplit(address)
    try:
        port = parts.port
    except ValueError:
        port = None
    if parts.scheme not in SCHEMES or not parts.hostname or port is None:
        raise StoreError(f"--scheduler {address}: expected 'local' or a Dask scheduler address "
                         "tcp://HOST:PORT (tls://HOST:PORT with TLS)")


def no_worker_seconds() -> float:
    """How long a sweep waits with no Dask worker connected before it stops."""
    value = os.environ.get(NO_WORKER_VARIABLE)
    return float(value) if value else NO_WORKER_SECONDS


def connect(scheduler: str, jobs: int):
    """(client, cluster or None): a LocalCluster on 127.0.0.1 for ``local``, else a client of the
    scheduler at that address (with Dask's configured security for ``tls://``)."""
    from distributed import Client, LocalCluster

    from .store import StoreError

    check_scheduler(scheduler)
    if scheduler == "local":
        import dask

        with dask.config.set(LOCAL_CLUSTER_CONFIG):  # the worker processes take it at their start
            cluster = LocalCluster(n_workers=jobs, threads_per_worker=1, processes=True,
                                   host="127.0.0.1", dashboard_address=None, silence_logs=40)
        return Client(cluster), cluster
    if scheduler.startswith("tls://"):
        check_tls_config(scheduler)
    try:
        return Client(scheduler, timeout="10s"), None
    except (OSError, ValueError, TypeError) as error:
        raise StoreError(f"--scheduler {scheduler}: cannot reach a Dask scheduler there "
                         f"({error.__class__.__name__}: {error})") from None


def check_tls_config(scheduler: str) -> None:
    """StoreError unless Dask's configuration gives the client a CA file, a certificate and a
    key (what a ``tls://`` address needs)."""
    from distributed.security import Security

    from .store import StoreError

    security = Security()
    if not (security.tls_ca_file and security.tls_client_cert and security.tls_client_key):
        raise StoreError(f"--scheduler {scheduler}: TLS needs Dask's security configuration: "
                         "distributed.comm.tls.ca-file, distributed.comm.tls.client.cert and "
                         "distributed.comm.tls.client.key (README, 'Dask')")


def run_dask(tasks, parts: Path, scheduler: str, jobs: int, progress, fingerprint: str,
             retries: int = 3, stored=None) -> None:
    """Compute ``tasks`` ([(key, task)]) on a Dask cluster; see the module docstring.
    ``stored(key)``, in this process, as each task's partition is in place."""
    from .engine import compute_task

    if not tasks:
        return
    client, cluster = connect(scheduler, jobs)
    futures = []
    try:
        futures = [client.submit(compute_task, task, key, str(parts), fingerprint,
                                 key=f"aql-task-{key}", pure=False, retries=retries)
                   for key, task in tasks]
        _gather(client, futures, scheduler, sum(len(t.seeds) for _, t in tasks), progress, stored)
    except BaseException:
        if futures:
            client.cancel(futures, force=True)
        raise
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _gather(client, futures, scheduler: str, total: int, progress, stored=None) -> None:
    """Wait for every future, reporting runs as tasks finish (and ``stored(key)`` as each task's
    partition is in place); StoreError if no worker has been connected for
    :func:`no_worker_seconds`.

    Finished futures come from one ``as_completed`` (each seen once), and the scheduler is asked
    about its workers at most every :data:`WORKER_CHECK_SECONDS`: waiting on the whole pending set
    after every task, and asking after every task, cost the client and the scheduler time that
    grew with the square of the tasks, on the cores the workers compute on."""
    from distributed import as_completed

    from .store import StoreError

    limit = no_worker_seconds()
    check_every = min(WORKER_CHECK_SECONDS, limit / 4)
    finished = as_completed(futures)
    done_runs = done_tasks = 0
    last_worker = last_check = time.monotonic()
    while not finished.is_empty():
        batch = finished.next_batch(block=False)
        for future in batch:
            key, runs, _ = future.result()
            done_runs += runs
            done_tasks += 1
            progress(done_runs, total)
            if stored is not None:
                stored(key)
        now = time.monotonic()
        if now - last_check >= check_every:
            last_check = now
            if client.scheduler_info().get("workers"):
                last_worker = now
            elif now - last_worker > limit:
                raise StoreError(f"--scheduler {scheduler}: no Dask worker connected for {limit:.0f} "
                                 f"s; {done_tasks} of {len(futures)} tasks are done and kept in the "
                                 "store: start workers and rerun")
        if not batch:
            time.sleep(POLL_SECONDS)
