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

Every wait on a scheduler at an address is bounded by :data:`CONNECT_SECONDS` (or
``$AQL_DASK_CONNECT_SECONDS``; connecting gets :data:`CONNECT_SLACK_SECONDS` more):
connecting, the handshake included (distributed's own
``Client(address, timeout=...)`` bounds the TCP connection but not the handshake that
follows it, so an address where something else listens, an HTTP server say, would hang
the client for ever; ``distributed.comm.timeouts.tcp`` does not help, the peer's kernel
answers its keep-alives), each question to the scheduler, each result fetched, and
closing. A scheduler that does not answer in time, or that is lost during the sweep
(killed, its machine gone), stops the sweep with one line saying how many tasks are
done and kept in the store; a rerun computes only the rest. Both variables are read,
and refused unless they are a number of seconds > 0 (and at most :data:`MAX_SECONDS`),
before anything is started.
"""

from __future__ import annotations

import logging
import math
import os
import time
from contextlib import contextmanager, nullcontext
from functools import lru_cache
from pathlib import Path
from urllib.parse import urlsplit

NO_WORKER_SECONDS = 120.0
NO_WORKER_VARIABLE = "AQL_DASK_NO_WORKER_SECONDS"
CONNECT_SECONDS = 10.0  # the longest wait for a scheduler: connecting, each question, closing
CONNECT_VARIABLE = "AQL_DASK_CONNECT_SECONDS"
CONNECT_SLACK_SECONDS = 2.0  # given to distributed's own connection timeout before ours, so that
#                              a refused connection is reported as such ("cannot reach")
MAX_SECONDS = 10_000_000.0  # ~116 days; far longer waits would overflow threading's timeouts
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
    ``tls://HOST:PORT``, and the waits set by ``$AQL_DASK_NO_WORKER_SECONDS`` and
    ``$AQL_DASK_CONNECT_SECONDS`` are numbers of seconds (what the sweep checks before it
    makes or starts anything)."""
    from .store import StoreError

    no_worker_seconds()
    connect_seconds()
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


def seconds_from(variable: str, default: float) -> float:
    """The seconds ``$variable`` gives (unset or empty: ``default``); StoreError (one line naming
    the variable) unless it is a finite number > 0 and at most :data:`MAX_SECONDS`."""
    from .store import StoreError

    value = os.environ.get(variable, "")
    if not value.strip():
        return default
    try:
        seconds = float(value)
    except ValueError:
        seconds = math.nan
    if not (math.isfinite(seconds) and 0 < seconds <= MAX_SECONDS):
        raise StoreError(f"{variable}={value!r}: expected a number of seconds > 0 and at most "
                         f"{MAX_SECONDS:,.0f} (unset or empty: {default:g})")
    return seconds


def no_worker_seconds() -> float:
    """How long a sweep waits with no Dask worker connected before it stops."""
    return seconds_from(NO_WORKER_VARIABLE, NO_WORKER_SECONDS)


def connect_seconds() -> float:
    """How long the client waits for the scheduler: to connect, to answer, to close."""
    return seconds_from(CONNECT_VARIABLE, CONNECT_SECONDS)


@lru_cache(maxsize=None)
def _bounded_client_class():
    """distributed's Client, but its start (connecting, the handshake, registering) gives up
    after its ``timeout`` + :data:`CONNECT_SLACK_SECONDS` with TimeoutError, and then closes what
    it opened. Client bounds the TCP connection by its ``timeout`` but waits for the handshake's
    answer for ever; its ``sync`` cancels the start once its ``callback_timeout`` is over."""
    from contextlib import suppress

    from distributed import Client

    class BoundedClient(Client):
        def start(self, **kwargs):
            timeout = kwargs.get("timeout") or CONNECT_SECONDS
            try:
                super().start(callback_timeout=timeout + CONNECT_SLACK_SECONDS, **kwargs)
            except BaseException:
                with suppress(Exception):  # best effort: the start's own error is what counts
                    self.close(timeout=timeout)
                raise

    return BoundedClient


def connect(scheduler: str, jobs: int, seconds: float | None = None):
    """(client, cluster or None): a LocalCluster on 127.0.0.1 for ``local``, else a client of the
    scheduler at that address (with Dask's configured security for ``tls://``), connected within
    ``seconds`` (default :func:`connect_seconds`) or StoreError."""
    from distributed import Client, LocalCluster

    from .store import StoreError

    check_scheduler(scheduler)
    seconds = connect_seconds() if seconds is None else seconds
    if scheduler == "local":
        import dask

        with dask.config.set(LOCAL_CLUSTER_CONFIG):  # the worker processes take it at their start
            cluster = LocalCluster(n_workers=jobs, threads_per_worker=1, processes=True,
                                   host="127.0.0.1", dashboard_address=None, silence_logs=40)
        return Client(cluster), cluster
    if scheduler.startswith("tls://"):
        check_tls_config(scheduler)
    try:
        return _bounded_client_class()(scheduler, timeout=seconds), None
    except TimeoutError:  # our bound or one of distributed's own (an OSError too)
        raise StoreError(no_answer(scheduler, seconds)) from None
    except (OSError, ValueError, TypeError) as error:
        detail = (str(error).strip().splitlines() or [""])[0]
        raise StoreError(f"--scheduler {scheduler}: cannot reach a Dask scheduler there "
                         f"({error.__class__.__name__}: {detail})") from None


def no_answer(scheduler: str, seconds: float) -> str:
    return (f"--scheduler {scheduler}: no Dask scheduler answered within {seconds:g} s (is "
            f"something else listening there? ${CONNECT_VARIABLE} sets the wait)")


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


@contextmanager
def _quiet_client_logs():
    """distributed's own log lines (``Failed to reconnect to scheduler ...`` once a scheduler is
    lost, say) kept off stderr: the sweep's one line says what happened."""
    from distributed.utils import silence_logging_cmgr

    with silence_logging_cmgr(logging.CRITICAL + 1):
        yield


def run_dask(tasks, parts: Path, scheduler: str, jobs: int, progress, fingerprint: str,
             compute_task, is_done, retries: int = 3, stored=None) -> None:
    """Compute ``tasks`` ([(key, task)]) on a Dask cluster; see the module docstring.
    ``compute_task(task, key, parts, fingerprint)`` runs on a worker and stores the task's
    partition; ``is_done(parts, key, task)`` says whether it is in place (the engine's two);
    ``stored(key)``, in this process, as each task's partition is in place."""
    check_scheduler(scheduler)  # the address and both waits, refused before anything starts
    limit, seconds = no_worker_seconds(), connect_seconds()
    if not tasks:
        return

    def kept() -> int:  # the tasks whose partitions are in the store (the workers write them)
        try:
            return sum(1 for key, task in tasks if is_done(parts, key, task))
        except OSError:  # a store that cannot be read now: say none rather than fail
            return 0

    with nullcontext() if scheduler == "local" else _quiet_client_logs():
        client, cluster = connect(scheduler, jobs, seconds)
        futures = []
        try:
            try:
                futures = [client.submit(compute_task, task, key, str(parts), fingerprint,
                                         key=f"aql-task-{key}", pure=False, retries=retries)
                           for key, task in tasks]
            except lost_exceptions() as error:  # the scheduler went away as the tasks were sent
                raise scheduler_lost(scheduler, kept(), len(tasks), error, seconds) from None
            _gather(client, futures, scheduler, sum(len(t.seeds) for _, t in tasks), progress,
                    stored, limit=limit, seconds=seconds, kept=kept)
        except BaseException:
            if futures and client.status == "running":  # a lost scheduler has nothing to cancel
                from contextlib import suppress

                with suppress(*lost_exceptions()):
                    client.cancel(futures, force=True)
            raise
        finally:
            _close(client, cluster, seconds)


def _close(client, cluster, seconds: float) -> None:
    """Close the client within ``seconds`` (a lost scheduler does not answer: closing is best
    effort then), and the LocalCluster if any."""
    from contextlib import suppress

    with suppress(*lost_exceptions()):
        client.close(timeout=seconds)
    if cluster is not None:
        cluster.close()


@lru_cache(maxsize=None)
def lost_exceptions() -> tuple[type[Exception], ...]:
    """What distributed raises on the client's side for a scheduler that is gone or does not
    answer: its futures cancelled (reason ``scheduler-connection-lost``), the client closed once
    its reconnection failed, the connection closed (CommClosedError, an OSError), a connection
    refused or a wait over (TimeoutError, an OSError too)."""
    from distributed.client import ClosedClientError, FutureCancelledError
    from distributed.comm import CommClosedError

    return (FutureCancelledError, ClosedClientError, CommClosedError, OSError)


def scheduler_lost(scheduler: str, done: int, total: int, error: Exception, seconds: float):
    """The StoreError (one line) for a scheduler lost, or silent for ``seconds``, once ``done``
    of ``total`` tasks are in the store: how many, and to rerun."""
    from distributed.client import ClosedClientError, FutureCancelledError
    from distributed.comm import CommClosedError

    from .store import StoreError

    reason = getattr(error, "reason", None)
    detail = (str(error).strip().splitlines() or [""])[0]
    if isinstance(error, FutureCancelledError) and reason != "scheduler-connection-lost":
        what = f"the Dask scheduler cancelled the task {error.key} ({reason or 'no reason given'})"
    else:
        if isinstance(error, FutureCancelledError):
            why = reason
        elif isinstance(error, TimeoutError):
            why = f"no answer within {seconds:g} s"
        elif isinstance(error, CommClosedError):
            why = "the connection to it closed"
        elif isinstance(error, ClosedClientError):
            why = "the client could not reconnect"
        else:
            why = f"{error.__class__.__name__}: {detail}" if detail else error.__class__.__name__
        what = f"the Dask scheduler was lost ({why})"
    return StoreError(f"--scheduler {scheduler}: {what}; {done} of {total} tasks are done and "
                      "kept in the store: rerun (once a scheduler answers there, or without "
                      "--scheduler) to compute the rest")


def connected_workers(client, seconds: float) -> int:
    """How many workers the scheduler has, asked within ``seconds`` (TimeoutError after them):
    ``Client.scheduler_info`` waits for ever, and answers from its cache once the scheduler is
    gone."""
    info = client.sync(client.scheduler.identity, n_workers=0, callback_timeout=seconds)
    return info["n_workers"]


def _gather(client, futures, scheduler: str, total: int, progress, stored=None,
            limit: float | None = None, seconds: float | None = None, kept=None) -> None:
    """Wait for every future, reporting runs as tasks finish (and ``stored(key)`` as each task's
    partition is in place); StoreError if no worker has been connected for ``limit`` s (default
    :func:`no_worker_seconds`), or if the scheduler is lost or does not answer within
    ``seconds`` (default :func:`connect_seconds`), saying how many tasks are in the store
    (``kept()``, else those gathered). A task's own error is raised as it is.

    Finished futures come from one ``as_completed`` (each seen once), and the scheduler is asked
    about its workers at most every :data:`WORKER_CHECK_SECONDS`: waiting on the whole pending set
    after every task, and asking after every task, cost the client and the scheduler time that
    grew with the square of the tasks, on the cores the workers compute on."""
    from distributed import as_completed

    from .store import StoreError

    limit = no_worker_seconds() if limit is None else limit
    seconds = connect_seconds() if seconds is None else seconds
    lost = lost_exceptions()
    check_every = min(WORKER_CHECK_SECONDS, limit / 4)
    finished = as_completed(futures)
    done_runs = done_tasks = 0

    def in_store() -> int:  # workers may have written more partitions than were gathered
        return max(done_tasks, kept()) if kept is not None else done_tasks

    last_worker = last_check = time.monotonic()
    while not finished.is_empty():
        batch = finished.next_batch(block=False)
        for future in batch:
            if future.status == "error":  # the task's own exception (an OSError on a worker, say)
                future.result(timeout=seconds)
            try:
                key, runs, _ = future.result(timeout=seconds)  # fetched through the scheduler
            except lost as error:
                raise scheduler_lost(scheduler, in_store(), len(futures), error, seconds) from None
            done_runs += runs
            done_tasks += 1
            progress(done_runs, total)
            if stored is not None:
                stored(key)
        now = time.monotonic()
        if now - last_check >= check_every:
            last_check = now
            try:
                workers = connected_workers(client, seconds)
            except lost as error:
                raise scheduler_lost(scheduler, in_store(), len(futures), error, seconds) from None
            if workers:
                last_worker = now
            elif now - last_worker > limit:
                raise StoreError(f"--scheduler {scheduler}: no Dask worker connected for "
                                 f"{limit:g} s; {in_store()} of {len(futures)} tasks are done and "
                                 "kept in the store: start workers and rerun")
        if not batch:
            time.sleep(POLL_SECONDS)
