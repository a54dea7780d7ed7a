"""Issue 20, items 1, 2 and 6: body limits before parsing, key listing, revocation and expiry, and no server
path in any error message (item 13's health and metrics test is in test_service_hardening.py)."""

from __future__ import annotations

import asyncio
import json
import os
import re
import sys
import time
from datetime import datetime, timedelta, timezone
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from service.api.app import create_app
from service.db.models import Recording
from tests.service.factories import (ADMIN_KEY, CROSSING_ID, auth, crossing_body, make_settings, wait_job,
                                     write_recording)

pytestmark = pytest.mark.service

API = "/api/v1"
ADMIN = auth(ADMIN_KEY)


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
        assert client.get(f"{API}/keys", params={"cursor": "bm90LWEtY3Vyc29y"}, headers=ADMIN).status_code == 422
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


def _server_paths(text: str, known: list[str]) -> list[str]:
    """Server paths in ``text``: any of ``known``, or an absolute path whose top folder exists on this machine
    (URL paths such as /api/v1/crossings/... have no such folder)."""
    found = [path for path in known if path in text]
    for match in re.finditer(r"(?<![\w.~+=-])/(?:[\w.-]+/)+[\w.-]*", text):
        if os.path.isdir("/" + match.group(0).split("/")[1]):
            found.append(match.group(0))
    return found


def test_no_error_message_names_a_server_path(tmp_path, database_url):
    """The error corpus: every kind of refusal of the API and the pages, bad keys, roles, ids, bodies, recordings,
    profiles, periods, limits, and failed jobs; none may name a file or folder of the server."""
    settings = make_settings(tmp_path / "data", database_url, run_schedules=False, max_json_bytes=65536)
    good = write_recording(tmp_path / "good.mcap", n_passages=1).read_bytes()
    other = write_recording(tmp_path / "other.mcap", crossing_id="XO-OTHER", seed=2).read_bytes()
    moved = write_recording(tmp_path / "moved.mcap", seed=3, accelerometer_x_m=0.5).read_bytes()
    c = CROSSING_ID
    corpus: list[tuple[str, str, dict]] = []
    with TestClient(create_app(settings)) as client:
        viewer = auth(client.post(f"{API}/keys", json={"role": "viewer"}, headers=ADMIN).json()["key"])
        assert client.post(f"{API}/crossings", json=crossing_body(), headers=ADMIN).status_code == 201
        uploaded = client.post(f"{API}/crossings/{c}/recordings", content=good, headers=ADMIN).json()
        assert wait_job(client.get, uploaded["job_id"], ADMIN)["status"] == "done"
        unknown = "0" * 32
        for headers in ({}, auth("shm_not-a-valid-key"), viewer):
            corpus += [("GET", f"{API}/crossings", {"headers": headers}),
                       ("POST", f"{API}/crossings", {"headers": headers, "json": crossing_body("XO-2")}),
                       ("POST", f"{API}/crossings/{c}/recordings", {"headers": headers, "content": good}),
                       ("POST", f"{API}/keys", {"headers": headers, "json": {"role": "admin"}}),
                       ("DELETE", f"{API}/keys/1", {"headers": headers}),
                       ("GET", "/metrics", {"headers": headers}),
                       ("GET", f"/crossings/{c}", {"headers": headers})]
        corpus += [
            ("GET", f"{API}/crossings/XO-NONE", {}), ("GET", f"{API}/recordings/{unknown}", {}),
            ("GET", f"{API}/recordings/{unknown}/wheels", {}), ("GET", f"{API}/jobs/{unknown}", {}),
            ("DELETE", f"{API}/schedules/{unknown}", {}), ("DELETE", f"{API}/keys/999999", {}),
            ("GET", f"{API}/crossings/XO-NONE/report", {}), ("GET", "/crossings/XO-NONE", {}),
            ("GET", f"{API}/crossings/{c}/reference", {}), ("PATCH", f"{API}/crossings", {}),
            ("GET", f"{API}/crossings/..%2F..%2Fetc", {}), ("GET", f"{API}/recordings/..%2Fshm.sqlite3", {}),
            ("POST", f"{API}/crossings", {"content": b"{not json", "headers": {"content-type": "application/json"}}),
            ("POST", f"{API}/crossings", {"json": crossing_body(crossing_angle="9 to 1")}),
            ("POST", f"{API}/crossings", {"json": crossing_body(accelerometer_x_m=0.9)}),
            ("POST", f"{API}/crossings", {"content": b"[" * 60000, "headers": {"content-type": "application/json"}}),
            ("POST", f"{API}/crossings", {"content": b" " * 70000, "headers": {"content-type": "application/json"}}),
            ("POST", f"{API}/keys", {"json": {"role": "root"}}),
            ("POST", f"{API}/keys", {"json": {"role": "viewer", "expires_at": "2000-01-01T00:00:00Z"}}),
            ("POST", f"{API}/crossings/{c}/recordings", {"content": b""}),
            ("POST", f"{API}/crossings/{c}/recordings", {"content": b"\x89MCAP0\r\n" + b"\0" * 4000}),
            ("POST", f"{API}/crossings/{c}/recordings", {"content": good[: len(good) // 2]}),
            ("POST", f"{API}/crossings/{c}/recordings", {"content": good[:-64] + b"\0" * 64}),
            ("POST", f"{API}/crossings/{c}/recordings", {"content": other}),
            ("POST", f"{API}/crossings/{c}/recordings", {"content": moved}),
            ("POST", f"{API}/crossings/XO-NONE/recordings", {"content": good}),
            ("POST", f"{API}/crossings/{c}/profiles", {"content": b"{not json"}),
            ("POST", f"{API}/crossings/{c}/profiles", {"content": b"[" * 100000}),
            ("POST", f"{API}/crossings/{c}/profiles", {"json": {"format": "crossing-profiles/1", "crossing_id": c}}),
            ("POST", f"{API}/crossings/{c}/profiles", {"json": {"format": "other/9"}}),
            ("POST", f"{API}/crossings/{c}/simulations", {"json": {"effect": ["profiles=/etc/passwd"]}}),
            ("POST", f"{API}/crossings/{c}/simulations", {"json": {"effect": ["no_such_effect"]}}),
            ("POST", f"{API}/crossings/{c}/simulations", {"json": {"speed_kmh": -5}}),
            ("POST", f"{API}/crossings/{c}/simulations", {"json": {"profiles_id": unknown}}),
            ("POST", f"{API}/crossings/{c}/diagnoses", {"json": {"baseline": {"from": "2026-02-30", "to": "x"}}}),
            ("POST", f"{API}/crossings/{c}/diagnoses", {"json": {"baseline": {"from": "2026-11-01", "to": "2026-11-02"},
                                                                "recordings": {"from": "2026-11-03", "to": "2026-11-04"},
                                                                "profiles_id": unknown}}),
            ("PUT", f"{API}/crossings/{c}/reference", {"json": {"from": "2026-11-05", "to": "2026-11-01"}}),
            ("GET", f"{API}/crossings/{c}/indicators", {"params": {"from": "yesterday"}}),
            ("GET", f"{API}/crossings/{c}/indicators", {"params": {"from": "9999-12-31", "to": "99999-01-01"}}),
            ("POST", f"{API}/schedules", {"json": {"crossing_id": c, "task": "assess", "every": "often"}}),
            ("POST", f"{API}/schedules", {"json": {"crossing_id": "XO-NONE", "task": "assess", "every": "P1D"}}),
            ("GET", "/crossings?key=shm_not-a-valid-key", {}),
            ("GET", f"/crossings/{c}", {}),  # too few wheels: the page of what exists
            ("GET", f"{API}/crossings/{c}/report", {}),
        ]
        texts: list[tuple[str, int, str]] = []
        for method, path, kwargs in corpus:
            kwargs = dict(kwargs)
            headers = kwargs.pop("headers", ADMIN)
            answer = client.request(method, path, headers=headers, follow_redirects=False, **kwargs)
            assert answer.status_code < 500, (method, path, answer.text)
            texts.append((f"{method} {path}", answer.status_code, answer.text))
        assert sum(status >= 400 for _, status, _ in texts) >= len(corpus) - 5  # the viewer's reads, the pages
        # Failed jobs: a diagnosis of periods without recordings fails on the worker; its error is served.
        diagnosis = client.post(f"{API}/crossings/{c}/diagnoses", headers=ADMIN, json={
            "baseline": {"from": "2020-01-01", "to": "2020-01-02"}, "recordings": {"from": "2020-02-01", "to": "2020-02-02"}})
        if diagnosis.status_code == 202:
            job = wait_job(client.get, diagnosis.json()["job_id"], ADMIN, timeout_s=120)
            texts.append(("diagnosis job", 200, json.dumps(job)))
            texts.append(("jobs list", 200, client.get(f"{API}/jobs", headers=ADMIN).text))
        else:
            texts.append(("POST diagnoses without recordings", diagnosis.status_code, diagnosis.text))
        # A stored file that went bad (bit rot) fails its ingest job on the worker, which names the file it read.
        runtime = client.app.state.runtime
        with runtime.db.read_session() as session:
            stored = runtime.storage.resolve(session.get(Recording, uploaded["id"]).path)
        stored.write_bytes(stored.read_bytes()[:1000])
        runtime.runner.rerun(uploaded["job_id"])
        rerun = wait_job(client.get, uploaded["job_id"], ADMIN, timeout_s=120)
        assert rerun["status"] == "failed" and rerun["error"], rerun
        texts.append(("failed ingest job", 200, json.dumps(rerun)))
        texts.append(("failed recording", 200, client.get(f"{API}/recordings/{uploaded['id']}", headers=ADMIN).text))
        data_dir = settings.data_dir
        known = sorted({str(tmp_path), str(tmp_path.resolve()), str(data_dir), str(data_dir.resolve()),
                        str(Path(__file__).resolve().parents[2]), sys.prefix, os.getcwd()}, key=len, reverse=True)
        leaks = {(what, status): paths for what, status, body in texts if (paths := _server_paths(body, known))}
        assert not leaks, leaks
