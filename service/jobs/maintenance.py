"""Periodic clean-up of the data folder: stale partial uploads and orphan stored files.

An orphan is a stored file no recording or profile row refers to: its rename
was done but the transaction that would have inserted its row was lost (a
crash, a failed commit). Both kinds are removed only once untouched for
``service.storage.STALE_AFTER_S``; a commit of the same bytes refreshes the
file's mtime just before inserting its row, so the clean-up never takes a file
a row is about to name.
"""

from __future__ import annotations

import logging
import threading

from sqlalchemy import select

from service.db.models import Profile, Recording
from service.db.session import Database
from service.storage import STALE_AFTER_S, Storage

log = logging.getLogger("service.maintenance")

# Paths per IN (...) query: well under SQLite's and PostgreSQL's parameter limits.
_QUERY_BATCH = 500


def clean_storage(*, db: Database, storage: Storage, older_than_s: float = STALE_AFTER_S) -> dict[str, int]:
    """One pass: remove stale ``.part`` files and orphan stored files; returns how many of each."""
    partial = storage.clean_tmp(older_than_s=older_than_s)
    candidates = storage.stale_stored(older_than_s=older_than_s)
    referenced: set[str] = set()
    with db.read_session() as session:
        for start in range(0, len(candidates), _QUERY_BATCH):
            batch = candidates[start:start + _QUERY_BATCH]
            referenced.update(session.scalars(select(Recording.path).where(Recording.path.in_(batch))))
            referenced.update(session.scalars(select(Profile.path).where(Profile.path.in_(batch))))
    orphans = sum(storage.remove_orphan(relative, older_than_s=older_than_s)
                  for relative in candidates if relative not in referenced)
    if partial or orphans:
        log.info("storage cleaned", extra={"partial_uploads": partial, "orphan_files": orphans})
    return {"partial_uploads": partial, "orphan_files": orphans}


class Maintenance:
    """Runs :func:`clean_storage` every ``every_s`` seconds in a daemon thread, the first time at once."""

    def __init__(self, *, db: Database, storage: Storage, every_s: float, older_than_s: float = STALE_AFTER_S):
        self._db = db
        self._storage = storage
        self._every_s = every_s
        self._older_than_s = older_than_s
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, name="shm-maintenance", daemon=True)

    def start(self) -> "Maintenance":
        self._thread.start()
        return self

    def _loop(self) -> None:
        while True:
            try:
                clean_storage(db=self._db, storage=self._storage, older_than_s=self._older_than_s)
            except Exception:  # a failed pass (database away) is retried at the next one
                log.exception("storage clean-up failed")
            if self._stop.wait(self._every_s):
                return

    def shutdown(self) -> None:
        self._stop.set()
        self._thread.join(timeout=10)
