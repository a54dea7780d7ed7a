"""Issue 20: what an operator needs before the service faces a network (body limits, keys, health, metrics)."""

from __future__ import annotations

import pytest
from fastapi.testclient import TestClient

from service.api.app import create_app
from tests.service.factories import ADMIN_KEY, auth, make_settings

pytestmark = pytest.mark.service

API = "/api/v1"
ADMIN = auth(ADMIN_KEY)


def test_health_is_minimal_without_a_key_and_metrics_need_one(tmp_path, database_url):
    settings = make_settings(tmp_path / "data", database_url, run_schedules=False)
    with TestClient(create_app(settings)) as client:
        for headers in ({}, auth("shm_not-a-valid-key")):
            anonymous = client.get(f"{API}/health", headers=headers)
            assert anonymous.status_code == 200 and anonymous.json() == {"status": "ok"}
        full = client.get(f"{API}/health", headers=ADMIN).json()
        assert full["status"] == "ok" and full["database_dialect"] in ("sqlite", "postgresql")
        assert full["versions"]["fastapi"] and full["executor"]

        refused = client.get("/metrics")
        assert refused.status_code == 401 and refused.headers["www-authenticate"] == "Bearer"
        assert "shm_http_requests_total" not in refused.text
        assert client.get("/metrics", headers=auth("shm_not-a-valid-key")).status_code == 401
        scraped = client.get("/metrics", headers=ADMIN)
        assert scraped.status_code == 200 and "shm_http_requests_total" in scraped.text

    public = settings.model_copy(update={"metrics_public": True})
    with TestClient(create_app(public)) as client:
        assert "shm_http_requests_total" in client.get("/metrics").text
