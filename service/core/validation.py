"""Validation of uploads in processes of their own (spawned; they import ``ingest`` only).

Validation reads and decompresses the whole file (bounded by the reader's caps,
still seconds for a large one). In its own processes it neither holds the API
process's GIL nor can a crafted file that exhausts memory take the API down.
"""

from __future__ import annotations

import multiprocessing
import threading
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from typing import Any


class ValidatorDied(Exception):
    """The validator process ended (killed, out of memory) while reading the file, twice."""


#: Processes that validate uploads.
VALIDATOR_PROCESSES = 2


def _validate_here(path: str) -> tuple[str, Any]:
    """Runs in a validator process. RecordingError does not survive pickling (its arguments
    are not its message), so rule and detail come back as plain values."""
    from ingest.exceptions import RecordingError
    from ingest.pipeline import validate_file

    try:
        return "valid", validate_file(path)
    except RecordingError as exc:
        return "rejected", (exc.rule, exc.detail)


def _ready() -> bool:
    import ingest.pipeline  # noqa: F401  (imported before the first upload, not during it)

    return True


class _Validators:
    """One spawned process pool per API process, shared by its runtimes, replaced when a worker dies."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._pool: ProcessPoolExecutor | None = None

    def pool(self) -> ProcessPoolExecutor:
        with self._lock:
            if self._pool is None:
                self._pool = ProcessPoolExecutor(max_workers=VALIDATOR_PROCESSES,
                                                 mp_context=multiprocessing.get_context("spawn"))
            return self._pool

    def replace(self, broken: ProcessPoolExecutor) -> None:
        with self._lock:
            if self._pool is broken:
                self._pool = None
        broken.shutdown(wait=False, cancel_futures=True)

    def start(self) -> None:
        """Spawn the processes now, so the first upload does not wait for their start."""
        pool = self.pool()
        for _ in range(VALIDATOR_PROCESSES):
            pool.submit(_ready)

    def pids(self) -> list[int]:
        """The validator processes' ids (operators and tests: they are not the API process)."""
        pool = self.pool()
        return [process.pid for process in list(getattr(pool, "_processes", {}).values())]

    def validate(self, path: str) -> tuple[str, Any]:
        # A worker that dies (killed, out of memory) breaks the pool for every file in it: the
        # file is tried once more in a fresh pool, so only a file that kills it twice is refused.
        for _attempt in range(2):
            pool = self.pool()
            try:
                return pool.submit(_validate_here, path).result()
            except BrokenProcessPool:
                self.replace(pool)
        raise ValidatorDied("the validator process ended twice while reading this file")


VALIDATORS = _Validators()
