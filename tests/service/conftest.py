"""Fixtures of the service tests.

The database is ``SHM_TEST_DATABASE_URL`` when set (PostgreSQL in CI; emptied
before each test that asks for it) and otherwise a fresh SQLite file per
test. Jobs run on the Dask cluster at ``SHM_TEST_DASK_SCHEDULER`` when set,
on the local process pool otherwise.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from sqlalchemy import create_engine, text

from service.settings import Settings
from tests.service.factories import make_settings

PG_URL = os.environ.get("SHM_TEST_DATABASE_URL")


def reset_database(url: str) -> None:
    """Empty a PostgreSQL test database (every table, the Alembic version)."""
    engine = create_engine(url)
    try:
        with engine.begin() as connection:
            connection.execute(text("DROP SCHEMA public CASCADE"))
            connection.execute(text("CREATE SCHEMA public"))
    finally:
        engine.dispose()


@pytest.fixture
def database_url(tmp_path: Path) -> str:
    if PG_URL:
        reset_database(PG_URL)
        return PG_URL
    return f"sqlite:///{tmp_path / 'shm-test.sqlite3'}"


@pytest.fixture
def settings(tmp_path: Path, database_url: str) -> Settings:
    return make_settings(tmp_path / "data", database_url)
