"""Independent co-simulations on Dask: a local cluster of worker processes, or a running one."""

from __future__ import annotations

import contextlib
import os
import shutil
from typing import Iterator


@contextlib.contextmanager
def dask_client(workers: int | None = None, scheduler: str | None = None) -> Iterator[object]:
    """A ``dask.distributed.Client``: of the cluster at ``scheduler`` if given, else of a local
    cluster of ``workers`` single-threaded processes (default one per core), closed afterwards.

    A local cluster keeps its scratch files, and its workers their temporary folders (the FMUs
    they unzip), in a temporary folder of this process, removed afterwards (or by the next command
    if this one is killed); its workers ignore SIGINT: a Ctrl-C stops this process, which closes them.

    Parameters
    ----------
    workers : int, optional
        Worker processes of a local cluster (default ``os.cpu_count()``); ignored with ``scheduler``.
    scheduler : str, optional
        The address of a running scheduler (``tcp://host:8786``) to connect to instead.

    Yields
    ------
    dask.distributed.Client
        Closed, with its local cluster and scratch folder, when the ``with`` block ends.
    """
    import dask
    from dask.distributed import Client, LocalCluster

    from .interrupt import ignored_in_children
    from .output import temporary_folder

    scratch = None
    if scheduler:
        client, cluster = Client(scheduler), None
    else:
        workers = workers or os.cpu_count() or 1
        scratch = temporary_folder("dask")
        try:
            with ignored_in_children(), dask.config.set({"temporary-directory": str(scratch)}):
                cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                       dashboard_address=None, local_directory=str(scratch),
                                       env={"TMPDIR": str(scratch)})
            client = Client(cluster)
        except BaseException:
            shutil.rmtree(scratch, ignore_errors=True)
            raise
    try:
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
        if scratch is not None:
            shutil.rmtree(scratch, ignore_errors=True)
