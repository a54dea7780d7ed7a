"""Service hardening (issue 20, items 7-12): validation apart from the API process, profiles,
durability and cleanup, jobs, one runner among several processes, pagination and limits."""

from __future__ import annotations

import os
import signal
import threading
import time

import pytest
from fastapi.testclient import TestClient

from service.api.app import create_app
from service.core import recordings
from tests.service.factories import ADMIN_KEY, CROSSING_ID, auth, crossing_body, make_settings, write_recording

pytestmark = pytest.mark.service

API = "/api/v1"
ADMIN = auth(ADMIN_KEY)


def _validator_pids(timeout_s: float = 60.0) -> list[int]:
    deadline = time.monotonic() + timeout_s
    while len(pids := recordings.VALIDATORS.pids()) < recordings.VALIDATOR_PROCESSES:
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
