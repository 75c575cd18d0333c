"""Parallel runs on Dask distributed: one picklable function over many small payloads.

pydrake diagrams do not pickle, and Drake does not run Python systems in
parallel threads, so a parameter study runs in worker *processes*, each of
which builds its own diagram from a small picklable payload (a scenario as
YAML text or a dict, a scenario name and a duration). :class:`Engine` is the
one place in the project that starts or connects to those processes:

- ``Engine()`` (the default) starts a Dask ``LocalCluster`` on this machine:
  ``workers`` worker processes (default: as many as cores), one thread each,
  no dashboard, quiet logs. The worker processes are started with SIGINT
  ignored, so that a Ctrl-C in the terminal reaches only this process, which
  then cancels what is pending and closes the cluster (the processes end with
  it; none is left behind).
- ``Engine(scheduler="tcp://HOST:PORT")`` connects to an existing Dask
  cluster (``dask scheduler`` and ``dask worker``, or dask-jobqueue on SLURM;
  see docs/sweep.md). Its workers must be able to import this project (the
  same environment). Closing the engine closes the connection, never the
  cluster.

:meth:`Engine.map_unordered` submits ``function(payload)`` for every payload
and yields a :class:`TaskResult` per payload *as each finishes*. A function
that raises, or a worker process that dies under it, gives a TaskResult with
``error`` set, never an exception of the iteration. When the iteration stops
early (the caller breaks out, an exception such as KeyboardInterrupt is
raised into it, or the generator is closed) the pending tasks are cancelled;
results already yielded are the caller's. A task already running on a worker
of an *external* cluster finishes there and its result is dropped (Dask cannot
stop a running Python function); on a LocalCluster its process is ended when
the engine closes.

Usage::

    from diagrams.engine import Engine

    with Engine(workers=2) as engine:
        for result in engine.map_unordered(run_one, payloads):
            print(result.index, result.error or result.value)

``function`` must be importable by the workers (a module-level function of
an installed package, or defined in the ``__main__`` script, which Dask
pickles by value); payloads and results must pickle.
"""

from __future__ import annotations

import contextlib
import logging
import os
import signal
import threading
import time
import traceback
import uuid
from dataclasses import dataclass
from typing import Any, Callable, Iterable, Iterator

__all__ = ["Engine", "EngineError", "TaskResult", "default_worker_count", "task_error_text"]


POLL_PERIOD_S = 0.2
"""How often :meth:`Engine.map_unordered` calls its ``poll`` while it waits [s]."""


def _completed(completed, count: int, poll: Callable[[], None] | None) -> Iterator:
    """The first ``count`` futures of a distributed ``as_completed``, calling ``poll`` while waiting."""
    for _ in range(count):
        if poll is not None:
            poll()
            while not completed.has_ready():
                time.sleep(POLL_PERIOD_S)
                poll()
        yield next(completed)


class EngineError(RuntimeError):
    """The engine cannot start (no scheduler at the address, no worker joined)."""


@dataclass
class TaskResult:
    """One finished task of :meth:`Engine.map_unordered`."""

    # Position of the payload in the iterable given to map_unordered.
    index: int
    # The payload itself (as given).
    payload: Any
    # What the function returned; None when it raised.
    value: Any
    # "" when the function returned; otherwise one line: the exception type
    # and message ("KilledWorker: ..." when the worker process died).
    error: str
    # The last lines of the traceback when the function raised ("" otherwise).
    traceback: str
    # Wall time of the function call inside the worker [s] (None when the
    # function did not return: raised, or the worker died).
    run_s: float | None
    # Wall time from submission to this result arriving here [s]: includes
    # waiting for a free worker.
    turnaround_s: float
    # Worker that ran it: "host:pid" (None when unknown).
    worker: str | None


def default_worker_count() -> int:
    """Worker processes of a default LocalCluster: the cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


def task_error_text(error: BaseException) -> str:
    """One line naming an exception: ``Type: first line of the message``."""
    text = str(error).strip()
    first = text.splitlines()[0] if text else ""
    return f"{type(error).__name__}: {first}" if first else type(error).__name__


def _timed_call(function: Callable, payload: Any) -> dict:
    """Runs in the worker: the call, its wall time and where it ran.

    An exception of the function is caught here and returned as text (with
    the traceback's last lines), so that a failed run reaches the caller as a
    result and the worker's log stays quiet.
    """
    import socket

    start = time.perf_counter()
    try:
        value = function(payload)
    except Exception as e:  # a failed run is a result
        return {"value": None, "error": task_error_text(e),
                "traceback": "".join(traceback.format_exception(e)[-4:]),
                "run_s": None, "worker": f"{socket.gethostname()}:{os.getpid()}"}
    return {"value": value, "error": "", "traceback": "", "run_s": time.perf_counter() - start,
            "worker": f"{socket.gethostname()}:{os.getpid()}"}


def _worker_identity() -> str:
    import socket

    return f"{socket.gethostname()}:{os.getpid()}"


def _silence_distributed_logs_for_good() -> None:
    """Dask's log handlers in this process at CRITICAL, not restored.

    After the worker processes are killed (an interrupt), the scheduler's
    background senders find their connections closed and log it, with a
    traceback, at INFO, possibly after ``LocalCluster.close`` has put the
    handlers back to their level. An interrupted program is ending; its
    terminal should show its own one-line message, not Dask's shutdown.
    """
    logger = logging.getLogger("distributed")
    logger.setLevel(logging.CRITICAL)
    for handler in logger.handlers:
        if isinstance(handler, logging.StreamHandler):
            handler.setLevel(logging.CRITICAL)


@contextlib.contextmanager
def _sigint_ignored():
    """SIGINT ignored while worker processes are started (they inherit it).

    A Ctrl-C goes to the terminal's whole process group; worker processes that
    caught it would die mid-task and be restarted by their nanny while this
    process is shutting the cluster down. Python does not install its
    KeyboardInterrupt handler in a process started with SIGINT ignored.
    Only possible from the main thread; elsewhere nothing changes.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


class Engine:
    """A Dask client on a LocalCluster it owns, or on an existing scheduler.

    workers: worker processes of the LocalCluster (default
        :func:`default_worker_count`); not allowed with ``scheduler``.
    scheduler: address of a running Dask scheduler (``tcp://HOST:PORT``).
    wait_for_workers_s: how long to wait for a first worker to join an
        external scheduler before giving up (EngineError).
    allowed_failures: on the engine's own LocalCluster, how many times Dask
        re-runs a task whose worker process died before giving up on it
        (Dask's default is 3). A run that crashes its process would crash the
        next one too, and every result a dying worker holds but has not yet
        sent is recomputed: 0 by default, the run becomes an error row at
        once. (An external cluster keeps its own setting.)
    """

    def __init__(self, *, workers: int | None = None, scheduler: str | None = None,
                 wait_for_workers_s: float = 60.0, allowed_failures: int = 0):
        if workers is not None and scheduler is not None:
            raise ValueError("give workers (a LocalCluster) or scheduler (an existing cluster), not both")
        if workers is not None and workers < 1:
            raise ValueError(f"workers must be >= 1, got {workers}")
        self._requested_workers = workers
        self._scheduler_address = scheduler
        self._wait_for_workers_s = wait_for_workers_s
        self._allowed_failures = allowed_failures
        self._cluster = None
        self._client = None

    # ------------------------------------------------------------ lifecycle
    def start(self) -> "Engine":
        import dask
        from distributed import Client, LocalCluster

        config = {"distributed.scheduler.allowed-failures": self._allowed_failures,
                  # The default of 'spawn': a fresh interpreter per worker, no
                  # forked Drake state.
                  "distributed.worker.multiprocessing-method": "spawn"}
        with dask.config.set(config):
            if self._scheduler_address is None:
                n = self._requested_workers or default_worker_count()
                with _sigint_ignored():
                    self._cluster = LocalCluster(
                        n_workers=n, threads_per_worker=1, processes=True,
                        dashboard_address=None, worker_dashboard_address=None,
                        # Its HTTP server (metrics) on a free port, not 8787.
                        scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
                        silence_logs=logging.ERROR, host="127.0.0.1")
                self._client = Client(self._cluster, set_as_default=False)
            else:
                try:
                    self._client = Client(self._scheduler_address, set_as_default=False,
                                          timeout=f"{self._wait_for_workers_s}s")
                except (OSError, TimeoutError) as e:
                    raise EngineError(
                        f"no Dask scheduler at {self._scheduler_address} ({task_error_text(e)})") from None
                try:
                    self._client.wait_for_workers(1, timeout=self._wait_for_workers_s)
                except TimeoutError:
                    self.close()
                    raise EngineError(f"no worker joined the scheduler at {self._scheduler_address} "
                                      f"within {self._wait_for_workers_s:g} s") from None
        return self

    def close(self, *, abort: bool = False) -> None:
        """Closes the client and, for a LocalCluster, the cluster and its processes.

        abort: end the LocalCluster's worker processes at once (SIGKILL) instead
        of letting each finish the walk it is in: what an interrupt wants.
        """
        client, cluster = self._client, self._cluster
        self._client = self._cluster = None
        if abort and cluster is not None:
            _silence_distributed_logs_for_good()
            self._kill_local_workers(cluster)
        with contextlib.suppress(Exception):
            if client is not None:
                client.close(timeout=2 if abort else None)
        with contextlib.suppress(Exception):
            if cluster is not None:
                cluster.close(timeout=5 if abort else None)

    @staticmethod
    def _kill_local_workers(cluster) -> None:
        """SIGKILL to the worker processes of our LocalCluster, their nannies told not to restart them."""
        from distributed.core import Status

        for nanny in list(getattr(cluster, "workers", {}).values()):
            with contextlib.suppress(Exception):
                pid = nanny.pid
                # A nanny closing gracefully closes itself when its worker
                # exits, instead of starting a new one.
                nanny.status = Status.closing_gracefully
                if pid:
                    os.kill(pid, signal.SIGKILL)

    def __enter__(self) -> "Engine":
        return self.start()

    def __exit__(self, exc_type, exc, tb) -> None:
        # An interrupt (KeyboardInterrupt, SystemExit) ends the workers at once.
        self.close(abort=exc_type is not None and not issubclass(exc_type, Exception))

    # ------------------------------------------------------------ information
    @property
    def client(self):
        """The distributed.Client (for callers that need more than map_unordered)."""
        if self._client is None:
            raise EngineError("the engine is not started")
        return self._client

    @property
    def is_local(self) -> bool:
        """True when the engine owns a LocalCluster."""
        return self._scheduler_address is None

    def worker_count(self) -> int:
        """Workers connected now."""
        return len(self.client.scheduler_info(n_workers=-1)["workers"])

    def thread_count(self) -> int:
        """Threads over all connected workers (tasks that can run at once)."""
        workers = self.client.scheduler_info(n_workers=-1)["workers"].values()
        return sum(int(w.get("nthreads", 1)) for w in workers)

    def describe(self) -> dict:
        """What sweep.json records: where the runs ran."""
        info = self.client.scheduler_info(n_workers=-1)
        return {
            "kind": "LocalCluster" if self.is_local else "external scheduler",
            "scheduler": info.get("address", self._scheduler_address),
            "workers": len(info["workers"]),
            "threads": sum(int(w.get("nthreads", 1)) for w in info["workers"].values()),
        }

    def worker_identities(self) -> list[str]:
        """``host:pid`` of every worker process (one small task per worker)."""
        return sorted(self.client.run(_worker_identity).values())

    # ------------------------------------------------------------ running
    def map_unordered(self, function: Callable, payloads: Iterable, *,
                      key_prefix: str = "vls-task",
                      poll: Callable[[], None] | None = None) -> Iterator[TaskResult]:
        """Yields a TaskResult for each payload as its task finishes (see the module doc).

        poll: called about every ``POLL_PERIOD_S`` while no task has finished
        (and once before each result), in the caller's thread; what it raises
        ends the iteration (the pending tasks are cancelled). The programs
        pass ``StopRequests.raise_if_requested``: a Ctrl-C whose
        KeyboardInterrupt Python lost (raised while a garbage-collector
        callback ran) still stops them within a poll period, not when the
        next task ends.
        """
        from distributed import as_completed

        client = self.client
        payloads = list(payloads)
        token = uuid.uuid4().hex[:8]
        futures = {}
        submitted_at = {}
        for index, payload in enumerate(payloads):
            future = client.submit(_timed_call, function, payload, pure=False,
                                   key=f"{key_prefix}-{token}-{index}")
            futures[future] = index
            submitted_at[index] = time.perf_counter()
        pending = set(futures)
        try:
            for future in _completed(as_completed(list(futures), loop=client.loop), len(futures), poll):
                index = futures[future]
                pending.discard(future)
                try:
                    outcome = future.result()
                except Exception as e:  # the worker died (KilledWorker) or the task was lost
                    error = task_error_text(e)
                    if type(e).__name__ == "KilledWorker":
                        error = "KilledWorker: the worker process died while running it"
                    outcome = {"value": None, "error": error, "traceback": "", "run_s": None,
                               "worker": None}
                finally:
                    future.release()
                yield TaskResult(index=index, payload=payloads[index], value=outcome["value"],
                                 error=outcome["error"], traceback=outcome["traceback"],
                                 run_s=outcome["run_s"],
                                 turnaround_s=time.perf_counter() - submitted_at[index],
                                 worker=outcome["worker"])
        finally:
            if pending:
                with contextlib.suppress(Exception):
                    client.cancel(list(pending), force=True)
