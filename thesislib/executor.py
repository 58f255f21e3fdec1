"""One executor for the sweep, the experiments and the pruning observations: local or Dask.

:func:`get_executor` returns an :class:`Executor`. By default it uses the cores this process
may use (:func:`thesislib.cores.cores`: ``$THESIS_CORES``, else the machine's): with one core it
runs every task in this process, one after the other (:class:`InProcessExecutor`, a plain
loop); with more, in a pool of single-threaded worker processes (:class:`LocalExecutor`, BLAS
at one thread in each), as many tasks at a time as the cores it holds. Under the runner the
cores are shared with the other notebooks running beside it through the runner's core pool
(:mod:`thesislib.cores`): a map takes free cores while it has tasks waiting and gives them back
as soon as it has fewer tasks left than cores. With ``scheduler`` (or
``$THESIS_SCHEDULER``) it connects a :class:`dask.distributed.Client` to an existing scheduler
(``tcp://host:port``; an address where no working Dask scheduler answers, whether nothing
listens there, the port is closed, or something else answers (an HTTP server, the dashboard,
a Dask worker), raises :class:`SchedulerUnreachable` naming it within :data:`CONNECT_TIMEOUT`
seconds; a scheduler without workers, once tasks are submitted, raises :class:`NoWorkers`
after :data:`WORKER_TIMEOUT` seconds); with ``workers=N`` it starts a
:class:`~dask.distributed.LocalCluster` of ``N`` single-threaded worker processes. The dashboard
address is printed when Dask is used; a tqdm bar counts the tasks done.

The local workers are spawned without the main module (:func:`thesislib.processes.worker_context`):
a script needs no ``if __name__ == "__main__":`` guard for the library's own stages, and
standard input, ``python -c``, a REPL and a notebook work alike; only a task function defined in
the main script makes them import it (and then a call from the script's unguarded top level is
a :class:`~thesislib.processes.MainGuardError`, as is a local Dask cluster started there). Each
worker exits within :data:`~thesislib.processes.WATCH_INTERVAL` seconds of its parent's death
(SIGKILL included), an interrupted map (Ctrl-C) stops its workers at once instead of waiting
for their tasks, and a worker that dies mid-task is a :class:`WorkerDied` naming the task (the
next map starts a fresh pool).

Tasks are plain picklable top-level functions called with plain arguments; they return their
results and the caller (the client) writes them, atomically, so a task that is lost with its
worker is simply run again by Dask (a worker that dies is replaced and its tasks rescheduled, up
to ``distributed.scheduler.allowed-failures`` times) and nothing is ever half kept. A task that
raises is not retried (the simulation and training are deterministic: it would raise again); the
error is raised in the caller.

:func:`joblib_backend` routes joblib (scikit-learn's ``n_jobs``) to the active Dask client.
"""

from __future__ import annotations

import contextlib
import os
import time
from collections.abc import Callable, Iterable, Iterator
from typing import Any

from .checks import check_count, check_number
from .processes import (
    MainGuardError,
    check_main_task,
    check_not_bootstrapping,
    defined_in_main,
    install_preparation_hook,
    unguarded_main_call,
    watch_parent,
    worker_context,
)

__all__ = [
    "CONNECT_TIMEOUT",
    "WORKER_TIMEOUT",
    "SchedulerUnreachable",
    "NoWorkers",
    "WorkerDied",
    "MainGuardError",
    "check_executor",
    "Executor",
    "InProcessExecutor",
    "DaskExecutor",
    "LocalExecutor",
    "get_executor",
    "joblib_backend",
    "noop",
    "shutdown_local_pool",
]

from .scheduler import (  # noqa: F401 - re-exported
    CONNECT_TIMEOUT,
    SCHEDULER_ENV,
    WORKER_TIMEOUT,
    NoWorkers,
    SchedulerUnreachable,
    check_scheduler,
    check_scheduler_address,
    connect_client,
)


def noop(x: Any = None) -> Any:
    """A task that does nothing (returns its argument): for measuring per-task overhead."""
    return x


class Executor:
    """Runs ``fn(*args)`` for many argument tuples; a context manager (``close()`` on exit).

    :meth:`map` yields the results in submission order, :meth:`as_completed` yields
    ``(index, result)`` pairs as tasks finish (so each can be written as soon as it arrives).
    Both take ``fn`` and one iterable per positional argument, like the builtin ``map``.
    """

    dashboard_link: str | None = None

    def as_completed(
        self, fn: Callable, *iterables: Iterable, desc: str = "tasks", progress: bool = True
    ) -> Iterator[tuple[int, Any]]:
        raise NotImplementedError

    def map(
        self, fn: Callable, *iterables: Iterable, desc: str = "tasks", progress: bool = True
    ) -> Iterator[Any]:
        """Results of ``fn(*args)`` in submission order (buffered when tasks finish early)."""
        pending: dict[int, Any] = {}
        nxt = 0
        for i, res in self.as_completed(fn, *iterables, desc=desc, progress=progress):
            pending[i] = res
            while nxt in pending:
                yield pending.pop(nxt)
                nxt += 1

    def close(self) -> None:
        pass

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _bar(total: int, desc: str, progress: bool):
    if not progress or total == 0:
        return None
    from tqdm.auto import tqdm

    return tqdm(total=total, desc=desc, unit="task")


class InProcessExecutor(Executor):
    """Every task in this process, in order (a plain loop)."""

    def as_completed(self, fn, *iterables, desc="tasks", progress=True):
        tasks = list(zip(*iterables, strict=True))
        bar = _bar(len(tasks), desc, progress)
        try:
            for i, args in enumerate(tasks):
                res = fn(*args)
                if bar is not None:
                    bar.update(1)
                yield i, res
        finally:
            if bar is not None:
                bar.close()


class WorkerDied(RuntimeError):
    """A local worker process died while it ran a task (killed, out of memory, a native crash)."""


def _worker_init(parent: int | None = None) -> None:
    """A local worker: one core, one BLAS thread, one rollout thread, no core pool; it exits as
    soon as ``parent`` (the process that started the pool) is gone."""
    from .cores import CORES_ENV, POOL_ENV

    if parent is not None:
        watch_parent(parent, lambda: os._exit(1))

    os.environ[CORES_ENV] = "1"
    os.environ.pop(POOL_ENV, None)
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "THESIS_SIM_THREADS"):
        os.environ[var] = "1"
    try:
        from threadpoolctl import threadpool_limits

        threadpool_limits(1)
    except ImportError:  # pragma: no cover
        pass


_POOL: dict = {}
POLL = 1.0
"""Seconds between looks for a core another job gave back, while a map has tasks waiting."""


def _shared_pool(size: int, import_main: bool = False):
    """The process's pool of ``size`` spawned workers (kept for later maps: their caches stay);
    its workers import the main module only with ``import_main`` (a task defined there)."""
    from concurrent.futures import ProcessPoolExecutor

    pool, have = _POOL.get(import_main, (None, 0))
    if pool is None or have < size:
        if pool is not None:
            pool.shutdown(wait=True)
        pool = ProcessPoolExecutor(
            size, mp_context=worker_context(import_main), initializer=_worker_init,
            initargs=(os.getpid(),),
        )  # fmt: skip
        if not _POOL.get("atexit"):  # stopped before the interpreter tears its modules down
            import atexit

            atexit.register(shutdown_local_pool)
            _POOL["atexit"] = True
        _POOL[import_main] = (pool, size)
    return pool


def _stop_pool(import_main: bool) -> None:
    """Kill the pool's workers now (their tasks are abandoned) and forget it."""
    pool, _ = _POOL.pop(import_main, (None, 0))
    if pool is None:
        return
    for proc in list((getattr(pool, "_processes", None) or {}).values()):
        with contextlib.suppress(Exception):
            proc.kill()
    pool.shutdown(wait=False, cancel_futures=True)


def shutdown_local_pool() -> None:
    """Stop this process's local workers (they are started again when next needed)."""
    for import_main in (False, True):
        pool, _ = _POOL.pop(import_main, (None, 0))
        if pool is not None:
            pool.shutdown(wait=True)


class LocalExecutor(Executor):
    """Tasks in up to ``max_workers`` local worker processes, one task per core held.

    Tasks must be picklable top-level functions. Each map leases cores
    (:func:`thesislib.cores.lease`): outside the runner as many as it has tasks, up to
    ``max_workers``; under the runner those free in its core pool, looked for again every
    :data:`POLL` seconds while tasks wait, given back when fewer tasks are left than cores.
    """

    def __init__(self, max_workers: int):
        if isinstance(max_workers, bool) or not isinstance(max_workers, int) or max_workers < 1:
            raise ValueError(f"max_workers must be a positive integer, got {max_workers!r}")
        self.max_workers = max_workers

    def as_completed(self, fn, *iterables, desc="tasks", progress=True):
        from concurrent.futures import FIRST_COMPLETED, wait
        from concurrent.futures.process import BrokenProcessPool

        from .cores import lease

        tasks = list(zip(*iterables, strict=True))
        if not tasks:
            return
        import_main = defined_in_main(fn)
        if import_main:
            check_main_task(fn)
        pool = _shared_pool(self.max_workers, import_main)
        bar = _bar(len(tasks), desc, progress)
        pending: dict = {}
        nxt = 0
        with lease(min(len(tasks), self.max_workers)) as held:
            try:
                while nxt < len(tasks) or pending:
                    left = len(tasks) - nxt + len(pending)
                    held.grow(min(left, self.max_workers))
                    while nxt < len(tasks) and len(pending) < held.size:
                        pending[pool.submit(fn, *tasks[nxt])] = nxt
                        nxt += 1
                    done, _ = wait(
                        pending, timeout=POLL if nxt < len(tasks) else None,
                        return_when=FIRST_COMPLETED,
                    )  # fmt: skip
                    for fut in sorted(done, key=pending.get):
                        i = pending.pop(fut)
                        try:
                            res = fut.result()  # a task's error is raised here
                        except BrokenProcessPool as err:
                            _stop_pool(import_main)
                            name = getattr(getattr(fn, "func", fn), "__qualname__", repr(fn))
                            raise WorkerDied(
                                f"a worker process died while running {name}{tasks[i]!r:.200} "
                                "(killed, out of memory, or a crash in native code); the next "
                                "map starts fresh workers"
                            ) from err
                        held.shrink(len(tasks) - nxt + len(pending))
                        if bar is not None:
                            bar.update(1)
                        yield i, res
            except (KeyboardInterrupt, SystemExit):
                _stop_pool(import_main)  # interrupted: stop the tasks now, do not wait for them
                raise
            except GeneratorExit:  # the caller stopped reading (its error, or a break)
                if any(f.running() for f in pending):
                    _stop_pool(import_main)  # (else the interpreter's exit waits for them)
                raise
            finally:
                for fut in pending:
                    fut.cancel()
                if bar is not None:
                    bar.close()


class DaskExecutor(Executor):
    """Tasks on a Dask cluster through a :class:`distributed.Client` (owned or connected).

    ``worker_timeout``: seconds a cluster without workers is given to get one when tasks are
    submitted (:class:`NoWorkers` after it; default :data:`WORKER_TIMEOUT`).
    """

    def __init__(self, client, cluster=None, worker_timeout: float = WORKER_TIMEOUT):
        self.client = client
        self.cluster = cluster
        self.dashboard_link = client.dashboard_link
        self.worker_timeout = check_number(worker_timeout, "worker_timeout", above=0.0)

    def _wait_for_workers(self) -> None:
        if self.client.scheduler_info().get("workers"):
            return
        address = self.client.scheduler.address
        print(
            f"dask: the scheduler at {address} has no workers; waiting up to "
            f"{self.worker_timeout:g} s for one (start one with `dask worker {address}`)",
            flush=True,
        )
        try:
            self.client.wait_for_workers(1, timeout=self.worker_timeout)
        except TimeoutError as err:
            raise NoWorkers(
                f"the Dask scheduler at {address!r} has no workers: none joined within "
                f"{self.worker_timeout:g} s; start one (`dask worker {address}`) or run without "
                f"--scheduler / ${SCHEDULER_ENV}"
            ) from err

    def as_completed(self, fn, *iterables, desc="tasks", progress=True):
        from distributed import as_completed

        tasks = list(zip(*iterables, strict=True))
        if not tasks:
            return
        self._wait_for_workers()
        futures = [self.client.submit(fn, *args, pure=False) for args in tasks]
        index = {f.key: i for i, f in enumerate(futures)}
        bar = _bar(len(tasks), desc, progress)
        try:
            for fut, res in as_completed(futures, with_results=True):
                i = index[fut.key]
                futures[i] = None  # free the result on the workers
                if bar is not None:
                    bar.update(1)
                yield i, res
        finally:
            left = [f for f in futures if f is not None]
            if left:
                self.client.cancel(left)
            if bar is not None:
                bar.close()

    def close(self) -> None:
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def _resolve(workers, scheduler, timeout) -> tuple[int | None, str | None, float]:
    workers = check_count(
        workers,
        "workers",
        maximum=max(32, 4 * (os.cpu_count() or 1)),
        optional=True,
        hint="the local cluster's worker processes, all on this machine",
    )
    timeout = check_number(timeout, "timeout", above=0.0, hint="seconds to wait for a scheduler")
    if scheduler is None:
        env = os.environ.get(SCHEDULER_ENV, "").strip()
        scheduler = check_scheduler_address(env, f"${SCHEDULER_ENV}") if env else None
    else:
        scheduler = check_scheduler_address(scheduler)
    return workers, scheduler, timeout


def check_executor(
    workers: int | None = None, scheduler: str | None = None, *, timeout: float = CONNECT_TIMEOUT
) -> None:
    """Check the arguments of :func:`get_executor` without starting anything: ``workers`` and
    ``timeout``, the scheduler address (``scheduler`` or ``$THESIS_SCHEDULER``) and that a Dask
    scheduler answers there (within ``timeout``). Command lines call it before looking at their
    work, so that a bad flag fails even when nothing is left to do.

    Raises
    ------
    ValueError, TypeError
        A bad ``workers``, ``timeout`` or address.
    SchedulerUnreachable
        No working Dask scheduler at the address.
    """
    workers, scheduler, timeout = _resolve(workers, scheduler, timeout)
    if scheduler is not None:
        check_scheduler(scheduler, timeout, time.monotonic() + timeout)


def get_executor(
    workers: int | None = None,
    scheduler: str | None = None,
    *,
    timeout: float = CONNECT_TIMEOUT,
    verbose: bool = True,
    worker_timeout: float = WORKER_TIMEOUT,
) -> Executor:
    """The executor asked for: the cores this process may use (default), an existing Dask
    scheduler, or a local Dask cluster.

    Parameters
    ----------
    workers : int, optional
        Start a Dask ``LocalCluster`` of this many single-threaded worker processes (at most
        ``max(32, 4 x the cores)``). Without it (and without a scheduler):
        :class:`InProcessExecutor` when this process may use one core
        (:func:`thesislib.cores.cores`), else :class:`LocalExecutor` over those cores.
    scheduler : str, optional
        Address of a running scheduler (``tcp://host:port``); defaults to ``$THESIS_SCHEDULER``.
        Takes precedence over ``workers``.
    timeout : float
        Seconds (> 0) to wait for the scheduler.
    verbose : bool
        Print the dashboard address.
    worker_timeout : float
        Seconds a scheduler without workers is given to get one once tasks are submitted.

    Raises
    ------
    SchedulerUnreachable
        No working Dask scheduler at ``scheduler`` within ``timeout`` (nothing answers, or what
        answers is no scheduler); :class:`NoWorkers` (a subclass) when tasks are submitted to a
        scheduler that gets no worker within ``worker_timeout``.
    ValueError, TypeError
        ``workers`` is not a positive integer, ``timeout`` not a positive number, ``scheduler``
        not an address, or ``$THESIS_CORES`` is not a positive integer.
    """
    check_not_bootstrapping("thesislib's executor (get_executor)")
    workers, scheduler, timeout = _resolve(workers, scheduler, timeout)
    worker_timeout = check_number(worker_timeout, "worker_timeout", above=0.0)
    if scheduler is None and workers is not None and (call := unguarded_main_call()):
        raise MainGuardError(
            f"a local Dask cluster (workers={workers}) is started from the top level of "
            f'{call[0]} (line {call[1]}) outside `if __name__ == "__main__":`; Dask\'s worker '
            "processes import that script and would start it again: put its main code under "
            "the guard (the default local pool needs none)"
        )
    if scheduler is None and workers is None:
        from .cores import cores

        n = cores()
        return InProcessExecutor() if n == 1 else LocalExecutor(n)
    if scheduler is not None:
        ex = DaskExecutor(connect_client(scheduler, timeout), worker_timeout=worker_timeout)
        where = f"scheduler {scheduler}"
    else:
        from distributed import Client, LocalCluster

        install_preparation_hook()  # (a main module without a file: its workers skip it)
        cluster = LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address=":0",
        )
        ex = DaskExecutor(Client(cluster, set_as_default=True), cluster, worker_timeout)
        where = f"local cluster of {workers} worker(s)"
    if verbose:
        print(f"dask: {where}, dashboard {ex.dashboard_link}", flush=True)
    return ex


@contextlib.contextmanager
def joblib_backend():
    """joblib's ``"dask"`` backend while a Dask client is active (scikit-learn's ``n_jobs`` then
    runs on the cluster), else nothing changes."""
    try:
        from distributed import get_client

        get_client()
    except (ImportError, ValueError):
        yield
        return
    import joblib

    with joblib.parallel_config(backend="dask"):
        yield
