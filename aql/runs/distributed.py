"""The sweep's tasks on a Dask cluster: ``--scheduler local`` or ``--scheduler tcp://HOST:8786``.

The same :func:`aql.runs.engine.compute_task` runs on the workers, which write
their own partitions into the store (so a remote cluster's workers must see
the store folder at the same path, e.g. on a shared file system); the client
gathers only each task's key and run count. A task lost with its worker is
resubmitted by Dask (``retries``); its partition, written only when whole,
is the same whichever worker computes it.
"""

from __future__ import annotations

from pathlib import Path


def run_dask(tasks, parts: Path, scheduler: str, jobs: int, progress, fingerprint: str,
             retries: int = 3, stored=None) -> None:
    """Compute ``tasks`` ([(key, task)]) on a Dask cluster; see the module docstring.
    ``stored(key)``, in this process, as each task's partition is in place."""
    from distributed import Client, LocalCluster, as_completed

    from .engine import compute_task

    if not tasks:
        return
    total = sum(len(t.seeds) for _, t in tasks)
    cluster = None
    if scheduler == "local":
        cluster = LocalCluster(n_workers=jobs, threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=40)
        client = Client(cluster)
    else:
        try:
            client = Client(scheduler, timeout="10s")
        except OSError as error:
            from .store import StoreError

            raise StoreError(f"--scheduler {scheduler}: cannot reach a Dask scheduler there "
                             f"({error})") from None
    futures = []
    try:
        futures = [client.submit(compute_task, task, key, str(parts), fingerprint,
                                 key=f"aql-task-{key}", pure=False, retries=retries)
                   for key, task in tasks]
        done = 0
        for future in as_completed(futures):
            key, runs, _ = future.result()
            done += runs
            progress(done, total)
            if stored is not None:
                stored(key)
    except BaseException:
        if futures:
            client.cancel(futures, force=True)
        raise
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
