"""A crossing's time zone: per-day indicators count its local days; crossings registered without one keep UTC."""

from __future__ import annotations

import json

import pytest
from fastapi.testclient import TestClient

from ingest.indicators import indicators_per_day
from ingest.pipeline import process_file
from service.api.app import create_app
from tests.service.factories import ADMIN_KEY, CROSSING_ID, HOUR_NS, auth, crossing_body, make_settings, wait_job, \
    write_recording

pytestmark = pytest.mark.service

API = "/api/v1"
ADMIN = auth(ADMIN_KEY)
# UTC-8 in November (daylight saving time ended on 2026-11-01)
LOS_ANGELES = "America/Los_Angeles"


def test_per_day_indicators_count_the_crossings_local_days(tmp_path, database_url):
    # passages at 06:00Z and 18:00Z on 2 November and 06:00Z on 3 November: 22:00, 10:00 and 22:00 in Los Angeles
    recording = write_recording(tmp_path / "a.mcap", n_passages=3, passage_every_ns=12 * HOUR_NS, seed=2)
    wheels = process_file(recording).wheels
    with TestClient(create_app(make_settings(tmp_path / "data", database_url))) as client:
        engineer = auth(client.post(f"{API}/keys", json={"role": "engineer"}, headers=ADMIN).json()["key"])
        created = client.post(f"{API}/crossings", json=crossing_body(timezone=LOS_ANGELES), headers=engineer)
        assert created.status_code == 201, created.text
        assert created.json()["timezone"] == LOS_ANGELES
        # the same registration again without the field (a client from before it) is the same; another zone is not
        again = client.post(f"{API}/crossings", json=crossing_body(), headers=engineer)
        assert again.status_code == 200 and again.json()["timezone"] == LOS_ANGELES
        assert client.post(f"{API}/crossings", json=crossing_body(timezone="UTC"), headers=engineer).status_code == 409

        upload = client.post(f"{API}/crossings/{CROSSING_ID}/recordings", content=recording.read_bytes(),
                             headers=engineer)
        assert upload.status_code == 202, upload.text
        assert wait_job(client.get, upload.json()["job_id"], engineer)["status"] == "done"

        doc = client.get(f"{API}/crossings/{CROSSING_ID}/indicators", headers=engineer).json()
        assert doc["timezone"] == LOS_ANGELES
        assert [d["day"] for d in doc["per_day"]] == ["2026-11-01", "2026-11-02"]
        assert doc["per_day"] == json.loads(json.dumps(indicators_per_day(wheels, timezone=LOS_ANGELES)))
        # the same wheels in UTC days split the other way: two passages on 2 November, one on 3 November
        utc_days = indicators_per_day(wheels)
        assert [d["day"] for d in utc_days] == ["2026-11-02", "2026-11-03"]
        assert [d["n_wheels_all"] for d in utc_days] != [d["n_wheels_all"] for d in doc["per_day"]]


def test_a_crossing_registered_without_a_time_zone_is_utc_and_an_unknown_zone_is_a_422(tmp_path, database_url):
    with TestClient(create_app(make_settings(tmp_path / "data", database_url))) as client:
        engineer = auth(client.post(f"{API}/keys", json={"role": "engineer"}, headers=ADMIN).json()["key"])
        old_client = client.post(f"{API}/crossings", json=crossing_body(), headers=engineer)
        assert old_client.status_code == 201, old_client.text
        assert client.get(f"{API}/crossings/{CROSSING_ID}", headers=engineer).json()["timezone"] == "UTC"

        refused = client.post(f"{API}/crossings", json=crossing_body("XO-9", timezone="Mars/Olympus_Mons"),
                              headers=engineer)
        assert refused.status_code == 422
        assert "Mars/Olympus_Mons" in refused.text and "timezone" in refused.text
        schemas = client.get("/openapi.json").json()["components"]["schemas"]
        accepted = schemas["CrossingCreate"]["properties"]["timezone"]["enum"]
        assert LOS_ANGELES in accepted and "Mars/Olympus_Mons" not in accepted
        assert "timezone" in schemas["CrossingOut"]["properties"] and "timezone" in schemas["CrossingIndicators"]["properties"]


def test_the_time_zone_of_a_registered_crossing_is_changed_with_patch(tmp_path, database_url):
    recording = write_recording(tmp_path / "a.mcap", n_passages=3, passage_every_ns=12 * HOUR_NS, seed=2)
    with TestClient(create_app(make_settings(tmp_path / "data", database_url))) as client:
        keys = {role: auth(client.post(f"{API}/keys", json={"role": role}, headers=ADMIN).json()["key"])
                for role in ("viewer", "engineer")}
        engineer = keys["engineer"]
        # registered from the recording's installation metadata, which has no time zone: UTC
        upload = client.post(f"{API}/crossings/{CROSSING_ID}/recordings", params={"register": "true"},
                             content=recording.read_bytes(), headers=engineer)
        assert upload.status_code == 202, upload.text
        assert wait_job(client.get, upload.json()["job_id"], engineer)["status"] == "done"
        url = f"{API}/crossings/{CROSSING_ID}"
        assert [d["day"] for d in client.get(f"{url}/indicators", headers=engineer).json()["per_day"]] == [
            "2026-11-02", "2026-11-03"]

        assert client.patch(url, json={"timezone": LOS_ANGELES}, headers=keys["viewer"]).status_code == 403
        assert client.patch(url, json={"timezone": "Mars/Olympus_Mons"}, headers=engineer).status_code == 422
        assert client.patch(url, json={"crossing_angle": "1:12"}, headers=engineer).status_code == 422
        assert client.patch(f"{API}/crossings/XO-NONE", json={"timezone": LOS_ANGELES},
                            headers=engineer).status_code == 404
        changed = client.patch(url, json={"timezone": LOS_ANGELES}, headers=engineer)
        assert changed.status_code == 200, changed.text
        assert changed.json()["timezone"] == LOS_ANGELES == client.get(url, headers=engineer).json()["timezone"]
        assert [d["day"] for d in client.get(f"{url}/indicators", headers=engineer).json()["per_day"]] == [
            "2026-11-01", "2026-11-02"]
