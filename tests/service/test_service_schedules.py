"""Schedules: validation, firing, persistence across restarts, catching up a missed run."""

from __future__ import annotations

import time
from pathlib import Path
from datetime import timedelta

import pytest
from fastapi.testclient import TestClient
from sqlalchemy import select

from service.api.app import create_app
from service.db.models import Job, Schedule, utcnow
from tests.service.factories import ADMIN_KEY, CROSSING_ID, auth, crossing_body, make_settings

pytestmark = pytest.mark.service

API = "/api/v1"
ADMIN = auth(ADMIN_KEY)


def _jobs_of(runtime, schedule_id: str) -> list[Job]:
    with runtime.db.session() as session:
        return list(session.scalars(select(Job).where(Job.schedule_id == schedule_id)).all())


def _wait_for(predicate, timeout_s: float = 20.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.1)
    return predicate()


def test_schedule_validation(tmp_path, database_url):
    with TestClient(create_app(make_settings(tmp_path / "data", database_url))) as client:
        client.post(f"{API}/crossings", json=crossing_body(), headers=ADMIN)
        url = f"{API}/schedules"
        for bad in ({"crossing_id": CROSSING_ID, "task": "assess", "every": "P0D"},
                    {"crossing_id": CROSSING_ID, "task": "assess", "every": "banana"},
                    {"crossing_id": CROSSING_ID, "task": "reboot", "every": "P1D"},
                    {"crossing_id": CROSSING_ID, "task": "assess", "every": "P1D", "params": {"x": 1}},
                    {"crossing_id": CROSSING_ID, "task": "resimulate", "every": "P1D",
                     "params": {"options": {"speed_kmh": -5}}}):
            assert client.post(url, json=bad, headers=ADMIN).status_code == 422, bad
        missing = client.post(url, json={"crossing_id": "XO-NONE", "task": "assess", "every": "P1D"}, headers=ADMIN)
        assert missing.status_code == 404
        assert client.delete(f"{url}/{'0' * 32}", headers=ADMIN).status_code == 404


def test_schedules_fire_persist_and_catch_up(tmp_path, database_url):
    settings = make_settings(tmp_path / "data", database_url, min_schedule_every_s=1)
    with TestClient(create_app(settings)) as client:
        runtime = client.app.state.runtime
        client.post(f"{API}/crossings", json=crossing_body(), headers=ADMIN)
        fast = client.post(f"{API}/schedules", headers=ADMIN, json={
            "crossing_id": CROSSING_ID, "task": "resimulate", "every": "PT1S", "params": {"options": {"speed_kmh": 100}}})
        assert fast.status_code == 201, fast.text
        fast_id = fast.json()["id"]
        daily = client.post(f"{API}/schedules", headers=ADMIN,
                            json={"crossing_id": CROSSING_ID, "task": "assess", "every": "P1D"}).json()
        assert daily["every"] == "P1D"
        assert set(runtime.schedules.job_ids()) == {fast_id, daily["id"]}

        jobs = _wait_for(lambda: _jobs_of(runtime, fast_id))
        assert jobs and jobs[0].kind == "simulation"
        assert jobs[0].payload["options"]["speed_kmh"] == 100.0
        assert jobs[0].payload["geometry"] == "designed"  # no profiles uploaded: designed only
        assert client.delete(f"{API}/schedules/{fast_id}", headers=ADMIN).status_code == 204
        assert runtime.schedules.job_ids() == [daily["id"]]
        assert [s["id"] for s in client.get(f"{API}/schedules", headers=ADMIN).json()["items"]] == [daily["id"]]
        assert _jobs_of(runtime, daily["id"]) == []
        runtime.runner.wait_idle(60)

    # Restart: the daily schedule is back, with the same next run time.
    with TestClient(create_app(settings)) as client:
        runtime = client.app.state.runtime
        listed = client.get(f"{API}/schedules", headers=ADMIN).json()["items"]
        assert [(s["id"], s["next_run_at"]) for s in listed] == [(daily["id"], daily["next_run_at"])]
        assert runtime.schedules.job_ids() == [daily["id"]]
        with runtime.db.session() as session:
            # As if the service had been down when the run was due.
            session.get(Schedule, daily["id"]).next_run_at = utcnow() - timedelta(hours=2)

    with TestClient(create_app(settings)) as client:
        runtime = client.app.state.runtime
        jobs = _wait_for(lambda: _jobs_of(runtime, daily["id"]))
        assert len(jobs) == 1 and jobs[0].kind == "assessment"  # one catch-up run, coalesced
        assert jobs[0].payload["crossing"]["id"] == CROSSING_ID
        listed = client.get(f"{API}/schedules", headers=ADMIN).json()["items"][0]
        assert listed["last_run_at"] is not None and listed["next_run_at"] > listed["last_run_at"]
        runtime.runner.wait_idle(60)


def _profiles(measured_at: str, depth_mm: float) -> dict:
    ys = [-20.0 + 10.0 * i for i in range(10)]
    return {"format": "crossing-profiles/1", "crossing_id": CROSSING_ID, "kind": "measured", "measured_at": measured_at,
            "sections": [{"x_m": x, "points_mm": [[y, -depth_mm * (abs(y) < 15)] for y in ys]}
                         for x in (-0.5, 0.2, 0.6)]}


def test_resimulate_uses_designed_and_latest_measured(tmp_path, database_url):
    import json

    settings = make_settings(tmp_path / "data", database_url)
    with TestClient(create_app(settings)) as client:
        runtime = client.app.state.runtime
        # an accelerometer registered 0.45 m from the TP: the re-simulations put their sensor there
        client.post(f"{API}/crossings", json=crossing_body(accelerometer_x_m=0.45), headers=ADMIN)
        newer = client.post(f"{API}/crossings/{CROSSING_ID}/profiles", headers=ADMIN,
                            content=json.dumps(_profiles("2026-11-20T09:00:00Z", 1.0))).json()["id"]
        older = client.post(f"{API}/crossings/{CROSSING_ID}/profiles", headers=ADMIN,
                            content=json.dumps(_profiles("2026-10-01T09:00:00Z", 2.0))).json()["id"]
        assert newer != older
        schedule = client.post(f"{API}/schedules", headers=ADMIN,
                               json={"crossing_id": CROSSING_ID, "task": "resimulate", "every": "P7D"}).json()
        job_ids = runtime.schedules.fire(schedule["id"])
        assert len(job_ids) == 2
        with runtime.db.session() as session:
            payloads = [session.get(Job, job_id).payload for job_id in job_ids]
        assert [p["geometry"] for p in payloads] == ["designed", "measured"]
        assert payloads[1]["profiles_id"] == newer  # latest measured_at, though uploaded first
        assert "profiles" not in payloads[0]["options"]
        assert all(p["options"]["parameter_overrides"] == {"track": {"sensor_x_m": 0.45}} for p in payloads)
        runtime.runner.wait_idle(120)
        with runtime.db.session() as session:
            assert [session.get(Job, job_id).status for job_id in job_ids] == ["done", "done"]


def test_diagnosis_payload_carries_the_latest_assessment_residuals(tmp_path, database_url):
    """Issue 7: the comparator's unexplained residuals feed the diagnosis job started through the API."""
    from service.core.schedules import diagnosis_payload
    from service.db.models import Crossing

    residual = {"indicator": "impact_x_m", "measured": [0.207, 0.243], "simulated": 0.256,
                "suspected_sources": ["hanging_sleeper"]}
    with TestClient(create_app(make_settings(tmp_path / "data", database_url))) as client:
        assert client.post(f"{API}/crossings", json=crossing_body(), headers=ADMIN).status_code == 201
        runtime = client.app.state.runtime
        with runtime.db.session() as session:
            crossing = session.get(Crossing, CROSSING_ID)
            assert diagnosis_payload(session=session, storage=runtime.storage, crossing=crossing,
                                     request={})["residuals"] == []
            session.add(Job(id="a" * 32, kind="assessment", crossing_id=CROSSING_ID, status="done",
                            result={"residuals": [residual]}, finished_at=utcnow()))
            session.commit()
        with runtime.db.session() as session:
            crossing = session.get(Crossing, CROSSING_ID)
            payload = diagnosis_payload(session=session, storage=runtime.storage, crossing=crossing, request={})
        assert payload["residuals"] == [residual]
        # the before/after plot goes to the data folder, named by the inputs (a retried job writes the same file)
        plot_path = Path(payload["plot_path"])
        assert plot_path.parent == runtime.storage.root / "results" and plot_path.parent.is_dir()
        assert plot_path.name.startswith(f"diagnosis-{CROSSING_ID}-")
