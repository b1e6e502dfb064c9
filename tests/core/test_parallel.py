"""The one executor: serial, process pool and Dask give the same results."""

from __future__ import annotations

import pytest

from rliac_data.errors import EvaluationError, RliacError
from rliac_data.parallel import MISSING_DASK, dask_client, run_tasks


def square(x: int) -> int:
    return x * x


def test_serial_pool_and_ordered_agree() -> None:
    tasks = list(range(9))
    serial = list(run_tasks(square, tasks))
    assert serial == [x * x for x in tasks]
    assert sorted(run_tasks(square, tasks, jobs=2)) == serial
    assert list(run_tasks(square, iter(tasks), jobs=2, ordered=True, window=2)) == serial


def test_serial_consumes_a_lazy_iterator_one_task_at_a_time() -> None:
    seen: list[int] = []

    def tasks():
        for i in range(3):
            seen.append(i)
            yield i

    results = run_tasks(square, tasks())
    assert next(results) == 0 and seen == [0]


def test_bad_jobs_use_the_callers_error() -> None:
    with pytest.raises(EvaluationError, match="at least 1"):
        list(run_tasks(square, [1], jobs=0, error=EvaluationError))


def test_dask_local_cluster_matches_in_order() -> None:
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None
    ) as cluster:
        got = list(run_tasks(square, range(6), scheduler=cluster.scheduler_address, ordered=True))
        with distributed.Client(cluster) as client:
            unordered = sorted(run_tasks(square, range(6), scheduler=client))
            assert client.status == "running"  # a client handed in is not closed
    assert got == unordered == [x * x for x in range(6)]


def test_unreachable_scheduler_is_one_line() -> None:
    pytest.importorskip("distributed")
    with pytest.raises(RliacError, match="cannot reach the Dask scheduler"):
        dask_client("tcp://127.0.0.1:9", timeout_s=1)
    assert "pip install" in MISSING_DASK
