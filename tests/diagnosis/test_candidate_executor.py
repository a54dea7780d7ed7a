"""Where the diagnosis job fits its candidates: tasks of the Dask cluster it runs on, else a process pool
(service/jobs/diagnosis.py, candidate_executor)."""

import os

import pytest

from service.jobs.diagnosis import candidate_executor


def _square_with_pid(x):
    return x * x, os.getpid()


def _fit_on_the_cluster(_):
    # what the diagnosis job does inside a Dask task: the candidates' fits become tasks of the same cluster
    from distributed import get_worker

    with candidate_executor(2) as executor:
        results = list(executor.map(_square_with_pid, range(4)))
        return type(executor).__name__, results, get_worker().address


def test_a_job_on_a_dask_worker_runs_its_candidates_as_tasks_of_the_cluster():
    distributed = pytest.importorskip("distributed")
    # one worker with one thread, as in CI: the job's task secedes while its candidates run on that thread
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        name, results, worker = client.submit(_fit_on_the_cluster, 0, pure=False).result(timeout=120)
    assert name == "ClientExecutor"
    assert [r for r, _ in results] == [0, 1, 4, 9]
    assert worker.startswith(("tcp://", "inproc://"))


def test_outside_dask_the_candidates_run_in_a_process_pool_or_in_turn():
    with candidate_executor(1) as executor:
        assert executor is None
    with candidate_executor(2) as executor:
        results = list(executor.map(_square_with_pid, range(4)))
    assert [r for r, _ in results] == [0, 1, 4, 9]
    assert all(pid != os.getpid() for _, pid in results)
