"""Many independent runs on Dask: the cluster (a ``LocalCluster`` of worker processes on this
machine, or an existing scheduler), the submission with retries, a progress line, and a clean
stop on Ctrl-C. Used by ``sphjet sweep`` (tasks that run ``sphjet run`` in a process of their
own) and by ``sphjet validate --workers/--scheduler`` (tasks that run one validation rung).

Every run is a task with ``retries`` (an exception in the task) and the scheduler's
``allowed-failures`` (a worker that died while running it) set to the same count.
"""

from __future__ import annotations

import contextlib
import importlib
import logging
import os
import signal
import sys
import threading
import time
import uuid
from dataclasses import dataclass
from typing import Any, Callable, Iterator

from ..extras import MissingExtra

try:
    import dask
    import distributed
    from distributed import Client, Event, LocalCluster
except ImportError as e:
    raise MissingExtra("sweeps", e.name) from e

from .spec import SweepError


@dataclass(frozen=True)
class Layout:
    """How the runs share the machine: worker processes and threads per run."""

    workers: int
    threads_per_run: int


def layout(workers: int | None, threads_per_run: int | None, cores: int | None = None) -> Layout:
    """Workers × threads per run = cores by default (one single-threaded run per core when
    neither is given: independent runs scale better than threads inside one run)."""
    cores = cores or os.cpu_count() or 1
    for name, v in (("workers", workers), ("threads_per_run", threads_per_run)):
        if v is not None and (not isinstance(v, int) or isinstance(v, bool) or v < 1):
            raise ValueError(f"{name}: expected a whole number >= 1, got {v!r}")
    if workers is None and threads_per_run is None:
        return Layout(cores, 1)
    if workers is None:
        return Layout(max(1, cores // threads_per_run), threads_per_run)
    return Layout(workers, threads_per_run or max(1, cores // workers))


@contextlib.contextmanager
def open_client(scheduler: str | None, lay: Layout, retries: int, client: Client | None = None) -> Iterator[Client]:
    """A client: ``client`` itself, one for the scheduler at ``scheduler`` or one for a new
    ``LocalCluster`` of ``lay.workers`` single-threaded worker processes (closed on exit)."""
    if client is not None:
        yield client
        return
    if scheduler is not None:
        with Client(scheduler, timeout="30s") as c:
            yield c
        return
    # A worker that dies while running a task gets it rescheduled this many times.
    with dask.config.set({"distributed.scheduler.allowed-failures": retries}):
        with _workers_ignore_ctrl_c():
            cluster = LocalCluster(
                n_workers=lay.workers,
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
                silence_logs=logging.ERROR,
                # In-process runs (validation rungs) size their thread pool from this.
                env={"RAYON_NUM_THREADS": str(lay.threads_per_run)},
            )
        try:
            with Client(cluster) as c:
                yield c
        finally:
            cluster.close()


@contextlib.contextmanager
def _workers_ignore_ctrl_c() -> Iterator[None]:
    """Start worker processes with SIGINT ignored (an ignored signal stays ignored across exec,
    and Python and asyncio then install no handler of their own). Ctrl-C at a terminal
    signals the whole process group: the workers must live on to report their runs, which
    stop by themselves (the run processes restore their handler) and checkpoint."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


class Progress:
    """One line: runs done, running, failed, and an ETA from the mean time of the runs done."""

    def __init__(self, total: int, label: str, stream=sys.stderr):
        self.total, self.label, self.stream = total, label, stream
        self.done = self.failed = 0
        self.started = time.perf_counter()
        self.tty = hasattr(stream, "isatty") and stream.isatty()
        self._last = ""
        self._printed = -1  # the count of runs done at the last line printed (not a terminal)

    def update(self, running: int, final: bool = False) -> None:
        left = self.total - self.done
        eta = ""
        if self.done and left:
            per = (time.perf_counter() - self.started) / self.done
            eta = f", ETA {per * left:.0f} s"
        line = f"{self.label}: {self.done}/{self.total} done, {running} running, {self.failed} failed{eta}"
        if self.tty:
            print("\r" + line.ljust(len(self._last)), end="\n" if final else "", file=self.stream, flush=True)
        elif line != self._last and (final or self.done != self._printed):
            print(line, file=self.stream, flush=True)
            self._printed = self.done
        self._last = line


def check_workers(client: Client, module: str) -> None:
    """Every worker connected now imports ``module`` (the tasks' own), or a ``SweepError``
    says why not. A task that a worker cannot unpickle makes Dask close that worker for good,
    so without this check a sweep on workers that lack sphjet would wait for ever."""
    try:
        client.run(importlib.import_module, module)
    except Exception as e:
        raise SweepError(
            f"workers: a worker cannot import {module} ({type(e).__name__}: {e}); "
            "the workers need the same sphjet installed as this process"
        ) from e


def _running(client: Client, keys: set[str]) -> int:
    """Our tasks being processed by a worker, at most one per worker thread."""
    try:
        busy = sum(1 for ks in client.processing().values() for k in ks if k in keys)
        return min(busy, sum(client.nthreads().values()))
    except Exception:
        return 0


def run_tasks(
    client: Client,
    fn: Callable[..., Any],
    jobs: list[tuple[str, tuple]],
    *,
    retries: int,
    label: str,
    on_result: Callable[[str, Any], Any],
    on_error: Callable[[str, BaseException], None],
    stop_grace: float = 120.0,
    stoppable: bool = False,
    progress: bool = True,
) -> bool:
    """Run ``fn(*args)`` for each ``(name, args)`` of ``jobs`` as a task; ``on_result(name,
    value)`` (truthy when the value is a failed run) or ``on_error(name, exception)`` as
    each ends. With ``stoppable`` each task gets
    the name of a Dask ``Event`` as its last argument; on Ctrl-C the event is set and the
    running tasks are waited for (``stop_grace`` s at most: they stop their runs at a step
    boundary); without it the tasks are cancelled. Returns False when stopped by Ctrl-C."""
    check_workers(client, fn.__module__)
    token = uuid.uuid4().hex[:8]
    stop_name = f"sphjet-{label}-stop-{token}"
    event = Event(stop_name, client=client) if stoppable else None
    futures = {}
    for name, args in jobs:
        extra = (stop_name,) if stoppable else ()
        fut = client.submit(fn, *args, *extra, key=f"sphjet-{label}-{name}-{token}", retries=retries, pure=False)
        futures[fut] = name
    keys = {f.key for f in futures}
    bar = Progress(len(futures), label) if progress else None
    pending = set(futures)
    stopped = False

    def collect(done) -> None:
        for f in done:
            name = futures[f]
            if f.status == "finished":
                if on_result(name, f.result()) and bar:
                    bar.failed += 1
            else:
                exc = f.exception() if f.status == "error" else distributed.client.FutureCancelledError(f.key, f.status)
                if bar:
                    bar.failed += 1
                on_error(name, exc)
            if bar:
                bar.done += 1

    def wait_some(timeout: float) -> None:
        nonlocal pending
        try:
            done, pending = distributed.wait(pending, timeout=timeout, return_when="FIRST_COMPLETED")
        except (TimeoutError, distributed.TimeoutError):
            return
        collect(done)

    try:
        while pending:
            wait_some(1.0)
            if bar:
                bar.update(_running(client, keys))
    except KeyboardInterrupt:
        stopped = True
        if bar:
            bar.update(_running(client, keys), final=True)
        if stoppable:
            print(f"{label}: stopping: the running runs checkpoint at their next step and stop (Ctrl-C again to abandon them)", file=sys.stderr, flush=True)
            event.set()
            deadline = time.perf_counter() + stop_grace
            try:
                while pending and time.perf_counter() < deadline and client.nthreads():
                    wait_some(1.0)
            except KeyboardInterrupt:
                pass
        for f in pending:
            f.cancel()
            on_error(futures[f], KeyboardInterrupt("stopped before it ended"))
        pending = set()
    if bar:
        bar.update(_running(client, keys), final=True)
    return not stopped
