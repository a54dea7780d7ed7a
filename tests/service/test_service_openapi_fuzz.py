"""Schemathesis's default checks against a live ``shm serve`` (bounded examples and time).

Every default check runs (server errors, documented status codes, content types,
response schemas and headers, rejected invalid data, ignored authentication, ...),
in positive and negative mode for every operation. One refinement: a 422 to a
request the OpenAPI document allows is accepted when it is a ``rule-broken``
problem, a rule JSON Schema cannot state (two fields that must differ, a day
that does not exist, an MCAP body); a ``validation`` problem for such a request
still fails, since it means the document is looser than the validation.
"""

from __future__ import annotations

import time

import httpx
import pytest
import schemathesis
from hypothesis import HealthCheck, given, settings
from schemathesis import GenerationMode
from schemathesis.specs.openapi.checks import positive_data_acceptance

from service.api.problems import PROBLEM_MEDIA_TYPE, problem_type
from tests.service.factories import ADMIN_KEY, CROSSING_ID, auth, crossing_body, write_recording
from tests.service.server import Server

pytestmark = pytest.mark.service

EXAMPLES_PER_OPERATION_AND_MODE = 8
TIME_BUDGET_S = 45.0


def positive_data_acceptance_beyond_schema(ctx, response, case):
    """The default positive_data_acceptance, except for 422 problems that name a rule beyond JSON Schema."""
    if (response.status_code == 422 and response.headers.get("content-type", [""])[0] == PROBLEM_MEDIA_TYPE
            and response.json().get("type") == problem_type("rule-broken")):
        return None
    return positive_data_acceptance(ctx, response, case)


@pytest.fixture
def live_server(tmp_path, database_url, monkeypatch):
    monkeypatch.delenv("SHM_DASK_SCHEDULER", raising=False)
    env = {"SHM_DATA_DIR": str(tmp_path / "data"), "SHM_DATABASE_URL": database_url, "SHM_ADMIN_KEY": ADMIN_KEY,
           "SHM_JOB_WORKERS": "1", "SHM_RUN_SCHEDULES": "false"}
    server = Server(env, log_path=tmp_path / "server.log").start()
    try:
        yield server
    finally:
        server.stop()


def test_default_checks_pass_on_a_live_server(tmp_path, live_server):
    headers = auth(ADMIN_KEY)
    with httpx.Client(base_url=live_server.url, headers=headers, timeout=30) as client:
        assert client.post("/api/v1/crossings", json=crossing_body()).status_code == 201
        recording = write_recording(tmp_path / "r.mcap").read_bytes()
        assert client.post(f"/api/v1/crossings/{CROSSING_ID}/recordings", content=recording).status_code == 202
    schema = schemathesis.openapi.from_url(f"{live_server.url}/openapi.json")
    failures: list[str] = []
    statuses: list[int] = []
    operations = [result.ok() for result in schema.get_all_operations()]
    started = time.monotonic()
    for operation in operations:
        for mode in (GenerationMode.POSITIVE, GenerationMode.NEGATIVE):
            if time.monotonic() - started > TIME_BUDGET_S:
                break

            @settings(max_examples=EXAMPLES_PER_OPERATION_AND_MODE, deadline=None, database=None,
                      derandomize=True, suppress_health_check=list(HealthCheck))
            @given(case=operation.as_strategy(generation_mode=mode))
            def exercise(case):
                try:
                    response = case.call_and_validate(
                        headers=headers, excluded_checks=[positive_data_acceptance],
                        additional_checks=[positive_data_acceptance_beyond_schema])
                except AssertionError as exc:  # schemathesis's FailureGroup: keep going, report all at the end
                    failures.append(f"{case.method} {case.formatted_path} ({mode.value}): {str(exc)[:400]}")
                    return
                statuses.append(response.status_code)

            exercise()
    elapsed = time.monotonic() - started
    assert len(operations) >= 20
    assert not failures, "\n".join(failures[:8])
    # the run did reach the API's logic, not only its 401/404/422 answers
    assert sum(200 <= s < 300 for s in statuses) >= len(operations)
    assert elapsed < TIME_BUDGET_S + 30
