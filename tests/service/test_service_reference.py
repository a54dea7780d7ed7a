"""PUT/GET/DELETE /crossings/{id}/reference, and the report in history mode when a reference period is set."""

from __future__ import annotations

import pytest
from fastapi.testclient import TestClient

from service.api.app import create_app
from tests.service.factories import (ADMIN_KEY, CROSSING_ID, DAY0_NS, HOUR_NS, auth, crossing_body, make_settings,
                                     wait_job, write_recording)

pytestmark = pytest.mark.service

API = "/api/v1"
ADMIN = auth(ADMIN_KEY)
DAY_NS = 24 * HOUR_NS


def _keys(client) -> tuple[dict, dict]:
    engineer = auth(client.post(f"{API}/keys", json={"role": "engineer"}, headers=ADMIN).json()["key"])
    viewer = auth(client.post(f"{API}/keys", json={"role": "viewer"}, headers=ADMIN).json()["key"])
    return engineer, viewer


def test_reference_period_put_get_delete_roles_and_invalid_bodies(tmp_path, database_url):
    settings = make_settings(tmp_path / "data", database_url)
    with TestClient(create_app(settings)) as client:
        engineer, viewer = _keys(client)
        assert client.post(f"{API}/crossings", json=crossing_body(), headers=engineer).status_code == 201
        url = f"{API}/crossings/{CROSSING_ID}/reference"
        period = {"from": "2026-11-02", "to": "2026-11-03T12:00:00Z"}

        assert client.get(url, headers=viewer).status_code == 404
        assert client.put(url, json=period).status_code == 401
        assert client.put(url, json=period, headers=viewer).status_code == 403
        put = client.put(url, json=period, headers=engineer)
        assert put.status_code == 200, put.text
        assert put.json() == {**put.json(), "crossing_id": CROSSING_ID, "from": "2026-11-02T00:00:00.000000Z",
                              "to": "2026-11-03T12:00:00.000000Z"}
        got = client.get(url, headers=viewer)
        assert got.status_code == 200 and got.json()["from"] == put.json()["from"]
        # replaced, not added
        again = client.put(url, json={"from": "2026-11-05", "to": "2026-11-06"}, headers=engineer)
        assert again.status_code == 200 and client.get(url, headers=viewer).json()["to"] == "2026-11-07T00:00:00.000000Z"

        answers = [
            client.put(url, json={"from": "2026-11-03", "to": "2026-11-02T00:00:00Z"}, headers=engineer),
            client.put(url, json={"from": "2026-11-03T00:00:00Z", "to": "2026-11-03T00:00:00Z"}, headers=engineer),
            client.put(url, json={"from": "yesterday", "to": "2026-11-03"}, headers=engineer),
            client.put(url, json={"from": "2026-11-02"}, headers=engineer),
            client.put(url, json={"from": "2026-11-02", "to": "2026-11-03", "extra": 1}, headers=engineer),
        ]
        assert [a.status_code for a in answers] == [422] * 5
        assert "'to' must lie after 'from'" in answers[0].json()["detail"]
        assert "'to' must lie after 'from'" in answers[1].json()["detail"]
        assert "ISO 8601" in answers[2].json()["detail"]
        unknown = client.put(f"{API}/crossings/XO-NONE/reference", json=period, headers=engineer)
        assert unknown.status_code == 404 and "XO-NONE" in unknown.json()["detail"]
        assert client.get(f"{API}/crossings/XO-NONE/reference", headers=viewer).status_code == 404
        for answer in (*answers, unknown):
            assert str(tmp_path) not in answer.text
        # a rejected PUT changed nothing
        assert client.get(url, headers=viewer).json()["from"] == "2026-11-05T00:00:00.000000Z"

        assert client.delete(url, headers=viewer).status_code == 403
        assert client.delete(url, headers=engineer).status_code == 204
        assert client.get(url, headers=viewer).status_code == 404
        assert client.delete(url, headers=engineer).status_code == 404


def _report_when_computed(client, viewer, engineer):
    """The crossing's report: a miss answers 202 with the assessment job it queued (issue 20 item 5); wait for
    that job, then read the report it made."""
    url = f"{API}/crossings/{CROSSING_ID}/report"
    answer = client.get(url, headers=viewer)
    if answer.status_code == 202:
        wait_job(client.get, answer.json()["job_id"], engineer)
        answer = client.get(url, headers=viewer)
    return answer


def test_report_is_history_mode_with_a_reference_and_design_mode_without(tmp_path, database_url, monkeypatch):
    import service.jobs.assessment as assessment_job

    monkeypatch.setattr(assessment_job, "DEFAULT_MC_WHEELS", 10)   # the stage, not the Monte Carlo, is tested
    monkeypatch.setenv("SHM_COMPARATOR_WORKERS", "1")
    settings = make_settings(tmp_path / "data", database_url)
    # day 0: the reference period; days 2 and 3: the crossing since then (same synthetic healthy crossing)
    files = [write_recording(tmp_path / f"d{day}.mcap", start_ns=DAY0_NS + day * DAY_NS, n_passages=12, seed=day,
                             passage_every_ns=HOUR_NS // 2) for day in (0, 2, 3)]
    with TestClient(create_app(settings)) as client:
        engineer, viewer = _keys(client)
        assert client.post(f"{API}/crossings", json=crossing_body(), headers=engineer).status_code == 201
        for f in files:
            answer = client.post(f"{API}/crossings/{CROSSING_ID}/recordings", content=f.read_bytes(), headers=engineer)
            assert wait_job(client.get, answer.json()["job_id"], engineer)["status"] == "done"

        design = _report_when_computed(client, viewer, engineer)
        assert design.status_code == 200, design.text
        assert design.json()["mode"] == "design" and design.json()["counts"]["n_recordings"] == 3
        assert all("margin" in c for c in design.json()["decision"]["criteria"])

        reference = {"from": "2026-11-02", "to": "2026-11-03"}
        assert client.put(f"{API}/crossings/{CROSSING_ID}/reference", json=reference, headers=engineer).status_code == 200
        history = _report_when_computed(client, viewer, engineer)
        assert history.status_code == 200, history.text
        doc = history.json()
        assert doc["mode"] == "history" and doc["stage"] == "as_designed", doc["decided_by"]
        assert doc["counts"]["n_recordings"] == 2 and doc["reference"]["counts"]["n_recordings"] == 1
        assert doc["reference"]["period_set"] == {"from": "2026-11-02T00:00:00.000000Z",
                                                  "to": "2026-11-04T00:00:00.000000Z"}

        # a reference period that holds no recording fails its assessment with a clear reason naming the
        # period, not a path; the report resource says so with what exists (status "failed", docs/service.md)
        empty = {"from": "2026-10-01", "to": "2026-10-02"}
        assert client.put(f"{API}/crossings/{CROSSING_ID}/reference", json=empty, headers=engineer).status_code == 200
        answer = _report_when_computed(client, viewer, engineer)
        assert answer.status_code == 200 and answer.json()["status"] == "failed", answer.text
        assert "holds no ingested recording" in answer.json()["detail"]
        assert str(tmp_path) not in answer.text

        assert client.delete(f"{API}/crossings/{CROSSING_ID}/reference", headers=engineer).status_code == 204
        assert _report_when_computed(client, viewer, engineer).json()["mode"] == "design"
