"""The whole API flow through TestClient, on real recordings written by ingest's writer."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from fastapi.testclient import TestClient
from sqlalchemy import func, select

from ingest.indicators import compute_indicators, indicators_per_day
from ingest.pipeline import process_file
from service.api.app import create_app
from service.db.models import Passage, Recording, Wheel
from tests.service.factories import (ADMIN_KEY, CROSSING_ID, DAY0_NS, HOUR_NS, auth, crossing_body, make_settings,
                                     wait_job, write_recording)

pytestmark = pytest.mark.service

API = "/api/v1"
ADMIN = auth(ADMIN_KEY)


def _stored_files(data_dir: Path) -> list[Path]:
    return sorted(p for p in (data_dir / "recordings").rglob("*") if p.is_file())


def _profiles_document(crossing_id: str = CROSSING_ID) -> dict:
    ys = [-20.0 + 10.0 * i for i in range(10)]
    return {"format": "crossing-profiles/1", "crossing_id": crossing_id, "kind": "measured",
            "measured_at": "2026-11-02T09:30:00Z",
            "sections": [{"x_m": x, "points_mm": [[y, -0.01 * abs(y)] for y in ys]} for x in (-0.5, 0.18, 0.6)]}


def test_whole_flow(tmp_path, database_url):
    data_dir = tmp_path / "data"
    settings = make_settings(data_dir, database_url, max_upload_bytes=4 * 1024 * 1024)
    # 3 passages: facing on day 0 at 06:00 and 07:00 (trailing), and one facing 24 h later.
    recording_path = write_recording(tmp_path / "a.mcap", n_passages=3, passage_every_ns=12 * HOUR_NS, seed=1)
    expected = process_file(recording_path)

    with TestClient(create_app(settings)) as client:
        assert client.get(f"{API}/health").json()["status"] == "ok"
        engineer = auth(client.post(f"{API}/keys", json={"role": "engineer"}, headers=ADMIN).json()["key"])

        response = client.post(f"{API}/crossings", json=crossing_body(), headers=engineer)
        assert response.status_code == 201, response.text
        assert client.post(f"{API}/crossings", json=crossing_body(), headers=engineer).status_code == 200
        conflict = client.post(f"{API}/crossings", json=crossing_body(accelerometer_x_m=0.5), headers=engineer)
        assert conflict.status_code == 409

        body = recording_path.read_bytes()
        first = client.post(f"{API}/crossings/{CROSSING_ID}/recordings", content=body, headers=engineer)
        assert first.status_code == 202, first.text
        rid = first.json()["id"]
        assert first.json()["status"] == "queued"
        # The file is stored under its content address before the 202.
        import hashlib

        sha = hashlib.sha256(body).hexdigest()
        assert _stored_files(data_dir) == [data_dir / "recordings" / sha[:2] / f"{sha}.mcap"]

        again = client.post(f"{API}/crossings/{CROSSING_ID}/recordings", content=body, headers=engineer)
        assert again.status_code == 200 and again.json()["id"] == rid

        job = wait_job(client.get, first.json()["job_id"], engineer)
        assert job["status"] == "done", job
        assert job["result"]["recordings"][0]["crossing_id"] == CROSSING_ID
        status = client.get(f"{API}/recordings/{rid}", headers=engineer).json()
        assert status["status"] == "done" and status["error"] is None

        wheels = client.get(f"{API}/recordings/{rid}/wheels", headers=engineer).json()
        expected_entry = expected.to_dict()
        assert wheels["crossing_id"] == CROSSING_ID
        assert [p["wheels"] for p in wheels["passages"]] == [p["wheels"] for p in expected_entry["passages"]]
        assert len(wheels["passages"]) == 3

        # Indicators: the whole record, then day 0 only (the two first passages).
        all_wheels = expected.wheels
        whole = client.get(f"{API}/crossings/{CROSSING_ID}/indicators", headers=engineer).json()
        assert whole["indicators"] == json.loads(json.dumps(compute_indicators(all_wheels)))
        assert whole["per_day"] == json.loads(json.dumps(indicators_per_day(all_wheels)))
        assert len(whole["per_day"]) == 2
        day0 = client.get(f"{API}/crossings/{CROSSING_ID}/indicators",
                          params={"from": "2026-11-02", "to": "2026-11-02"}, headers=engineer).json()
        day0_wheels = [w for w in all_wheels if DAY0_NS <= w.time_ns < DAY0_NS + 18 * HOUR_NS]
        assert day0["indicators"]["n_wheels_all"] == len(day0_wheels) == 2 * expected.passages[0].n_wheels
        trailing = client.get(f"{API}/crossings/{CROSSING_ID}/indicators",
                              params={"direction": "trailing", "speed_kmh_min": 100, "speed_kmh_max": 150},
                              headers=engineer).json()
        expected_trailing = compute_indicators(all_wheels, direction="trailing", speed_kmh=(100, 150))
        assert trailing["indicators"] == json.loads(json.dumps(expected_trailing))
        assert trailing["indicators"]["n_wheels_all"] == expected.passages[1].n_wheels
        assert client.get(f"{API}/crossings/{CROSSING_ID}/indicators", params={"from": "yesterday"},
                          headers=engineer).status_code == 422

        # Running the ingest job again stores the same result, nothing duplicated.
        runtime = client.app.state.runtime
        with runtime.db.session() as session:
            before = session.scalar(select(func.count()).select_from(Wheel))
        runtime.runner.rerun(first.json()["job_id"])
        rerun = wait_job(client.get, first.json()["job_id"], engineer)
        assert rerun["status"] == "done" and rerun["attempts"] == 2
        assert rerun["result"] == job["result"]
        with runtime.db.session() as session:
            assert session.scalar(select(func.count()).select_from(Wheel)) == before == len(all_wheels)
            assert session.scalar(select(func.count()).select_from(Passage)) == 3
        assert client.get(f"{API}/recordings/{rid}/wheels", headers=engineer).json() == wheels

        crossing = client.get(f"{API}/crossings/{CROSSING_ID}", headers=engineer).json()
        assert crossing["n_recordings"] == 1
        assert [c["id"] for c in client.get(f"{API}/crossings", headers=engineer).json()["items"]] == [CROSSING_ID]

        # Profiles: a valid document is stored once; an invalid one names the rule.
        document = json.dumps(_profiles_document()).encode()
        profile = client.post(f"{API}/crossings/{CROSSING_ID}/profiles", content=document, headers=engineer)
        assert profile.status_code == 201, profile.text
        assert client.post(f"{API}/crossings/{CROSSING_ID}/profiles", content=document,
                           headers=engineer).json() == profile.json()
        bad = _profiles_document()
        bad["sections"].reverse()
        rejected = client.post(f"{API}/crossings/{CROSSING_ID}/profiles", content=json.dumps(bad), headers=engineer)
        assert rejected.status_code == 422 and "increasing x_m" in rejected.json()["detail"]

        # A simulation job finishes; its result is shm simulate's JSON when the simulator is there.
        simulation = client.post(f"{API}/crossings/{CROSSING_ID}/simulations", json={"speed_kmh": 120},
                                 headers=engineer)
        assert simulation.status_code == 202
        sim_job = wait_job(client.get, simulation.json()["job_id"], engineer, timeout_s=120)
        try:
            import sim.simulation  # noqa: F401
        except ImportError:
            assert sim_job["status"] == "failed" and "sim.simulation" in sim_job["error"]
        else:
            assert sim_job["status"] == "done", sim_job
            assert "impact_g" in sim_job["result"]

        for bad in ({"lateral_mm": 50}, {"effect": ["rail_geometry_wear:profiles=/etc/passwd"]},
                    {"effect": ["no_such_effect"]}, {"profiles_id": "0" * 32}, {"speed_kmh": "fast"}):
            rejected = client.post(f"{API}/crossings/{CROSSING_ID}/simulations", json=bad, headers=engineer)
            assert rejected.status_code in (404, 422), (bad, rejected.text)

        # A diagnosis job is created with the files of the periods.
        diagnosis = client.post(f"{API}/crossings/{CROSSING_ID}/diagnoses", headers=engineer, json={
            "baseline": {"from": "2026-11-02", "to": "2026-11-02"}, "recordings": {"from": "2026-11-03", "to": "2026-11-04"},
            "profiles_id": profile.json()["id"]})
        assert diagnosis.status_code == 202, diagnosis.text
        with runtime.db.session() as session:
            from service.db.models import Job

            payload = session.get(Job, diagnosis.json()["job_id"]).payload
        assert len(payload["baseline"]) == 1 and payload["profiles_id"] == profile.json()["id"]
        # waited for to its end: a job left running would hold the test cluster's one Dask worker thread, and
        # the next test's ingest job would wait behind it
        diagnosis_job = wait_job(client.get, diagnosis.json()["job_id"], engineer, timeout_s=900)
        assert diagnosis_job["status"] in ("done", "failed"), diagnosis_job

        listed = client.get(f"{API}/jobs", params={"crossing_id": CROSSING_ID}, headers=engineer).json()
        assert {j["kind"] for j in listed} == {"ingest", "simulation", "diagnosis"}
        assert [j["id"] for j in client.get(f"{API}/jobs", params={"kind": "ingest"}, headers=engineer).json()] == [
            first.json()["job_id"]]

        metrics = client.get("/metrics", headers=engineer).text
        assert 'shm_uploads_total{outcome="stored"}' in metrics and "shm_jobs_finished_total" in metrics
        assert "/api/v1/crossings/{crossing_id}/recordings" in client.get("/openapi.json").text
        assert client.get("/docs").status_code == 200


def test_rejected_uploads_store_nothing(tmp_path, database_url):
    data_dir = tmp_path / "data"
    settings = make_settings(data_dir, database_url, max_upload_bytes=2 * 1024 * 1024)
    other = write_recording(tmp_path / "other.mcap", crossing_id="XO-0999-R")
    moved = write_recording(tmp_path / "moved.mcap", accelerometer_x_m=0.35)
    angle = write_recording(tmp_path / "angle.mcap", crossing_angle="1:12")
    good = write_recording(tmp_path / "good.mcap")
    truncated = good.read_bytes()[:-200]

    with TestClient(create_app(settings)) as client:
        assert client.post(f"{API}/crossings", json=crossing_body(), headers=ADMIN).status_code == 201
        url = f"{API}/crossings/{CROSSING_ID}/recordings"

        cases = {
            "garbage": (b"not an mcap file at all" * 100, None),
            "empty": (b"", "MCAP"),
            "truncated": (truncated, None),
            "other crossing": (other.read_bytes(), "crossing_id"),
            "moved sensor": (moved.read_bytes(), "accelerometer_x_m"),
            "other angle": (angle.read_bytes(), "crossing_angle"),
        }
        for name, (content, rule_word) in cases.items():
            response = client.post(url, content=content, headers=ADMIN)
            assert response.status_code == 422, (name, response.text)
            assert response.json().get("rule"), name
            if rule_word:
                assert rule_word in response.json()["rule"], (name, response.json())
        too_big = client.post(url, content=b"\0" * (2 * 1024 * 1024 + 1), headers=ADMIN)
        assert too_big.status_code == 413

        def chunks():
            for _ in range(3):
                yield b"\0" * (1024 * 1024)

        assert client.post(url, content=chunks(), headers=ADMIN).status_code == 413  # no Content-Length
        assert client.post(f"{API}/crossings/NOPE/recordings", content=good.read_bytes(),
                           headers=ADMIN).status_code == 404

        assert _stored_files(data_dir) == []
        assert list((data_dir / "tmp").iterdir()) == []
        with client.app.state.runtime.db.session() as session:
            assert session.scalar(select(func.count()).select_from(Recording)) == 0

        # A good upload after all that is stored, and a rejected one later leaves it alone.
        accepted = client.post(url, content=good.read_bytes(), headers=ADMIN)
        assert accepted.status_code == 202
        assert client.post(url, content=moved.read_bytes(), headers=ADMIN).status_code == 422
        assert len(_stored_files(data_dir)) == 1
        assert wait_job(client.get, accepted.json()["job_id"], ADMIN)["status"] == "done"


def test_ids_and_paths_never_leave_storage(tmp_path, database_url):
    settings = make_settings(tmp_path / "data", database_url)
    with TestClient(create_app(settings)) as client:
        for crossing_id in ("../../etc", "..", "a/b", "%2e%2e", "x" * 65, ".hidden"):
            response = client.post(f"{API}/crossings", json=crossing_body(crossing_id), headers=ADMIN)
            assert response.status_code == 422, crossing_id
        for path in ("/crossings/..%2F..%2Fetc/recordings", "/crossings/%2e%2e/profiles"):
            assert client.post(API + path, content=b"x", headers=ADMIN).status_code in (404, 422)
        assert client.get(f"{API}/recordings/..%2F..%2Fshm.sqlite3", headers=ADMIN).status_code in (404, 422)
        assert client.get(f"{API}/recordings/{'0' * 32}", headers=ADMIN).status_code == 404

        from service.exceptions import InvalidRequest

        storage = client.app.state.runtime.storage
        with pytest.raises(InvalidRequest):
            storage.resolve("../outside")
        with pytest.raises(InvalidRequest):
            storage.relative_for("recordings", "../" + "0" * 61, ".mcap")

