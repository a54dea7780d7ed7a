"""Issue 20 items 3-6: the page cookie, no blocking work on the event loop, reports from assessment jobs
(a miss enqueues one, shared by concurrent misses), and the page of a crossing with too few wheels."""

from __future__ import annotations

import sqlite3
import threading
import time
from datetime import datetime, timedelta, timezone
from pathlib import Path

import pytest
from fastapi.testclient import TestClient
from sqlalchemy import create_engine, func, select, text

from service.api.app import create_app
from service.db.models import ApiKey, Job, Wheel
from tests.service.conftest import database_url  # noqa: F401,F811  (the service tests' database fixture)
from tests.service.factories import (ADMIN_KEY, CROSSING_ID, auth, crossing_body, make_settings, wait_job,
                                     write_recording)

pytestmark = pytest.mark.service

API = "/api/v1"
ADMIN = auth(ADMIN_KEY)


@pytest.fixture
def service(tmp_path, database_url):
    settings = make_settings(tmp_path / "data", database_url, run_schedules=False)
    with TestClient(create_app(settings)) as client:
        assert client.post(f"{API}/crossings", json=crossing_body(), headers=ADMIN).status_code == 201
        yield client


def _ingest(client, path: Path) -> str:
    answer = client.post(f"{API}/crossings/{CROSSING_ID}/recordings", content=path.read_bytes(), headers=ADMIN)
    assert answer.status_code == 202, answer.text
    assert wait_job(client.get, answer.json()["job_id"], ADMIN)["status"] == "done"
    return answer.json()["id"]


def _no_assessing_here(client, monkeypatch) -> list[str]:
    """Fail if the web process assesses; record the assessment jobs handed to the executor instead of running
    them (a job the runner finds still queued may be handed over again: the list holds each id once)."""
    import service.jobs.assessment

    def refuse(_payload):
        raise AssertionError("the web process ran an assessment")

    monkeypatch.setattr(service.jobs.assessment, "run_assessment", refuse)
    runtime = client.app.state.runtime
    run_for_real = runtime.runner.submit
    submitted: list[str] = []
    # the runner's poller hands queued jobs over from its own thread, beside the requests' threads
    handed_over = threading.Lock()

    def submit(job_id: str) -> None:
        with runtime.db.read_session() as session:
            kind = session.get(Job, job_id).kind
        if kind == "assessment":
            with handed_over:
                if job_id not in submitted:
                    submitted.append(job_id)
        else:
            run_for_real(job_id)

    monkeypatch.setattr(runtime.runner, "submit", submit)
    return submitted


def _assessment_jobs(client) -> list[str]:
    with client.app.state.runtime.db.read_session() as session:
        return list(session.scalars(select(Job.id).where(Job.kind == "assessment").order_by(Job.created_at)).all())


def test_a_report_miss_enqueues_one_job_for_concurrent_readers(service, tmp_path, monkeypatch, report_doc):
    _ingest(service, write_recording(tmp_path / "a.mcap", n_passages=6))  # 24 regular wheels each direction
    submitted = _no_assessing_here(service, monkeypatch)

    answers: list = []
    barrier = threading.Barrier(6)

    def read():
        barrier.wait()
        answers.append(service.get(f"{API}/crossings/{CROSSING_ID}/report", headers=ADMIN))

    readers = [threading.Thread(target=read) for _ in range(6)]
    for reader in readers:
        reader.start()
    for reader in readers:
        reader.join(timeout=60)
    assert [a.status_code for a in answers] == [202] * 6, [a.text for a in answers]
    job_ids = {a.json()["job_id"] for a in answers}
    assert len(job_ids) == 1 and _assessment_jobs(service) == list(job_ids) == submitted
    assert answers[0].json()["status"] == "computing" and answers[0].headers["retry-after"]

    page = service.get(f"/crossings/{CROSSING_ID}", headers=ADMIN)
    assert page.status_code == 200 and "The report is being computed." in page.text
    assert len(_assessment_jobs(service)) == 1 and len(submitted) == 1  # the page's miss shares the job

    # The job's result is the report, for the API and the page.
    with service.app.state.runtime.db.session() as session:
        job = session.get(Job, submitted[0])
        job.status, job.result, job.finished_at = "done", report_doc, datetime.now(timezone.utc)
    report = service.get(f"{API}/crossings/{CROSSING_ID}/report", headers=ADMIN)
    assert report.status_code == 200 and report.json()["stage"] == "highly_degraded"
    assert report.json()["job_id"] == submitted[0] and report.json()["status"] == "done"
    page = service.get(f"/crossings/{CROSSING_ID}", headers=ADMIN)
    assert page.status_code == 200 and "highly degraded" in page.text and 'class="plot"' in page.text

    # New data: the stored report no longer covers the crossing; the next read queues one more job.
    _ingest(service, write_recording(tmp_path / "b.mcap", n_passages=2, seed=5, start_ns=1_793_700_000_000_000_000))
    again = service.get(f"{API}/crossings/{CROSSING_ID}/report", headers=ADMIN)
    assert again.status_code == 202 and again.json()["job_id"] != submitted[0]
    assert again.json()["previous"]["stage"] == "highly_degraded"
    assert len(_assessment_jobs(service)) == 2


def test_a_schedule_and_a_report_miss_share_one_assessment_job(service, tmp_path, monkeypatch, report_doc):
    """A schedule's assess run goes through the report miss's enqueue path: never two identical jobs queued."""
    from service.jobs.scheduler import ScheduleRunner

    _ingest(service, write_recording(tmp_path / "a.mcap", n_passages=6))
    submitted = _no_assessing_here(service, monkeypatch)
    runtime = service.app.state.runtime
    # the fixture's app runs no schedules (run_schedules=False): fire by hand, with the runtime's runner
    scheduler = ScheduleRunner(db=runtime.db, storage=runtime.storage, runner=runtime.runner)
    schedule = service.post(f"{API}/schedules", headers=ADMIN,
                            json={"crossing_id": CROSSING_ID, "task": "assess", "every": "P1D"})
    assert schedule.status_code == 201, schedule.text
    schedule_id = schedule.json()["id"]

    # The schedule first: a report miss for the same inputs answers with the schedule's job.
    first = scheduler.fire(schedule_id)
    assert len(first) == 1
    read = service.get(f"{API}/crossings/{CROSSING_ID}/report", headers=ADMIN)
    assert read.status_code == 202 and read.json()["job_id"] == first[0]
    # the schedule's next run while its job still waits: the same job again
    assert scheduler.fire(schedule_id) == first
    assert _assessment_jobs(service) == first == submitted
    with runtime.db.session() as session:
        job = session.get(Job, first[0])
        assert job.schedule_id == schedule_id
        job.status, job.result, job.finished_at = "done", report_doc, datetime.now(timezone.utc)

    # New data, then report misses and a schedule run at once: one job for the new inputs, whoever made it.
    _ingest(service, write_recording(tmp_path / "b.mcap", n_passages=2, seed=5, start_ns=1_793_700_000_000_000_000))
    barrier = threading.Barrier(4)
    reads: list = []
    fired: list[list[str]] = []

    def read_report():
        barrier.wait()
        reads.append(service.get(f"{API}/crossings/{CROSSING_ID}/report", headers=ADMIN))

    def fire():
        barrier.wait()
        fired.append(scheduler.fire(schedule_id))

    threads = [threading.Thread(target=read_report) for _ in range(3)] + [threading.Thread(target=fire)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(timeout=60)
    assert [r.status_code for r in reads] == [202] * 3, [r.text for r in reads]
    assert len(fired) == 1 and len(fired[0]) == 1
    second = fired[0][0]
    assert second != first[0] and {r.json()["job_id"] for r in reads} == {second}
    assert _assessment_jobs(service) == [first[0], second] == submitted


def test_too_few_wheels_renders_what_exists(service, tmp_path, monkeypatch):
    _ingest(service, write_recording(tmp_path / "a.mcap", n_passages=1))
    submitted = _no_assessing_here(service, monkeypatch)
    with service.app.state.runtime.db.read_session() as session:
        regular = session.scalar(select(func.count()).select_from(Wheel).where(
            Wheel.contact == "regular", Wheel.clipped.is_(False), Wheel.direction == "facing"))
    assert 0 < regular < 20

    page = service.get(f"/crossings/{CROSSING_ID}", headers=ADMIN)
    assert page.status_code == 200, page.text
    words = " ".join(page.text.split())
    assert f"the assessment needs 20 regular unclipped wheels in one direction, {regular} so far" in words
    assert 'id="indicators"' in page.text and "1 done" in page.text
    data_dir = str(service.app.state.runtime.settings.data_dir.resolve())
    assert data_dir not in page.text and str(tmp_path) not in page.text
    answer = service.get(f"{API}/crossings/{CROSSING_ID}/report", headers=ADMIN)
    assert answer.status_code == 200 and answer.json()["status"] == "insufficient_data"
    assert answer.json()["regular_wheels"] == regular and answer.json()["needed_wheels"] == 20
    assert answer.json()["indicators"]["indicators"]["n_wheels_all"] >= regular
    assert not _assessment_jobs(service) and not submitted  # nothing queued that could only fail

    # An assessment that failed (as the executor stores it): the page says why, with no server path.
    monkeypatch.setattr("service.comparator.measured.MIN_WHEELS", 1)
    from service.core.crossings import get_crossing
    from service.core.jobs import create_job
    from service.core.schedules import assessment_payload

    runtime = service.app.state.runtime
    with runtime.db.session() as session:
        payload = assessment_payload(session=session, storage=runtime.storage,
                                     crossing=get_crossing(session=session, crossing_id=CROSSING_ID))
        job = create_job(session=session, kind="assessment", payload=payload, crossing_id=CROSSING_ID)
        job.status, job.finished_at = "failed", datetime.now(timezone.utc)
        job.error = f"{payload['recordings'][0]}: 7 regular unclipped wheels; at least 20 are needed"
    page = service.get(f"/crossings/{CROSSING_ID}", headers=ADMIN)
    assert page.status_code == 200 and "The assessment of the current recordings failed." in page.text
    assert "7 regular unclipped wheels" in " ".join(page.text.split()) and data_dir not in page.text and str(tmp_path) not in page.text
    assert service.get(f"{API}/crossings/{CROSSING_ID}/report", headers=ADMIN).json()["status"] == "failed"
    assert not submitted


def _set_cookie(response) -> str:
    return "; ".join(response.headers.get_list("set-cookie"))


def test_page_cookie_checks_the_key_and_is_secure_behind_https(service):
    bad = service.get(f"/crossings/{CROSSING_ID}?key=shm_not-a-valid-key", follow_redirects=False)
    assert bad.status_code == 401 and "set-cookie" not in bad.headers

    plain = service.get(f"/crossings/{CROSSING_ID}?key={ADMIN_KEY}&x=1", follow_redirects=False)
    assert plain.status_code == 303 and plain.headers["location"] == f"/crossings/{CROSSING_ID}?x=1"
    cookie = _set_cookie(plain).lower()
    assert "shm_key=" in cookie and "httponly" in cookie and "samesite=strict" in cookie
    assert "max-age=28800" in cookie and "path=/" in cookie and "secure" not in cookie

    proxied = service.get(f"/crossings?key={ADMIN_KEY}", headers={"X-Forwarded-Proto": "https"},
                          follow_redirects=False)
    assert proxied.status_code == 303 and "; secure" in _set_cookie(proxied).lower()
    forwarded = service.get(f"/crossings?key={ADMIN_KEY}", headers={"Forwarded": "for=1.2.3.4;proto=https"},
                            follow_redirects=False)
    assert "; secure" in _set_cookie(forwarded).lower()

    soon = (datetime.now(timezone.utc) + timedelta(minutes=30)).isoformat()
    short = service.post(f"{API}/keys", json={"role": "viewer", "expires_at": soon}, headers=ADMIN).json()
    expiring = service.get(f"/crossings?key={short['key']}", follow_redirects=False)
    max_age = int(_set_cookie(expiring).lower().split("max-age=")[1].split(";")[0])
    assert 1700 <= max_age <= 1800  # no longer than the key

    assert service.get("/crossings").status_code == 200  # the cookie of the last redirect
    out = service.get("/logout")
    assert out.status_code == 200 and "Logged out" in out.text
    assert 'max-age=0' in _set_cookie(out).lower() or "expires=" in _set_cookie(out).lower()
    assert service.get("/crossings").status_code == 401

    service.get(f"/crossings?key={short['key']}")
    assert service.get("/crossings").status_code == 200
    with service.app.state.runtime.db.session() as session:
        session.get(ApiKey, short["id"]).revoked_at = datetime.now(timezone.utc)
    assert service.get("/crossings").status_code == 401  # a cookie is only as good as its key


def test_health_answers_while_a_page_waits_for_the_database(service, database_url):
    """A long write transaction holds the database; a page request waits for it in the thread pool, and
    the event loop still answers /health at once."""
    url = service.app.state.runtime.db.url
    release = threading.Event()
    held = threading.Event()

    def hold():
        if url.startswith("sqlite"):
            connection = sqlite3.connect(url.removeprefix("sqlite:///"), isolation_level=None)
            connection.execute("BEGIN IMMEDIATE")  # SQLite's one write lock
            connection.execute("UPDATE api_keys SET role = role")
            held.set()
            release.wait(30)
            connection.execute("ROLLBACK")
            connection.close()
        else:
            engine = create_engine(url)
            with engine.begin() as connection:  # readers of api_keys wait behind this lock
                connection.execute(text("LOCK TABLE api_keys IN ACCESS EXCLUSIVE MODE"))
                held.set()
                release.wait(30)
            engine.dispose()

    holder = threading.Thread(target=hold)
    holder.start()
    assert held.wait(10)
    page_answer: list = []
    page = threading.Thread(target=lambda: page_answer.append(service.get("/crossings", headers=ADMIN)))
    try:
        page.start()
        time.sleep(0.5)  # the page request is now waiting for the database
        started = time.monotonic()
        health = service.get(f"{API}/health")
        elapsed = time.monotonic() - started
    finally:
        release.set()
        holder.join(30)
        page.join(60)
    assert health.status_code == 200 and elapsed < 1.0, elapsed
    assert page_answer and page_answer[0].status_code == 200
