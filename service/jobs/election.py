"""One job runner per database among several API processes.

The runner recovers interrupted jobs, submits queued ones and runs the
schedules; the other processes only create job rows. The runner holds a lock
that its death releases by itself, so another process takes over:

* PostgreSQL: a session-level advisory lock (``pg_try_advisory_lock``) on a
  connection kept open for it; the server drops it with the connection.
* SQLite: an exclusive ``flock`` on ``<database file>.runner-lock`` beside the
  database (SQLite is shared by processes of one machine only, and the kernel
  releases the lock when the process dies, even by SIGKILL; a lock row would
  need a lease whose expiry another process must guess).
"""

from __future__ import annotations

import fcntl
import hashlib
import logging
import os
from pathlib import Path

from sqlalchemy import Connection, Engine, text
from sqlalchemy.engine import make_url

log = logging.getLogger("service.jobs")

#: The advisory lock's key (a bigint any other user of advisory locks on the database will not pick).
ADVISORY_KEY = int.from_bytes(hashlib.sha256(b"crossing-shm job runner").digest()[:8], "big", signed=True)


class RunnerLock:
    """``try_acquire()`` once, or again and again until it succeeds; ``held`` says whether it is held."""

    def __init__(self, engine: Engine):
        self._engine = engine
        self._connection: Connection | None = None
        self._fd: int | None = None
        url = make_url(str(engine.url))
        self._sqlite_lock_path = (Path(f"{url.database}.runner-lock")
                                  if engine.dialect.name == "sqlite" and url.database else None)

    @property
    def held(self) -> bool:
        if self._fd is not None:
            return True
        if self._connection is None:
            return False
        try:  # the lock lives as long as its connection: check that it is still there
            self._connection.execute(text("SELECT 1"))
            self._connection.commit()  # never left idle in a transaction (a snapshot held, a timeout)
            return True
        except Exception:
            log.warning("the job runner's lock connection was lost")
            self._drop_connection()
            return False

    def try_acquire(self) -> bool:
        if self.held:
            return True
        if self._engine.dialect.name == "postgresql":
            return self._try_advisory()
        if self._sqlite_lock_path is not None:
            return self._try_flock()
        return True  # an in-memory SQLite database has one process by definition

    def _try_advisory(self) -> bool:
        try:
            connection = self._engine.connect()
            got = connection.execute(text("SELECT pg_try_advisory_lock(:key)"), {"key": ADVISORY_KEY}).scalar()
            connection.commit()  # end the implicit transaction; the session-level lock stays
        except Exception:
            log.warning("could not ask for the job runner's lock", exc_info=True)
            return False
        if got:
            self._connection = connection
            return True
        connection.close()
        return False

    def _try_flock(self) -> bool:
        fd = os.open(self._sqlite_lock_path, os.O_RDWR | os.O_CREAT, 0o600)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            return False
        self._fd = fd
        return True

    def _drop_connection(self) -> None:
        connection, self._connection = self._connection, None
        if connection is not None:
            try:
                connection.invalidate()
            except Exception:
                pass

    def release(self) -> None:
        if self._connection is not None:
            try:
                self._connection.execute(text("SELECT pg_advisory_unlock(:key)"), {"key": ADVISORY_KEY})
                self._connection.commit()
                self._connection.close()
            except Exception:  # the connection is gone: so is the lock
                self._drop_connection()
            self._connection = None
        if self._fd is not None:
            os.close(self._fd)  # closing the descriptor releases the flock
            self._fd = None
