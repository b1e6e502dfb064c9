"""One executor for every long job: this process, a process pool, or a Dask cluster.

Every command that distributes work (segmentation chunks, saliency shards,
exploration runs, box proposals) calls :func:`run_tasks`, so ``--jobs N``
and ``--scheduler tcp://host:8786`` mean the same everywhere::

    from rliac_data.parallel import run_tasks

    for result in run_tasks(work, tasks, jobs=2):              # as they complete
        ...
    for result in run_tasks(work, chunks, jobs=2, ordered=True):  # in task order
        ...

``func`` and the tasks must be picklable (module-level functions, frozen
dataclasses) for the pool and the cluster. No home-made scheduler: past
one machine the same tasks go to ``distributed``.
"""

from __future__ import annotations

import itertools
import os
from collections import deque
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from typing import Any, TypeVar

from rliac_data.errors import RliacError

T = TypeVar("T")
R = TypeVar("R")

#: What a user without the ``dist`` extra reads when they pass ``--scheduler``.
MISSING_DASK = "--scheduler needs dask[distributed]: pip install 'rliac[dist]'"


def dask_client(
    scheduler: str | Any, *, error: type[RliacError] = RliacError, timeout_s: float = 20.0
) -> Any:
    """A ``distributed.Client`` for ``scheduler`` (an address, or a Client, returned as is).

    Args:
        scheduler: ``tcp://host:8786`` or a client.
        error: exception type raised.
        timeout_s: how long to try to reach the scheduler (s).

    Raises:
        RliacError (``error``): dask is not installed, or the scheduler cannot be reached.
    """
    try:
        from distributed import Client
    except ImportError as err:
        raise error(MISSING_DASK) from err
    if isinstance(scheduler, Client):
        return scheduler
    try:
        return Client(scheduler, timeout=f"{timeout_s}s")
    except (OSError, TimeoutError, ValueError) as err:
        msg = f"cannot reach the Dask scheduler at {scheduler} ({err})"
        raise error(msg) from err


def run_tasks(
    func: Callable[[T], R],
    tasks: Iterable[T],
    *,
    jobs: int = 1,
    scheduler: str | Any | None = None,
    ordered: bool = False,
    window: int | None = None,
    error: type[RliacError] = RliacError,
) -> Iterator[R]:
    """Results of ``func(task)`` for every task.

    Runs in this process when ``jobs`` is 1 and no scheduler is given (the
    tasks are then consumed one at a time), in a pool of ``jobs`` worker
    processes, or on the Dask cluster at ``scheduler`` (an address or a
    ``distributed.Client``; ``jobs`` is then ignored).

    Args:
        func: picklable function of one task.
        tasks: the tasks; with ``ordered`` they may be a lazy iterator.
        jobs: worker processes (at least 1).
        scheduler: Dask scheduler address or client, None for the local pool.
        ordered: yield results in task order (else as they complete).
        window: most tasks in flight when ``ordered`` (default: twice the
            workers), which bounds the memory of results waiting their turn.
        error: exception type for bad arguments and an unreachable cluster.

    Raises:
        RliacError (``error``): ``jobs`` < 1, dask missing or unreachable.
    """
    if jobs < 1:
        msg = f"Expected --jobs to be at least 1, but got {jobs}"
        raise error(msg)
    if scheduler is not None:
        yield from _run_dask(func, tasks, scheduler, ordered, window, error)
        return
    if jobs == 1:
        for task in tasks:
            yield func(task)
        return
    todo = iter(tasks)
    first = list(itertools.islice(todo, 2))
    if len(first) < 2:  # one task: no pool to start
        for task in first:
            yield func(task)
        return
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        rest = itertools.chain(first, todo)
        if ordered:
            yield from _in_order(pool.submit, func, rest, window or 2 * jobs)
        else:
            futures = [pool.submit(func, task) for task in rest]
            for future in as_completed(futures):
                yield future.result()


def _in_order(
    submit: Callable[..., Any], func: Callable[[T], R], tasks: Iterator[T], window: int
) -> Iterator[R]:
    """Results in task order, with at most ``window`` tasks submitted and unread."""
    pending: deque[Any] = deque(submit(func, t) for t in itertools.islice(tasks, max(1, window)))
    while pending:
        result = pending.popleft().result()
        pending.extend(submit(func, t) for t in itertools.islice(tasks, 1))
        yield result


#: Environment variables a task takes with it to a Dask worker (process-wide
#: choices such as ``--skip-damaged``; a local pool inherits the environment).
FORWARDED_ENV = ("RLIAC_SKIP_DAMAGED",)


class _WithEnv:
    """``func`` run with the caller's :data:`FORWARDED_ENV` (picklable: a module-level class)."""

    def __init__(self, func: Callable[[Any], Any]) -> None:
        self.func = func
        self.env = {k: os.environ[k] for k in FORWARDED_ENV if k in os.environ}

    def __call__(self, task: Any) -> Any:
        saved = {k: os.environ.get(k) for k in FORWARDED_ENV}
        os.environ.update(self.env)
        for k in FORWARDED_ENV:
            if k not in self.env:
                os.environ.pop(k, None)
        try:
            return self.func(task)
        finally:
            for k, v in saved.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v


def _run_dask(
    func: Callable[[T], R],
    tasks: Iterable[T],
    scheduler: str | Any,
    ordered: bool,
    window: int | None,
    error: type[RliacError],
) -> Iterator[R]:
    client = dask_client(scheduler, error=error)
    try:
        submit = _dask_submit(client)
        if ordered:
            workers = max(1, sum(client.nthreads().values()))
            yield from _in_order(submit, func, iter(tasks), window or 2 * workers)
        else:
            from distributed import as_completed as dask_completed

            futures = [submit(func, task) for task in tasks]
            for future in dask_completed(futures):
                yield future.result()
    finally:
        if client is not scheduler:
            client.close()


def _dask_submit(client: Any) -> Callable[..., Future[Any]]:
    def submit(func: Callable[[Any], Any], task: Any) -> Any:
        return client.submit(_WithEnv(func), task, pure=False)

    return submit


__all__ = ["MISSING_DASK", "dask_client", "run_tasks"]
