"""Service hardening (issue 20, items 7-12): validation apart from the API process, profiles,
durability and cleanup, jobs, one runner among several processes, pagination and limits."""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import threading
import time

import pytest
from fastapi.testclient import TestClient
from sqlalchemy import func, select

from service.api.app import create_app
from service.core import crossings as crossings_core
from service.core import validation
from service.db.models import Profile, Recording
from service.db.session import Database
from service.jobs.maintenance import clean_storage
from service.settings import Settings
from service.storage import STALE_AFTER_S
from tests.service.conftest import PG_URL
from tests.service.factories import ADMIN_KEY, CROSSING_ID, auth, crossing_body, make_settings, write_recording

pytestmark = pytest.mark.service

API = "/api/v1"
ADMIN = auth(ADMIN_KEY)


def _validator_pids(timeout_s: float = 60.0) -> list[int]:
    deadline = time.monotonic() + timeout_s
    while len(pids := validation.VALIDATORS.pids()) < validation.VALIDATOR_PROCESSES:
        assert time.monotonic() < deadline, "the validator processes did not start"
        time.sleep(0.05)
    return pids


def test_validation_runs_outside_the_api_process(tmp_path, database_url):
    # The validators stopped mid-work stand for a crafted file that takes long to read:
    # the upload waits for them, the API answers meanwhile.
    settings = make_settings(tmp_path / "data", database_url)
    path = write_recording(tmp_path / "a.mcap", seed=11)
    with TestClient(create_app(settings)) as client:
        client.post(f"{API}/crossings", json=crossing_body(), headers=ADMIN)
        pids = _validator_pids()
        assert os.getpid() not in pids
        answers: list = []
        uploader = threading.Thread(target=lambda: answers.append(client.post(
            f"{API}/crossings/{CROSSING_ID}/recordings", content=path.read_bytes(), headers=ADMIN)))
        for pid in pids:
            os.kill(pid, signal.SIGSTOP)
        try:
            uploader.start()
            time.sleep(0.5)
            started = time.monotonic()
            assert client.get(f"{API}/health").status_code == 200
            assert time.monotonic() - started < 1.0
            assert uploader.is_alive() and not answers  # still waiting for its validation
        finally:
            for pid in pids:
                os.kill(pid, signal.SIGCONT)
        uploader.join(60)
        assert answers and answers[0].status_code == 202, answers


def _profiles_document() -> dict:
    ys = [-20.0 + 10.0 * i for i in range(10)]
    return {"format": "crossing-profiles/1", "crossing_id": CROSSING_ID, "kind": "measured",
            "measured_at": "2026-11-02T09:30:00Z",
            "sections": [{"x_m": x, "points_mm": [[y, -0.01 * abs(y)] for y in ys]} for x in (-0.5, 0.18, 0.6)]}


def _profiles_url() -> str:
    return f"{API}/crossings/{CROSSING_ID}/profiles"


def test_deeply_nested_profiles_answer_422(tmp_path, database_url):
    settings = make_settings(tmp_path / "data", database_url, run_schedules=False)
    with TestClient(create_app(settings)) as client:
        client.post(f"{API}/crossings", json=crossing_body(), headers=ADMIN)
        answer = client.post(_profiles_url(), content=b"[" * 200_000 + b"]" * 200_000,
                             headers={**ADMIN, "Content-Type": "application/json"})
        assert answer.status_code == 422, answer.text
        assert "nested too deeply" in answer.text
        assert not list((tmp_path / "data" / "profiles").rglob("*.json"))


@pytest.mark.skipif(PG_URL is not None, reason="SQLite's single write lock")
def test_profiles_are_checked_before_the_write_transaction(tmp_path, database_url):
    # A writer holds SQLite's write lock: a bad document is still refused at once, since it is
    # parsed and checked before any write transaction begins (before: it waited for the lock).
    settings = make_settings(tmp_path / "data", database_url, run_schedules=False)
    with TestClient(create_app(settings)) as client:
        client.post(f"{API}/crossings", json=crossing_body(), headers=ADMIN)
        writer = sqlite3.connect(settings.resolved_database_url.removeprefix("sqlite:///"), isolation_level=None)
        writer.execute("BEGIN IMMEDIATE")
        try:
            started = time.monotonic()
            answer = client.post(_profiles_url(), json={**_profiles_document(), "kind": "guessed"}, headers=ADMIN)
            assert answer.status_code == 422 and "rule 1" in answer.text
            assert time.monotonic() - started < 5.0  # the busy timeout is 60 s
        finally:
            writer.execute("ROLLBACK")
            writer.close()


def test_same_profiles_uploaded_at_once_get_one_id(tmp_path, database_url, monkeypatch):
    settings = make_settings(tmp_path / "data", database_url, run_schedules=False)
    body = json.dumps(_profiles_document()).encode()
    with TestClient(create_app(settings)) as client:
        client.post(f"{API}/crossings", json=crossing_body(), headers=ADMIN)
        barrier = threading.Barrier(4)
        answers: list = []

        def upload() -> None:
            barrier.wait()
            answers.append(client.post(_profiles_url(), content=body,
                                       headers={**ADMIN, "Content-Type": "application/json"}))

        threads = [threading.Thread(target=upload) for _ in range(4)]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join(60)
        assert [a.status_code for a in answers] == [201] * 4, [a.text for a in answers]
        assert len({a.json()["id"] for a in answers}) == 1

        # The race made certain: the other upload commits between this one's check and its insert.
        real = crossings_core._same_profile
        calls = iter(range(1_000))
        monkeypatch.setattr(crossings_core, "_same_profile",
                            lambda *args: None if next(calls) == 0 else real(*args))
        again = client.post(_profiles_url(), content=body, headers={**ADMIN, "Content-Type": "application/json"})
        assert again.status_code == 201 and again.json()["id"] == answers[0].json()["id"]
        runtime = client.app.state.runtime
        with runtime.db.read_session() as session:
            assert session.scalar(select(func.count()).select_from(Profile)) == 1


def test_sqlite_write_engine_syncs_every_commit(tmp_path):
    # FULL (2): an answered upload's commit is on disk before the answer; the reader is not a writer
    db = Database(f"sqlite:///{tmp_path / 'sync.sqlite3'}")
    try:
        with db.engine.connect() as connection:
            assert connection.exec_driver_sql("PRAGMA synchronous").scalar() == 2
        assert Settings(data_dir=tmp_path).sqlite_synchronous == "FULL"
    finally:
        db.dispose()
    relaxed = Database(f"sqlite:///{tmp_path / 'sync.sqlite3'}", sqlite_synchronous="NORMAL")
    try:
        with relaxed.engine.connect() as connection:
            assert connection.exec_driver_sql("PRAGMA synchronous").scalar() == 1
    finally:
        relaxed.dispose()


def _age(path, seconds: float) -> None:
    past = time.time() - seconds
    os.utime(path, (past, past))


def test_orphan_and_partial_files_are_cleaned_while_running(tmp_path, database_url):
    settings = make_settings(tmp_path / "data", database_url, run_schedules=False, maintenance_every_s=0.2)
    with TestClient(create_app(settings)) as client:
        client.post(f"{API}/crossings", json=crossing_body(), headers=ADMIN)
        runtime = client.app.state.runtime
        storage = runtime.storage
        kept = client.post(f"{API}/crossings/{CROSSING_ID}/recordings",
                           content=write_recording(tmp_path / "a.mcap", seed=12).read_bytes(), headers=ADMIN)
        assert kept.status_code == 202
        with runtime.db.read_session() as session:
            kept_path = storage.resolve(session.get(Recording, kept.json()["id"]).path)
        # As a crash leaves them, long ago: a renamed file whose row was never committed, a partial
        # upload; and the same, just now (an upload between its rename and its commit).
        old_orphan = storage.resolve(storage.commit(storage.stage_bytes(b"orphan"), kind="profiles", suffix=".json"))
        new_orphan = storage.resolve(storage.commit(storage.stage_bytes(b"fresh"), kind="recordings", suffix=".mcap"))
        old_part = storage.stage_bytes(b"partial").path
        new_part = storage.stage_bytes(b"streaming").path
        for path in (kept_path, old_orphan, old_part):
            _age(path, STALE_AFTER_S + 60)
        deadline = time.monotonic() + 30
        while (old_orphan.exists() or old_part.exists()) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not old_orphan.exists() and not old_part.exists()
        assert kept_path.exists() and new_orphan.exists() and new_part.exists()
        # the same bytes uploaded again refresh the file, so a cleanup pass cannot take it
        storage.commit(storage.stage_bytes(b"orphan"), kind="profiles", suffix=".json")
        assert clean_storage(db=runtime.db, storage=storage) == {"partial_uploads": 0, "orphan_files": 0}
        assert old_orphan.exists()
