"""GET /api/v1/crossings/{id}/report and the pages, on the embedded default (SQLite, local folder)."""

import pytest
from fastapi.testclient import TestClient

from service.api.app import create_app
from service.report.plots import PLOTS
from service.settings import Settings

pytestmark = pytest.mark.service
ADMIN = "test-admin-key-0123456789"
CROSSING = {"id": "XO-TEST-1", "crossing_angle": "1:9", "rail_profile": "54E1", "accelerometer_x_m": 0.3,
            "inductive_a_x_m": -7.2, "inductive_b_x_m": -6.0, "design": {}}


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    import os

    data = tmp_path_factory.mktemp("shm-data")
    url = os.environ.get("SHM_TEST_DATABASE_URL") or f"sqlite:///{data / 'shm.sqlite'}"
    if url == os.environ.get("SHM_TEST_DATABASE_URL"):
        from tests.service.conftest import reset_database

        reset_database(url)  # other tests' keys and crossings: this module's admin key must be the bootstrap one
    settings = Settings(data_dir=data, database_url=url, admin_key=ADMIN, run_schedules=False, job_workers=1)
    with TestClient(create_app(settings)) as c:
        yield c


def _auth(key=ADMIN):
    return {"Authorization": f"Bearer {key}"}


def test_report_needs_a_key_and_a_crossing(client):
    assert client.get("/api/v1/crossings/XO-NONE/report").status_code == 401
    assert client.get("/api/v1/crossings/XO-NONE/report", headers=_auth()).status_code == 404
    assert client.get("/crossings/XO-NONE").status_code == 401


def test_stored_assessment_is_the_report_and_the_page(client, report_doc):
    from service.core.jobs import create_job
    from service.core.crossings import get_crossing
    from service.core.schedules import assessment_payload

    assert client.post("/api/v1/crossings", json=CROSSING, headers=_auth()).status_code in (200, 201)
    # No recording yet: nothing to assess; the report says so (the crossing exists, so its report does)
    nothing = client.get("/api/v1/crossings/XO-TEST-1/report", headers=_auth())
    assert nothing.status_code == 200 and nothing.json()["status"] == "no_recordings"
    runtime = client.app.state.runtime
    with runtime.db.session() as session:
        payload = assessment_payload(session=session, storage=runtime.storage,
                                     crossing=get_crossing(session=session, crossing_id="XO-TEST-1"))
        job = create_job(session=session, kind="assessment", payload=payload, crossing_id="XO-TEST-1")
        from datetime import datetime, timezone

        job.status, job.result, job.finished_at = "done", report_doc, datetime.now(timezone.utc)
        session.commit()
    answer = client.get("/api/v1/crossings/XO-TEST-1/report", headers=_auth())
    assert answer.status_code == 200
    body = answer.json()
    assert body["stage"] == "highly_degraded" and body["damage_sources"][0]["id"] == "rail_geometry_wear"
    assert body["job_id"] and body["assessed_at"]
    assert body["diagnosis"]["status"] == "not_run"
    assert any("/api/v1/crossings/XO-TEST-1/diagnoses" in h for h in body["diagnosis"]["how_to_run"])

    page = client.get("/crossings/XO-TEST-1?key=" + ADMIN, follow_redirects=False)
    assert page.status_code == 303 and page.headers["location"] == "/crossings/XO-TEST-1"
    page = client.get("/crossings/XO-TEST-1")  # the cookie now carries the key
    assert page.status_code == 200 and "text/html" in page.headers["content-type"]
    assert page.text.count('<img class="plot"') == len(PLOTS)
    assert "No diagnosis has been run" in page.text and "shm diagnose" in page.text
    listing = client.get("/crossings")
    assert listing.status_code == 200 and 'href="/crossings/XO-TEST-1"' in listing.text
    assert "highly degraded" in listing.text


def test_stored_diagnosis_job_is_in_the_report_and_the_page(client, diagnosis_result):
    """After test_stored_assessment...: a done diagnosis job (a real run_diagnosis result) joins the report."""
    from datetime import datetime, timezone

    from service.core.jobs import create_job

    runtime = client.app.state.runtime
    with runtime.db.session() as session:
        job = create_job(session=session, kind="diagnosis", payload={"baseline": [], "recordings": []},
                         crossing_id="XO-TEST-1")
        job.status, job.result, job.finished_at = "done", diagnosis_result, datetime.now(timezone.utc)
        job_id = job.id
        session.commit()
    body = client.get("/api/v1/crossings/XO-TEST-1/report", headers=_auth()).json()
    from service.jobs.assessment import latest_residuals

    with runtime.db.session() as session:   # what a diagnosis payload can carry from the stored assessment
        assert body["residuals"] and latest_residuals(session=session, crossing_id="XO-TEST-1") == body["residuals"]
        assert latest_residuals(session=session, crossing_id="XO-NONE") == []
    diagnosis = body["diagnosis"]
    assert diagnosis["status"] == "done" and diagnosis["job_id"] == job_id and diagnosis["diagnosed_at"]
    # the small in-sample pad case is declined by the differential rule (docs/diagnosis.md): the page shows what
    # the stored job found, whatever it is
    assert diagnosis["mechanism"] == diagnosis_result["mechanism"]
    assert diagnosis["fit"] == diagnosis_result["fit"] and body["stage"] == "highly_degraded"
    page = client.get("/crossings/XO-TEST-1", headers=_auth()).text
    assert f"<code>{diagnosis_result['mechanism']}</code>" in page and "No diagnosis has been run" not in page
    assert page.count('<img class="diagnosis-plot"') == 1 and page.count('<img class="plot"') == len(PLOTS)


@pytest.mark.slow
def test_report_computed_from_uploaded_recordings_and_profiles(client):
    """Upload the worn sample crossing through the API; the first GET of the report assesses it."""
    import json
    import time
    from pathlib import Path

    sample = Path(__file__).resolve().parents[2] / "sample_data" / "worn"
    crossing = dict(CROSSING, id="XO-0142-L")
    assert client.post("/api/v1/crossings", json=crossing, headers=_auth()).status_code in (200, 201)
    ids = []
    for path in sorted(sample.glob("*.mcap"))[:2]:  # two days are enough for the route
        answer = client.post("/api/v1/crossings/XO-0142-L/recordings", content=path.read_bytes(),
                             headers={**_auth(), "Content-Type": "application/octet-stream"})
        assert answer.status_code in (200, 202), answer.text
        ids.append(answer.json()["id"])
    profiles = json.loads((sample / "profiles.json").read_text())
    assert client.post("/api/v1/crossings/XO-0142-L/profiles", json=profiles, headers=_auth()).status_code == 201
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline:
        states = {client.get(f"/api/v1/recordings/{rid}", headers=_auth()).json()["status"] for rid in ids}
        if states <= {"done", "failed"}:
            break
        time.sleep(0.5)
    assert states == {"done"}
    queued = client.get("/api/v1/crossings/XO-0142-L/report", headers=_auth())
    assert queued.status_code == 202, queued.text  # the assessment job runs on the executor, not in the web process
    job = queued.json()["job_id"]
    while client.get(f"/api/v1/jobs/{job}", headers=_auth()).json()["status"] not in ("done", "failed"):
        assert time.monotonic() < deadline + 600
        time.sleep(0.5)
    first = client.get("/api/v1/crossings/XO-0142-L/report", headers=_auth())
    assert first.status_code == 200, first.text
    report = first.json()
    assert report["job_id"] == job
    assert report["stage"] in ("degraded", "highly_degraded")
    assert report["damage_sources"][0]["id"] == "rail_geometry_wear"
    assert report["counts"]["n_recordings"] == 2 and report["versions"]["profiles"]
    again = client.get("/api/v1/crossings/XO-0142-L/report", headers=_auth()).json()
    assert again["job_id"] == report["job_id"]  # stored, not recomputed
