"""Against a real uvicorn server on loopback: the flow, 20 concurrent uploads, and a SIGKILL mid-ingest."""

from __future__ import annotations

import hashlib
import os
import signal
import time
from concurrent.futures import ThreadPoolExecutor

import httpx
import pytest

from tests.service.factories import (ADMIN_KEY, CROSSING_ID, DASK, DAY0_NS, HOUR_NS, auth, crossing_body,
                                     write_recording)
from tests.service.server import Server

pytestmark = pytest.mark.service

API = "/api/v1"
ADMIN = auth(ADMIN_KEY)


def _env(tmp_path, database_url, *, dask: str | None = DASK) -> dict[str, str]:
    env = {"SHM_DATA_DIR": str(tmp_path / "data"), "SHM_DATABASE_URL": database_url, "SHM_ADMIN_KEY": ADMIN_KEY,
           "SHM_JOB_WORKERS": "1", "SHM_LOG_LEVEL": "INFO"}
    if dask:
        env["SHM_DASK_SCHEDULER"] = dask
    else:
        env.pop("SHM_DASK_SCHEDULER", None)
    return env


@pytest.fixture
def server_env(tmp_path, database_url, monkeypatch):
    monkeypatch.delenv("SHM_DASK_SCHEDULER", raising=False)
    return _env(tmp_path, database_url)


def _wait(client: httpx.Client, job_id: str, timeout_s: float = 60.0) -> dict:
    deadline = time.monotonic() + timeout_s
    while True:
        body = client.get(f"{API}/jobs/{job_id}").json()
        if body["status"] in ("done", "failed") or time.monotonic() > deadline:
            return body
        time.sleep(0.05)


def test_flow_on_real_server(tmp_path, server_env):
    recording = write_recording(tmp_path / "a.mcap", n_passages=2).read_bytes()
    server = Server(server_env, log_path=tmp_path / "server.log").start()
    try:
        with httpx.Client(base_url=server.url, headers=ADMIN, timeout=30) as client:
            assert httpx.get(f"{server.url}{API}/health").json()["status"] == "ok"
            assert httpx.get(f"{server.url}{API}/crossings").status_code == 401
            assert client.post(f"{API}/crossings", json=crossing_body()).status_code == 201
            first = client.post(f"{API}/crossings/{CROSSING_ID}/recordings", content=recording,
                                headers={"Content-Type": "application/octet-stream"})
            assert first.status_code == 202
            again = client.post(f"{API}/crossings/{CROSSING_ID}/recordings", content=recording)
            assert again.status_code == 200 and again.json()["id"] == first.json()["id"]
            assert _wait(client, first.json()["job_id"])["status"] == "done"
            wheels = client.get(f"{API}/recordings/{first.json()['id']}/wheels").json()
            assert [p["direction"] for p in wheels["passages"]] == ["facing", "trailing"]
            indicators = client.get(f"{API}/crossings/{CROSSING_ID}/indicators").json()
            assert indicators["indicators"]["n_wheels_all"] == sum(len(p["wheels"]) for p in wheels["passages"])
            assert "shm_http_requests_total" in client.get("/metrics").text
    finally:
        server.stop()
    log = (tmp_path / "server.log").read_text()
    assert '"message": "request"' in log and ADMIN_KEY not in log


def test_twenty_concurrent_uploads(tmp_path, server_env):
    files = [write_recording(tmp_path / f"r{i}.mcap", start_ns=DAY0_NS + i * HOUR_NS, seed=i).read_bytes()
             for i in range(20)]
    server = Server(server_env, log_path=tmp_path / "server.log").start()
    try:
        with httpx.Client(base_url=server.url, headers=ADMIN, timeout=60) as client:
            assert client.post(f"{API}/crossings", json=crossing_body()).status_code == 201

        def upload(body: bytes) -> tuple[int, str, str]:
            with httpx.Client(base_url=server.url, headers=ADMIN, timeout=120) as own:
                response = own.post(f"{API}/crossings/{CROSSING_ID}/recordings", content=body)
                return response.status_code, response.json().get("id"), response.json().get("job_id")

        # 20 distinct recordings plus 5 more copies of the first, all at once.
        bodies = files + [files[0]] * 5
        with ThreadPoolExecutor(max_workers=len(bodies)) as pool:
            answers = list(pool.map(upload, bodies))
        codes = [code for code, _, _ in answers]
        assert codes[:20].count(202) >= 19 and set(codes) <= {200, 202}, codes
        ids = [rid for _, rid, _ in answers]
        assert len(set(ids[:20])) == 20
        assert set(ids[20:]) == {ids[0]}
        assert codes.count(202) == 20  # exactly one 202 per distinct recording

        with httpx.Client(base_url=server.url, headers=ADMIN, timeout=60) as client:
            job_ids = {job for _, _, job in answers}
            assert len(job_ids) == 20
            for job_id in job_ids:
                assert _wait(client, job_id, timeout_s=120)["status"] == "done"
            crossing = client.get(f"{API}/crossings/{CROSSING_ID}").json()
            assert crossing["n_recordings"] == 20
            indicators = client.get(f"{API}/crossings/{CROSSING_ID}/indicators").json()["indicators"]
            wheels_per_file = len(client.get(f"{API}/recordings/{ids[0]}/wheels").json()["passages"][0]["wheels"])
            assert indicators["n_wheels_all"] == 20 * wheels_per_file
        stored = sorted(p.name for p in (tmp_path / "data" / "recordings").rglob("*.mcap"))
        assert stored == sorted(f"{hashlib.sha256(b).hexdigest()}.mcap" for b in files)
    finally:
        server.stop()


def test_sigkill_during_ingest_then_restart(tmp_path, database_url, monkeypatch):
    """The job is in flight on a worker (stopped with SIGSTOP so the crash lands mid-job) when the
    server is killed; after a restart the recording is there once and its job completes."""
    monkeypatch.delenv("SHM_DASK_SCHEDULER", raising=False)
    env = _env(tmp_path, database_url, dask=None)  # the local pool: its workers are the server's children
    warm = write_recording(tmp_path / "warm.mcap", seed=1).read_bytes()
    target = write_recording(tmp_path / "target.mcap", start_ns=DAY0_NS + HOUR_NS, n_passages=2, seed=2).read_bytes()
    server = Server(env, log_path=tmp_path / "server.log").start()
    validators = set(server.children())  # spawned at start; the job pool's worker comes with the first job
    stopped: list[int] = []
    try:
        with httpx.Client(base_url=server.url, headers=ADMIN, timeout=30) as client:
            assert client.post(f"{API}/crossings", json=crossing_body()).status_code == 201
            warm_answer = client.post(f"{API}/crossings/{CROSSING_ID}/recordings", content=warm).json()
            assert _wait(client, warm_answer["job_id"])["status"] == "done"
            workers = [pid for pid in server.children() if pid not in validators
                       and b"resource_tracker" not in open(f"/proc/{pid}/cmdline", "rb").read()]
            assert workers, "the pool has a worker process after the first job"
            for pid in workers:
                os.kill(pid, signal.SIGSTOP)
                stopped.append(pid)
            answer = client.post(f"{API}/crossings/{CROSSING_ID}/recordings", content=target)
            assert answer.status_code == 202
            rid, job_id = answer.json()["id"], answer.json()["job_id"]
            assert client.get(f"{API}/recordings/{rid}").json()["status"] == "processing"
        for pid in server.kill():
            if pid not in stopped:
                stopped.append(pid)
    finally:
        for pid in stopped:
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        server.stop()

    restarted = Server(env, log_path=tmp_path / "server.log").start()
    try:
        with httpx.Client(base_url=restarted.url, headers=ADMIN, timeout=30) as client:
            job = _wait(client, job_id)
            assert job["status"] == "done" and job["attempts"] == 2, job
            recording = client.get(f"{API}/recordings/{rid}").json()
            assert recording["status"] == "done"
            wheels = client.get(f"{API}/recordings/{rid}/wheels").json()
            assert len(wheels["passages"]) == 2
            assert client.get(f"{API}/crossings/{CROSSING_ID}").json()["n_recordings"] == 2
            repeat = client.post(f"{API}/crossings/{CROSSING_ID}/recordings", content=target)
            assert repeat.status_code == 200 and repeat.json()["id"] == rid
            indicators = client.get(f"{API}/crossings/{CROSSING_ID}/indicators").json()["indicators"]
            warm_wheels = client.get(f"{API}/recordings/{warm_answer['id']}/wheels").json()
            n_expected = sum(len(p["wheels"]) for p in wheels["passages"] + warm_wheels["passages"])
            assert indicators["n_wheels_all"] == n_expected  # nothing duplicated
        assert len(list((tmp_path / "data" / "recordings").rglob("*.mcap"))) == 2
    finally:
        restarted.stop()


def _peak_rss_kib(pid: int) -> int:
    for line in open(f"/proc/{pid}/status"):
        if line.startswith("VmHWM:"):
            return int(line.split()[1])
    raise RuntimeError("no VmHWM")


def test_upload_streams_to_disk(tmp_path, server_env):
    """A 128 MiB body raises the server's peak memory by far less than its size: it is never held whole."""
    size_mib = 128
    server = Server(server_env, log_path=tmp_path / "server.log").start()
    try:
        with httpx.Client(base_url=server.url, headers=ADMIN, timeout=120) as client:
            assert client.post(f"{API}/crossings", json=crossing_body()).status_code == 201
            before_kib = _peak_rss_kib(server.process.pid)
            chunk = b"\0" * (1024 * 1024)
            response = client.post(f"{API}/crossings/{CROSSING_ID}/recordings",
                                   content=(chunk for _ in range(size_mib)))
            growth_mib = (_peak_rss_kib(server.process.pid) - before_kib) / 1024
        assert response.status_code == 422  # zeros are no MCAP file; nothing stored
        print(f"peak RSS growth {growth_mib:.1f} MiB")
        assert growth_mib < size_mib / 4, f"peak RSS grew by {growth_mib:.0f} MiB for a {size_mib} MiB upload"
        assert list((tmp_path / "data" / "recordings").rglob("*.mcap")) == []
        assert list((tmp_path / "data" / "tmp").iterdir()) == []
    finally:
        server.stop()
