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
    :func:`no_worker_seconds`."""
    from distributed import wait

    from .store import StoreError

    limit = no_worker_seconds()
    pending, done_runs, done_tasks = set(futures), 0, 0
    last_worker = time.monotonic()
    while pending:
        try:
            finished, pending = wait(pending, timeout=min(5.0, limit), return_when="FIRST_COMPLETED")
        except TimeoutError:
            finished = set()
        for future in finished:
            key, runs, _ = future.result()
            done_runs += runs
            done_tasks += 1
            progress(done_runs, total)
            if stored is not None:
                stored(key)
        if client.scheduler_info().get("workers"):
            last_worker = time.monotonic()
        elif pending and time.monotonic() - last_worker > limit:
            raise StoreError(f"--scheduler {scheduler}: no Dask worker connected for {limit:.0f} "
                             f"s; {done_tasks} of {len(futures)} tasks are done and kept in the "
                             "store: start workers and rerun")
