from __future__ import annotations

import platform
from importlib import metadata

from fastapi import APIRouter
from sqlalchemy import text

from service import __version__
from service.api.deps import OptionalCallerDep, RuntimeDep

router = APIRouter(tags=["health"])


def _version(distribution: str) -> str | None:
    try:
        return metadata.version(distribution)
    except metadata.PackageNotFoundError:
        return None


@router.get("/health", summary="liveness (no key needed); with a valid key also the versions, database and executor")
def health(runtime: RuntimeDep, caller: OptionalCallerDep) -> dict:
    database = "ok"
    try:
        with runtime.db.read_session() as session:  # a liveness probe never queues behind writers
            session.execute(text("SELECT 1"))
    except Exception as exc:  # report, do not fail the liveness probe's parsing
        database = f"error: {type(exc).__name__}"
    status = "ok" if database == "ok" else "degraded"
    if caller is None:
        # Without a key, nothing that helps an attacker pick an exploit (versions, database kind, executor).
        return {"status": status}
    return {
        "status": status,
        "version": __version__,
        "database": database,
        "database_dialect": runtime.db.engine.dialect.name,
        "executor": runtime.runner.executor_name,
        "versions": {
            "python": platform.python_version(),
            "fastapi": _version("fastapi"),
            "sqlalchemy": _version("sqlalchemy"),
            "pydantic": _version("pydantic"),
            "mcap": _version("mcap"),
        },
    }
