"""The robustness study's LocalCluster: started with SIGINT ignored, closed with every worker process joined.

Two things of the machine must not reach the study's output on a loaded machine:

- the scheduler's HTTP server listens on a free port of the loopback interface, never on Dask's
  default 8787, which another cluster on the machine may hold ("Port 8787 is already in use");
- every worker process is stopped and joined before the study returns. Dask's own
  ``LocalCluster.close()`` gives a worker 4 s (0.8 x its 5 s) to stop, then kills it, and a killed
  process leaves its semaphores to the resource tracker ("There appear to be N leaked semaphore
  objects to clean up at shutdown"); :func:`close_cluster` gives them ``WORKER_STOP_S``, and
  quiets Dask's loggers while it closes (a heartbeat lost to the closing scheduler is expected).
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import signal
import time

__all__ = ["WAIT_IDLE_S", "WORKER_STOP_S", "close_cluster", "local_cluster", "wait_idle"]

#: on Ctrl-C, how long to wait for the LocalCluster's running episodes to end before closing it (s)
WAIT_IDLE_S = 30
#: how long a worker process may take to stop once idle before it is killed (s); an idle worker stops
#: in well under a second, but on a machine with a load of 10 starting the shutdown can take seconds
WORKER_STOP_S = 60


@contextlib.contextmanager
def _sigint_ignored():
    """SIGINT ignored while the worker processes start: they inherit ``SIG_IGN`` (kept through exec, and
    Python then installs no ``KeyboardInterrupt`` handler), so a Ctrl-C, which the terminal sends to the
    whole process group, interrupts this process only, which then closes the cluster cleanly (no
    worker killed mid-message, no leaked semaphores). Limitation: a Ctrl-C during the cluster's start
    itself (a few seconds) is lost; the next one works. Blocking SIGINT with ``pthread_sigmask`` would
    not do: the workers still receive it."""
    try:
        old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:  # not the main thread: signals are not ours to change
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)


def local_cluster(workers: int):
    """``(client, cluster)``: a new LocalCluster of ``workers`` one-thread processes, its HTTP server on
    a free loopback port and no dashboard; on any failure (an interrupt included) what was started is
    closed again."""
    from dask.distributed import Client, LocalCluster

    started = []
    try:
        with _sigint_ignored():
            started.append(LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                        dashboard_address="127.0.0.1:0", scheduler_kwargs={"dashboard": False},
                                        scheduler_port=0, silence_logs=logging.ERROR))
            started.append(Client(started[0]))
    except BaseException:
        for thing in reversed(started):
            thing.close()
        raise
    cluster, client = started
    return client, cluster


def _busy_threads(dask_worker) -> int:
    return len(dask_worker.active_threads)


def wait_idle(client, timeout_s: float = WAIT_IDLE_S) -> None:
    """Wait (at most ``timeout_s``) until no worker runs an episode any more: a cancelled episode still
    runs to its end in its thread, and a worker stopped mid-episode would be killed."""
    t_end = time.monotonic() + timeout_s
    while time.monotonic() < t_end and any(client.run(_busy_threads).values()):
        time.sleep(0.1)


def _dask_loggers() -> list[str]:
    """The names of Dask's loggers in this process (``distributed`` and its children)."""
    return [n for n in ["distributed", *logging.root.manager.loggerDict] if n == "distributed" or n.startswith("distributed.")]


def _shutdown_logs_quiet(dask_worker=None) -> None:
    """Dask's loggers in this process at CRITICAL: a shutdown's lost connections (a heartbeat in flight
    as its scheduler closes, "Failed to communicate with scheduler during heartbeat") are expected
    then, not errors to show. Run in each worker process (``client.run``) and in this one."""
    for name in _dask_loggers():
        logging.getLogger(name).setLevel(logging.CRITICAL)


async def _stop_workers(nannies, timeout_s: float) -> None:
    await asyncio.gather(*(n.close(timeout=timeout_s, reason="robustness-study-closed") for n in nannies),
                         return_exceptions=True)


def close_cluster(client, cluster, timeout_s: float = WORKER_STOP_S) -> None:
    """Stop every worker process of ``cluster`` and join it (each given ``timeout_s`` before it is
    killed), then close ``client`` and ``cluster``."""
    levels = {name: logging.getLogger(name).level for name in _dask_loggers()}
    try:
        with contextlib.suppress(Exception):
            if client is not None:
                client.run(_shutdown_logs_quiet)
        _shutdown_logs_quiet()
        with contextlib.suppress(Exception):
            cluster.sync(_stop_workers, list(cluster.workers.values()), timeout_s)
    finally:
        try:
            if client is not None:
                client.close()
            cluster.close()
        finally:
            for name, level in levels.items():  # this process's loggers as they were
                logging.getLogger(name).setLevel(level)
