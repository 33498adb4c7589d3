"""Where the runs are processed: in this process, a local pool, or a dask cluster.

:func:`execute` yields the :class:`~trispec.pipeline.results.RunResult` of every task
as it finishes; :func:`mapper` gives an ordered ``map(func, tasks)`` over the same
resources for other per-curve work (the rheology fits).
"""

from __future__ import annotations

import contextlib
import signal
from concurrent.futures import ProcessPoolExecutor

from .run import process_run


def _ignore_sigint() -> None:
    """Pool worker initializer: Ctrl-C goes to the whole process group of a terminal;
    only the parent handles it (one message, exit 130), the workers are stopped by it
    instead of each printing its own traceback."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _worker_init(workers: int) -> None:
    """Pool worker initializer: SIGINT ignored (:func:`_ignore_sigint`), and Arrow's CPU
    thread pool cut to this worker's share of the cores.

    Arrow's CSV reader parses on every core by default; with ``workers`` processes each
    doing that, the threads of all of them contend for the same cores (measured on the
    2-core machine over one recorded hour with 2 workers, alternating 4 times: 4.9 s
    wall and 6.1 s worker CPU with the cap, 6.1 s and 6.4 s without).
    """
    _ignore_sigint()
    import os

    import pyarrow as pa

    pa.set_cpu_count(max(1, (os.cpu_count() or 1) // max(1, workers)))


def _preload() -> None:
    """Import, before the workers are forked, the modules a run imports on first use
    (pyproj for the WGS84 positions of the cycles, with the ``ssl``, ``http`` and
    ``certifi`` modules it pulls in; Arrow's pandas bridge), so that no worker pays for
    them in its first run (measured: a first run in a fresh process took 1.4-1.6 s
    against 0.9-1.0 s for the next ones, and as long as they with these imported).
    Only modules: no PROJ context or transformer is made in the parent and inherited
    across ``fork``.
    """
    with contextlib.suppress(ImportError):
        import pyarrow.pandas_compat  # noqa: F401
        import pyproj  # noqa: F401


@contextlib.contextmanager
def _pool(workers: int):
    """A process pool whose workers ignore SIGINT and that is torn down at once when the
    caller is interrupted or fails (no waiting for the runs still in the workers)."""
    _preload()
    pool = ProcessPoolExecutor(max_workers=workers, initializer=_worker_init,
                               initargs=(workers,))
    try:
        yield pool
    except BaseException:
        procs = list((getattr(pool, "_processes", None) or {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        for proc in procs:  # the runs in progress are redone by the next invocation
            with contextlib.suppress(Exception):
                proc.terminate()
        raise
    else:
        pool.shutdown(wait=True)


def execute(tasks, workers: int, scheduler: str | None):
    """Yield RunResults of ``tasks`` as they finish: here, on a local process pool, or
    on a dask.distributed cluster (``scheduler`` address).
    """
    if scheduler:
        try:
            from dask.distributed import Client, as_completed
        except ImportError as exc:  # pragma: no cover - dask is a declared dependency
            raise RuntimeError("--scheduler needs dask.distributed: pip install "
                               "'trispec-process[scale]'") from exc
        client = scheduler if hasattr(scheduler, "submit") else Client(scheduler)
        try:
            futures = [client.submit(process_run, *t, pure=False) for t in tasks]
            for fut in as_completed(futures):
                yield fut.result()
        finally:
            if client is not scheduler:
                client.close()
    elif workers > 1 and len(tasks) > 1:
        from concurrent.futures import as_completed as cf_completed

        with _pool(workers) as pool:
            futs = [pool.submit(process_run, *t) for t in tasks]
            for fut in cf_completed(futs):
                yield fut.result()
    else:
        for t in tasks:
            yield process_run(*t)


@contextlib.contextmanager
def mapper(workers: int, scheduler):
    """A ``map(func, tasks)`` over the run executor's resources: here, a local
    process pool, or a dask.distributed cluster (results in task order).

    The map function carries ``workers``, the number of processes the tasks are spread
    over (the rheology stage deals its curves into a multiple of it); None here.
    """
    if scheduler:
        from dask.distributed import Client

        client = scheduler if hasattr(scheduler, "submit") else Client(scheduler)
        def cmap(func, tasks):
            return client.gather(client.map(func, list(tasks), pure=False))

        # how many workers the tasks are spread over (callers size their parts by it)
        cmap.workers = max(1, len(client.scheduler_info().get("workers", {})))
        try:
            yield cmap
        finally:
            if client is not scheduler:
                client.close()
    elif workers > 1:
        with _pool(workers) as pool:
            def pmap(func, tasks):
                tasks = list(tasks)
                return list(pool.map(func, tasks,
                                     chunksize=max(1, len(tasks) // (4 * workers))))
            pmap.workers = workers   # callers size their parts by it
            yield pmap
    else:
        yield None


