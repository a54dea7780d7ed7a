"""Engine and sessions. SQLite gets WAL, foreign keys and ``BEGIN IMMEDIATE`` transactions.

SQLite allows one writer; a deferred transaction that reads and then writes can
fail at once with ``database is locked`` when another writer got in between
(the busy timeout does not help there). Starting every transaction with
``BEGIN IMMEDIATE`` makes writers queue on the busy timeout instead, so
the service keeps its transactions short (no session is held while an
upload streams or a job runs).
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

from sqlalchemy import Engine, create_engine, event
from sqlalchemy.orm import Session, sessionmaker

SQLITE_BUSY_TIMEOUT_MS = 60_000
SQLITE_SYNCHRONOUS = ("FULL", "NORMAL")


def make_engine(url: str, *, read_only: bool = False, synchronous: str = "FULL") -> Engine:
    """Create the engine for ``url`` (``sqlite:///...`` or ``postgresql+psycopg://...``).

    ``read_only`` (SQLite): transactions start deferred, so readers never queue behind
    writers (WAL readers see the last committed state); use it only for sessions that do not write.
    ``synchronous`` (SQLite, write engine): ``FULL`` fsyncs the WAL at every commit, so an
    answered request survives a power loss; ``NORMAL`` only at checkpoints (it survives a
    crash of the process, not of the machine).
    """
    if synchronous not in SQLITE_SYNCHRONOUS:
        raise ValueError(f"synchronous must be one of {SQLITE_SYNCHRONOUS}, not {synchronous!r}")
    if url.startswith("sqlite"):
        engine = create_engine(
            url,
            connect_args={"check_same_thread": False, "timeout": SQLITE_BUSY_TIMEOUT_MS / 1000},
            pool_size=8,
            max_overflow=16,
        )
        _configure_sqlite(engine, begin="BEGIN" if read_only else "BEGIN IMMEDIATE", synchronous=synchronous)
        return engine
    return create_engine(url, pool_pre_ping=True, pool_size=8, max_overflow=16)


def _configure_sqlite(engine: Engine, *, begin: str, synchronous: str) -> None:
    @event.listens_for(engine, "connect")
    def _on_connect(dbapi_connection, _record):  # pragma: no cover - exercised through every query
        # Let SQLAlchemy's begin event issue BEGIN itself (pysqlite's own handling is off).
        dbapi_connection.isolation_level = None
        cursor = dbapi_connection.cursor()
        cursor.execute("PRAGMA journal_mode=WAL")
        cursor.execute(f"PRAGMA synchronous={synchronous}")
        cursor.execute("PRAGMA foreign_keys=ON")
        cursor.execute(f"PRAGMA busy_timeout={SQLITE_BUSY_TIMEOUT_MS}")
        cursor.close()

    @event.listens_for(engine, "begin")
    def _on_begin(connection):  # pragma: no cover
        connection.exec_driver_sql(begin)


class Database:
    """The engine plus a session factory; ``with db.session() as s:`` commits on success."""

    def __init__(self, url: str, *, sqlite_synchronous: str = "FULL"):
        self.url = url
        self.engine = make_engine(url, synchronous=sqlite_synchronous)
        self._factory = sessionmaker(self.engine, expire_on_commit=False)
        self._read_engine = make_engine(url, read_only=True) if url.startswith("sqlite") else self.engine
        self._read_factory = sessionmaker(self._read_engine, expire_on_commit=False)

    @contextmanager
    def read_session(self) -> Iterator[Session]:
        """A session that only reads (never waits for SQLite's write lock); rolled back at the end."""
        session = self._read_factory()
        try:
            yield session
        finally:
            session.rollback()
            session.close()

    @contextmanager
    def session(self) -> Iterator[Session]:
        session = self._factory()
        try:
            yield session
            session.commit()
        except BaseException:
            session.rollback()
            raise
        finally:
            session.close()

    def dispose(self) -> None:
        self.engine.dispose()
        self._read_engine.dispose()
