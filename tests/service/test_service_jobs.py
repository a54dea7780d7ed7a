"""Jobs: executor from settings, recovery after a crash, attempts, failures, the kind registry."""

from __future__ import annotations

import pytest
from fastapi.testclient import TestClient
from sqlalchemy import func, select

from service.api.app import create_app
from service.db.models import Job, Recording, Wheel
from service.jobs.registry import JobUnavailable, execute, resolve
from tests.service.factories import (ADMIN_KEY, CROSSING_ID, DASK, auth, crossing_body, make_settings, wait_job,
                                     write_recording)

pytestmark = pytest.mark.service

API = "/api/v1"
ADMIN = auth(ADMIN_KEY)


def _upload(client, path) -> dict:
    answer = client.post(f"{API}/crossings/{CROSSING_ID}/recordings", content=path.read_bytes(), headers=ADMIN)
    assert answer.status_code == 202, answer.text
    return answer.json()


def test_interrupted_jobs_are_retried_at_start(tmp_path, database_url):
    settings = make_settings(tmp_path / "data", database_url)
    first = write_recording(tmp_path / "a.mcap", seed=3)
    second = write_recording(tmp_path / "b.mcap", seed=4, n_passages=2)
    with TestClient(create_app(settings)) as client:
        assert client.get(f"{API}/health", headers=ADMIN).json()["executor"] == ("dask" if DASK else "local")
        client.post(f"{API}/crossings", json=crossing_body(), headers=ADMIN)
        done = _upload(client, first)
        assert wait_job(client.get, done["job_id"], ADMIN)["status"] == "done"
        pending = _upload(client, second)
        assert wait_job(client.get, pending["job_id"], ADMIN)["status"] == "done"
        runtime = client.app.state.runtime
        with runtime.db.session() as session:
            n_wheels = session.scalar(select(func.count()).select_from(Wheel))
            # As a crash leaves them: one job handed to a worker, one never submitted.
            interrupted = session.get(Job, done["job_id"])
            interrupted.status, interrupted.result = "running", None
            session.get(Recording, done["id"]).status = "processing"
            queued = session.get(Job, pending["job_id"])
            queued.status, queued.attempts, queued.result = "queued", 0, None

    with TestClient(create_app(settings)) as client:
        a = wait_job(client.get, done["job_id"], ADMIN)
        b = wait_job(client.get, pending["job_id"], ADMIN)
        assert (a["status"], a["attempts"]) == ("done", 2)
        assert (b["status"], b["attempts"]) == ("done", 1)
        assert client.get(f"{API}/recordings/{done['id']}", headers=ADMIN).json()["status"] == "done"
        with client.app.state.runtime.db.session() as session:
            assert session.scalar(select(func.count()).select_from(Wheel)) == n_wheels


def test_out_of_attempts_and_bad_input_fail_without_retry(tmp_path, database_url):
    settings = make_settings(tmp_path / "data", database_url, job_max_attempts=2)
    good = write_recording(tmp_path / "a.mcap", seed=5)
    with TestClient(create_app(settings)) as client:
        client.post(f"{API}/crossings", json=crossing_body(), headers=ADMIN)
        answer = _upload(client, good)
        assert wait_job(client.get, answer["job_id"], ADMIN)["status"] == "done"
        runtime = client.app.state.runtime
        with runtime.db.session() as session:
            job = session.get(Job, answer["job_id"])
            job.status, job.attempts = "running", 2
            stored = runtime.storage.resolve(session.get(Recording, answer["id"]).path)
    with TestClient(create_app(settings)) as client:
        job = client.get(f"{API}/jobs/{answer['job_id']}", headers=ADMIN).json()
        assert job["status"] == "failed" and "interrupted 2 times" in job["error"]
        recording = client.get(f"{API}/recordings/{answer['id']}", headers=ADMIN).json()
        assert recording["status"] == "failed" and "interrupted" in recording["error"]

        # The stored file damaged behind the service's back: the job fails once, naming the rule.
        stored.write_bytes(b"damaged")
        runtime = client.app.state.runtime
        runtime.runner.rerun(answer["job_id"])
        job = wait_job(client.get, answer["job_id"], ADMIN)
        assert job["status"] == "failed" and job["attempts"] == 3 and "damaged" not in job["error"]
        assert "mcap" in job["error"].lower() or "magic" in job["error"].lower(), job["error"]


def test_registry_resolves_plain_functions():
    assert resolve("service.jobs.tasks:ingest_recording").__name__ == "ingest_recording"
    with pytest.raises(JobUnavailable, match="service.nowhere:run"):
        resolve("service.nowhere:run")
    outcome = execute("no-such-kind", {})
    assert outcome["ok"] is False and "unknown job kind" in outcome["error"]
    outcome = execute("ingest", {"path": "/nonexistent/file.mcap"})
    assert outcome["ok"] is False and outcome["error"]


def test_a_dead_pool_worker_is_replaced_and_its_job_retried(tmp_path, database_url):
    import os
    import signal

    settings = make_settings(tmp_path / "data", database_url, dask=None)
    with TestClient(create_app(settings)) as client:
        client.post(f"{API}/crossings", json=crossing_body(), headers=ADMIN)
        warm = _upload(client, write_recording(tmp_path / "warm.mcap", seed=6))
        assert wait_job(client.get, warm["job_id"], ADMIN)["status"] == "done"
        pool = client.app.state.runtime.runner._executor._pool
        workers = list(pool._processes)
        for pid in workers:
            os.kill(pid, signal.SIGSTOP)  # the next job waits inside this worker
        answer = _upload(client, write_recording(tmp_path / "victim.mcap", seed=7, n_passages=2))
        assert client.get(f"{API}/jobs/{answer['job_id']}", headers=ADMIN).json()["status"] == "running"
        for pid in workers:
            os.kill(pid, signal.SIGKILL)
        job = wait_job(client.get, answer["job_id"], ADMIN)
        assert (job["status"], job["attempts"]) == ("done", 2), job
        assert client.app.state.runtime.runner._executor._pool is not pool
        wheels = client.get(f"{API}/recordings/{answer['id']}/wheels", headers=ADMIN).json()
        assert len(wheels["passages"]) == 2


def test_unreachable_executor_leaves_the_job_queued(tmp_path, database_url):
    settings = make_settings(tmp_path / "data", database_url, dask=None)
    recording = write_recording(tmp_path / "a.mcap", seed=8)
    with TestClient(create_app(settings)) as client:
        client.post(f"{API}/crossings", json=crossing_body(), headers=ADMIN)
        client.app.state.runtime.runner._executor.shutdown()  # as if the pool or cluster were gone
        answer = _upload(client, recording)  # still stored and answered
        job = client.get(f"{API}/jobs/{answer['job_id']}", headers=ADMIN).json()
        assert (job["status"], job["attempts"]) == ("queued", 0) and "unreachable" in job["error"]
        assert client.get(f"{API}/recordings/{answer['id']}", headers=ADMIN).json()["status"] == "queued"
    with TestClient(create_app(settings)) as client:  # the next start submits it
        assert wait_job(client.get, answer["job_id"], ADMIN)["status"] == "done"
