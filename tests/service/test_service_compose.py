"""docker-compose.yml and the Dockerfile: the compose file is valid against the Compose Specification's schema
(Docker does not run here), uses exactly the settings' names, takes its secrets from the environment, and
every long-running service restarts and has a healthcheck (the API's is run against a real ``shm serve``)."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path
from urllib.parse import urlparse

import jsonschema
import pytest
import yaml

from service.settings import Settings
from tests.service.server import Server

pytestmark = pytest.mark.service

ROOT = Path(__file__).resolve().parents[2]
# tests/service/COMPOSE-SPEC-SCHEMA.md says where this copy comes from
SCHEMA = Path(__file__).with_name("compose-spec.json")
INTERFACE_SETTINGS = {"SHM_DATABASE_URL", "SHM_DATA_DIR", "SHM_ADMIN_KEY", "SHM_DASK_SCHEDULER",
                      "SHM_MAX_UPLOAD_BYTES"}
SECRETS = {"SHM_DB_PASSWORD": "pw-Only_URL-safe", "SHM_ADMIN_KEY": "shm_test-admin-key-0123456789abcdefghijklmnop"}
# ${NAME}, ${NAME:?message}, ${NAME:-default} (the compose specification's interpolation)
VARIABLE = re.compile(r"\$\{(?P<name>[A-Z_][A-Z0-9_]*)(?:(?P<op>:\?|:-)(?P<arg>[^}]*))?\}")


def _raw() -> dict:
    return yaml.safe_load((ROOT / "docker-compose.yml").read_text())


def _interpolate(value, env: dict[str, str]):
    """The compose file's values as ``docker compose config`` would give them with ``env`` set."""
    if isinstance(value, dict):
        return {key: _interpolate(item, env) for key, item in value.items()}
    if isinstance(value, list):
        return [_interpolate(item, env) for item in value]
    if not isinstance(value, str):
        return value

    def substitute(match: re.Match) -> str:
        name, op, arg = match["name"], match["op"], match["arg"]
        if name in env:
            return env[name]
        if op == ":-":
            return arg
        raise KeyError(f"{name} is required: {arg}")

    return VARIABLE.sub(substitute, value)


def _compose(env: dict[str, str] = SECRETS) -> dict:
    return _interpolate(_raw(), env)


def test_compose_file_is_valid_against_the_compose_specification_schema():
    schema = json.loads(SCHEMA.read_text())
    jsonschema.Draft201909Validator.check_schema(schema)
    validator = jsonschema.Draft201909Validator(schema)
    errors = [f"{'/'.join(map(str, e.absolute_path))}: {e.message}" for e in validator.iter_errors(_raw())]
    assert not errors, errors
    # the schema does reject what compose would: a misspelt key
    broken = _raw()
    broken["services"]["api"]["restart_policy"] = "always"
    assert list(validator.iter_errors(broken))


def test_services_and_settings_match():
    compose = _compose()
    services = compose["services"]
    assert {"postgres", "api", "worker", "dask-scheduler"} <= set(services)
    known = {f"SHM_{name.upper()}" for name in Settings.model_fields}
    assert INTERFACE_SETTINGS <= known
    for name, service in services.items():
        for variable in service.get("environment", {}) or {}:
            if variable.startswith("SHM_"):
                assert variable in known, f"{name}: {variable} is not a setting"
    api_env = services["api"]["environment"]
    assert INTERFACE_SETTINGS <= set(api_env)
    worker_env = services["worker"]["environment"]
    assert worker_env["SHM_DATA_DIR"] == api_env["SHM_DATA_DIR"]
    # The values parse as the settings, and point at the services they name.
    Settings(**{key[4:].lower(): value for key, value in api_env.items()})
    db = urlparse(api_env["SHM_DATABASE_URL"])
    assert db.scheme == "postgresql+psycopg" and db.hostname == "postgres"
    postgres_env = services["postgres"]["environment"]
    assert (db.username, db.password, db.path.lstrip("/")) == (
        postgres_env["POSTGRES_USER"], postgres_env["POSTGRES_PASSWORD"], postgres_env["POSTGRES_DB"])
    dask = urlparse(api_env["SHM_DASK_SCHEDULER"])
    scheduler_command = services["dask-scheduler"]["command"]
    assert dask.hostname == "dask-scheduler"
    assert str(dask.port) == scheduler_command[scheduler_command.index("--port") + 1]
    assert api_env["SHM_DASK_SCHEDULER"] in services["worker"]["command"]
    # API and workers share the data volume at SHM_DATA_DIR.
    for name in ("api", "worker"):
        mounts = {m.split(":")[1]: m.split(":")[0] for m in services[name]["volumes"]}
        assert mounts.get(api_env["SHM_DATA_DIR"]) == "shm-data", name
    assert services["api"]["command"][:2] == ["shm", "serve"]


def test_secrets_come_from_the_environment():
    assert _compose()["services"]["postgres"]["environment"]["POSTGRES_PASSWORD"] == SECRETS["SHM_DB_PASSWORD"]
    for missing in SECRETS:
        with pytest.raises(KeyError, match=missing):
            _compose({k: v for k, v in SECRETS.items() if k != missing})


def test_every_service_restarts_and_has_a_healthcheck():
    for name, service in _compose()["services"].items():
        assert service.get("restart") in ("always", "unless-stopped"), name
        check = service.get("healthcheck") or {}
        assert check.get("test") and not check.get("disable"), name
    # what the worker and the scheduler probe is where their HTTP servers listen
    services = _compose()["services"]
    for name, port in (("worker", "8789"), ("dask-scheduler", "8787")):
        command = services[name]["command"]
        assert command[command.index("--dashboard-address") + 1] == f":{port}", name
        assert f"127.0.0.1:{port}/health" in services[name]["healthcheck"]["test"][-1], name


@pytest.mark.timeout(120)
def test_the_api_healthcheck_passes_against_a_running_service_and_fails_without_one(tmp_path, database_url):
    test = _compose()["services"]["api"]["healthcheck"]["test"]
    assert test[:2] == ["CMD", "python"]
    env = {"SHM_DATA_DIR": str(tmp_path / "data"), "SHM_DATABASE_URL": database_url, "SHM_RUN_SCHEDULES": "false",
           "SHM_ADMIN_KEY": SECRETS["SHM_ADMIN_KEY"], "SHM_JOB_WORKERS": "1"}
    server = Server(env).start()
    try:
        probe = [sys.executable, *[part.replace("127.0.0.1:8000", f"127.0.0.1:{server.port}") for part in test[2:]]]
        assert subprocess.run(probe, capture_output=True, timeout=30).returncode == 0
    finally:
        server.stop()
    assert subprocess.run(probe, capture_output=True, timeout=30).returncode != 0


def test_dockerfile_installs_dependencies_before_the_sources_and_runs_as_a_user():
    lines = [line.strip() for line in (ROOT / "Dockerfile").read_text().splitlines()
             if line.strip() and not line.lstrip().startswith("#")]
    copies = [i for i, line in enumerate(lines) if line.startswith("COPY ")]
    first_dependency_install = next(i for i, line in enumerate(lines) if "pip install" in line and "-r " in line)
    assert lines[copies[0]] == "COPY pyproject.toml ./", "only pyproject.toml before the dependencies"
    assert all(i > first_dependency_install for i in copies[1:]), "sources are copied after the dependencies"
    users = [line.split()[1] for line in lines if line.startswith("USER ")]
    assert users and users[-1] not in ("root", "0")
    assert lines.index(f"USER {users[-1]}") < next(i for i, line in enumerate(lines) if line.startswith("CMD "))
