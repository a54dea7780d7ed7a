"""Issue 20, items 1-6 and 13: body limits before parsing, key revocation and expiry, the page cookie,
health and metrics; what a caller without a valid key can make the server do."""

from __future__ import annotations

import asyncio
import json
import time
from datetime import datetime, timedelta, timezone

import pytest
from fastapi.testclient import TestClient

from service.api.app import create_app
from tests.service.factories import ADMIN_KEY, CROSSING_ID, auth, crossing_body, make_settings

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


def _asgi_request(app, method: str, path: str, headers: dict[str, str], chunks: list[bytes]) -> tuple[int, dict, int]:
    """Call the ASGI app directly: (status, problem body, chunks the app pulled from the client)."""
    pulled = 0
    sent: list[dict] = []

    async def receive():
        nonlocal pulled
        if pulled < len(chunks):
            pulled += 1
            return {"type": "http.request", "body": chunks[pulled - 1], "more_body": pulled < len(chunks)}
        return {"type": "http.disconnect"}

    async def send(message):
        sent.append(message)

    scope = {"type": "http", "asgi": {"version": "3.0"}, "http_version": "1.1", "method": method, "scheme": "http",
             "path": path, "raw_path": path.encode(), "query_string": b"", "root_path": "",
             "headers": [(k.lower().encode(), v.encode()) for k, v in headers.items()],
             "client": ("127.0.0.1", 5000), "server": ("127.0.0.1", 8000)}
    asyncio.run(app(scope, receive, send))
    start = next(m for m in sent if m["type"] == "http.response.start")
    body = b"".join(m.get("body", b"") for m in sent if m["type"] == "http.response.body")
    return start["status"], json.loads(body), pulled


def test_bodies_over_the_route_limit_answer_413_before_they_are_read(tmp_path, database_url):
    settings = make_settings(tmp_path / "data", database_url, run_schedules=False, max_json_bytes=4096,
                             max_profiles_bytes=8192, max_upload_bytes=65536)
    with TestClient(create_app(settings)) as client:
        big_json = json.dumps({"role": "viewer", "pad": "x" * 10_000})
        # No key: FastAPI would parse the body before the key dependency runs; the limit comes first.
        for path in (f"{API}/keys", f"{API}/crossings", f"{API}/schedules"):
            answer = client.post(path, content=big_json, headers={"Content-Type": "application/json"})
            assert answer.status_code == 413, (path, answer.text)
            assert answer.headers["content-type"].startswith("application/problem+json")
            assert "4096 bytes" in answer.json()["detail"] and "SHM_MAX_JSON_BYTES" in answer.json()["detail"]
        # A declared Content-Length over the limit is answered without pulling a byte of the body.
        status, problem, pulled = _asgi_request(client.app, "POST", f"{API}/keys",
                                                {"content-length": str(10**9), "content-type": "application/json"},
                                                [b"{" * 1000] * 5)
        assert (status, pulled) == (413, 0) and problem["status"] == 413
        # No Content-Length (chunked): counted while it streams, 413 as soon as it passes the limit.
        status, problem, pulled = _asgi_request(client.app, "POST", f"{API}/crossings",
                                                {"content-type": "application/json", **ADMIN},
                                                [b" " * 3000] * 10)
        assert status == 413 and pulled == 2, (status, problem, pulled)
        # Each route its own limit: profiles and recordings are larger than JSON, and stated.
        profiles = client.post(f"{API}/crossings/{CROSSING_ID}/profiles", content=b" " * 9000, headers=ADMIN)
        assert profiles.status_code == 413 and "SHM_MAX_PROFILES_BYTES" in profiles.json()["detail"]
        assert client.post(f"{API}/crossings", json=crossing_body(), headers=ADMIN).status_code == 201
        small_profiles = client.post(f"{API}/crossings/{CROSSING_ID}/profiles", content=b"{" * 6000, headers=ADMIN)
        assert small_profiles.status_code == 422  # within its limit (over the JSON one): parsed and refused
        upload = client.post(f"{API}/crossings/{CROSSING_ID}/recordings", content=b"\0" * 70_000, headers=ADMIN)
        assert upload.status_code == 413 and "SHM_MAX_UPLOAD_BYTES" in upload.json()["detail"]
        assert client.post(f"{API}/keys", json={"role": "viewer"}, headers=ADMIN).status_code == 201
        assert not list((tmp_path / "data" / "tmp").glob("*.part"))


def test_keys_are_listed_revoked_and_expire_at_once(tmp_path, database_url, monkeypatch, capsys):
    from service.cli import main
    from service.db.models import ApiKey

    settings = make_settings(tmp_path / "data", database_url, run_schedules=False)
    with TestClient(create_app(settings)) as client:
        viewer = client.post(f"{API}/keys", json={"role": "viewer"}, headers=ADMIN).json()
        soon = (datetime.now(timezone.utc) + timedelta(hours=1)).isoformat()
        engineer = client.post(f"{API}/keys", json={"role": "engineer", "expires_at": soon}, headers=ADMIN).json()
        assert engineer["expires_at"] and viewer["expires_at"] is None
        past = (datetime.now(timezone.utc) - timedelta(seconds=1)).isoformat()
        assert client.post(f"{API}/keys", json={"role": "viewer", "expires_at": past}, headers=ADMIN).status_code == 422

        assert client.get(f"{API}/crossings", headers=auth(viewer["key"])).status_code == 200
        deadline = time.monotonic() + 10
        while True:  # last_used_at is written on a thread of its own, just after the request
            listing = client.get(f"{API}/keys", headers=ADMIN)
            used = {row["id"]: row["last_used_at"] for row in listing.json()["items"]}[viewer["id"]]
            if used is not None or time.monotonic() > deadline:
                break
            time.sleep(0.05)
        assert listing.status_code == 200
        assert viewer["key"] not in listing.text and engineer["key"] not in listing.text and ADMIN_KEY not in listing.text
        rows = {row["id"]: row for row in listing.json()["items"]}
        assert set(rows) >= {viewer["id"], engineer["id"]} and listing.json()["next"] is None
        assert rows[viewer["id"]]["role"] == "viewer" and rows[viewer["id"]]["last_used_at"] is not None
        assert rows[engineer["id"]]["last_used_at"] is None and rows[engineer["id"]]["expires_at"]
        assert all(row["active"] and row["created_at"] for row in rows.values())
        first = client.get(f"{API}/keys", params={"limit": 1}, headers=ADMIN).json()
        second = client.get(f"{API}/keys", params={"limit": 1, "cursor": first["next"]}, headers=ADMIN).json()
        assert len(first["items"]) == 1 and second["items"][0]["id"] > first["items"][0]["id"]
        assert client.get(f"{API}/keys", headers=auth(viewer["key"])).status_code == 403

        assert client.delete(f"{API}/keys/{viewer['id']}", headers=auth(engineer["key"])).status_code == 403
        assert client.delete(f"{API}/keys/{viewer['id']}", headers=ADMIN).status_code == 204
        refused = client.get(f"{API}/crossings", headers=auth(viewer["key"]))
        assert refused.status_code == 401 and refused.headers["www-authenticate"] == "Bearer"
        assert client.delete(f"{API}/keys/{viewer['id']}", headers=ADMIN).status_code == 204  # already revoked
        assert client.delete(f"{API}/keys/999999", headers=ADMIN).status_code == 404
        admin_id = next(row["id"] for row in rows.values() if row["role"] == "admin")
        assert client.delete(f"{API}/keys/{admin_id}", headers=ADMIN).status_code == 409  # the last admin key
        revoked = {row["id"]: row for row in client.get(f"{API}/keys", headers=ADMIN).json()["items"]}[viewer["id"]]
        assert revoked["revoked_at"] and not revoked["active"]

        assert client.get(f"{API}/crossings", headers=auth(engineer["key"])).status_code == 200
        with client.app.state.runtime.db.session() as session:  # as if its hour had passed
            session.get(ApiKey, engineer["id"]).expires_at = datetime.now(timezone.utc) - timedelta(seconds=1)
        assert client.get(f"{API}/crossings", headers=auth(engineer["key"])).status_code == 401

    monkeypatch.setenv("SHM_DATA_DIR", str(tmp_path / "data"))
    monkeypatch.setenv("SHM_DATABASE_URL", database_url)
    capsys.readouterr()
    assert main(["keys", "create", "--role", "viewer", "--expires-at", "2999-01-01", "--json"]) == 0
    created = json.loads(capsys.readouterr().out)
    assert created["expires_at"].startswith("2999-01-01T00:00:00")
    assert main(["keys", "list", "--json"]) == 0
    listed = json.loads(capsys.readouterr().out)["keys"]
    assert created["key"] not in json.dumps(listed)
    assert {row["id"]: row["active"] for row in listed}[viewer["id"]] is False
    assert main(["keys", "revoke", str(created["id"])]) == 0
    assert main(["keys", "revoke", "999999"]) == 2
    with TestClient(create_app(settings)) as client:
        assert client.get(f"{API}/crossings", headers=auth(created["key"])).status_code == 401
