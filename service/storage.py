"""Content-addressed file storage under the data folder.

Uploads are streamed into a temporary file inside the data folder (same file
system, so the final ``rename`` is atomic), hashed as they arrive, fsynced,
and renamed to ``<kind>/<sha[:2]>/<sha>.<ext>``. Every path the service
opens is built here from a hex digest and checked to lie inside the data
folder, so no identifier from a request can name a file outside it.
"""

from __future__ import annotations

import hashlib
import os
import re
import tempfile
import time
from collections.abc import AsyncIterable
from dataclasses import dataclass
from pathlib import Path

import anyio

from service.exceptions import InvalidRequest

CHUNK_BYTES = 1024 * 1024
#: Seconds a partial upload or an unreferenced stored file stays untouched before it is removed:
#: far longer than any step between a file's last write or rename and its row's commit.
STALE_AFTER_S = 900.0
_SHA256 = re.compile(r"^[0-9a-f]{64}$")


class UploadTooLarge(Exception):
    """The body went past the size limit; the partial file has been removed."""

    def __init__(self, limit_bytes: int):
        self.limit_bytes = limit_bytes
        super().__init__(f"upload larger than the limit of {limit_bytes} bytes (SHM_MAX_UPLOAD_BYTES)")


@dataclass(frozen=True)
class StagedFile:
    """A fully received upload in the temporary folder, not yet in the store."""

    path: Path
    sha256: str
    size_bytes: int


class Storage:
    """The data folder: ``recordings/``, ``profiles/`` and ``tmp/``."""

    def __init__(self, root: Path):
        self.root = Path(root).resolve()
        self.tmp_dir = self.root / "tmp"
        for sub in ("recordings", "profiles", "tmp"):
            (self.root / sub).mkdir(parents=True, exist_ok=True)

    # -- paths -------------------------------------------------------------
    def resolve(self, relative: str | os.PathLike[str]) -> Path:
        """Absolute path of a stored relative path; refuses anything outside the data folder."""
        candidate = (self.root / relative).resolve()
        if not candidate.is_relative_to(self.root):
            raise InvalidRequest(f"path {str(relative)!r} leaves the storage folder")
        return candidate

    def relative_for(self, kind: str, sha256: str, suffix: str) -> str:
        if kind not in ("recordings", "profiles"):
            raise InvalidRequest(f"unknown storage kind {kind!r}")
        if not _SHA256.match(sha256):
            raise InvalidRequest("content address must be a lower-case sha256 hex digest")
        return f"{kind}/{sha256[:2]}/{sha256}{suffix}"

    # -- writing -----------------------------------------------------------
    async def stage_stream(self, chunks: AsyncIterable[bytes], *, limit_bytes: int) -> StagedFile:
        """Write an async byte stream to a temporary file, hashing it; never holds it whole in memory."""
        digest = hashlib.sha256()
        size = 0
        fd, name = tempfile.mkstemp(prefix="upload-", suffix=".part", dir=self.tmp_dir)
        path = Path(name)
        try:
            with os.fdopen(fd, "wb") as handle:
                async for chunk in chunks:
                    if not chunk:
                        continue
                    size += len(chunk)
                    if size > limit_bytes:
                        raise UploadTooLarge(limit_bytes)
                    digest.update(chunk)
                    handle.write(chunk)
                handle.flush()
                await anyio.to_thread.run_sync(os.fsync, handle.fileno())
        except BaseException:
            path.unlink(missing_ok=True)
            raise
        return StagedFile(path=path, sha256=digest.hexdigest(), size_bytes=size)

    def stage_file(self, source: str | os.PathLike[str]) -> StagedFile:
        """Copy a local file into the temporary folder chunk by chunk, hashing it (``shm demo``)."""
        digest = hashlib.sha256()
        size = 0
        fd, name = tempfile.mkstemp(prefix="upload-", suffix=".part", dir=self.tmp_dir)
        try:
            with os.fdopen(fd, "wb") as handle, open(source, "rb") as reader:
                while chunk := reader.read(CHUNK_BYTES):
                    digest.update(chunk)
                    size += len(chunk)
                    handle.write(chunk)
                handle.flush()
                os.fsync(handle.fileno())
        except BaseException:
            Path(name).unlink(missing_ok=True)
            raise
        return StagedFile(path=Path(name), sha256=digest.hexdigest(), size_bytes=size)

    def stage_bytes(self, data: bytes) -> StagedFile:
        """Stage a small in-memory document (profiles JSON)."""
        fd, name = tempfile.mkstemp(prefix="upload-", suffix=".part", dir=self.tmp_dir)
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        return StagedFile(path=Path(name), sha256=hashlib.sha256(data).hexdigest(), size_bytes=len(data))

    def commit(self, staged: StagedFile, *, kind: str, suffix: str) -> str:
        """Move a staged file to its content address (atomic rename, directory fsynced); returns the relative path.

        When the address already exists its bytes are the same (same sha256),
        so the staged copy is simply dropped.
        """
        relative = self.relative_for(kind, staged.sha256, suffix)
        final = self.resolve(relative)
        final.parent.mkdir(parents=True, exist_ok=True)
        try:
            # A fresh mtime tells the orphan cleanup that a row for this file is about to be
            # written (the cleanup only removes files untouched for its whole grace period).
            os.utime(final)
        except FileNotFoundError:
            pass
        else:
            staged.path.unlink(missing_ok=True)
            return relative
        os.replace(staged.path, final)
        os.utime(final)
        dir_fd = os.open(final.parent, os.O_RDONLY)
        try:
            os.fsync(dir_fd)
        finally:
            os.close(dir_fd)
        return relative

    @staticmethod
    def discard(staged: StagedFile) -> None:
        staged.path.unlink(missing_ok=True)

    def clean_tmp(self, *, older_than_s: float = STALE_AFTER_S) -> int:
        """Remove partial uploads left by a crash (untouched for ``older_than_s``); returns how many.

        A body still streaming in is written to, so its file stays fresh.
        """
        removed = 0
        for leftover in self.tmp_dir.glob("upload-*.part"):
            if self._remove_if_untouched(leftover, older_than_s):
                removed += 1
        return removed

    def stale_stored(self, *, older_than_s: float = STALE_AFTER_S) -> list[str]:
        """Relative paths of stored files untouched for ``older_than_s`` (orphan candidates)."""
        now = time.time()
        found = []
        for kind in ("recordings", "profiles"):
            for path in (self.root / kind).glob("??/*"):
                try:
                    if now - path.stat().st_mtime >= older_than_s:
                        found.append(path.relative_to(self.root).as_posix())
                except FileNotFoundError:
                    continue
        return found

    def remove_orphan(self, relative: str, *, older_than_s: float = STALE_AFTER_S) -> bool:
        """Remove a stored file no row refers to, unless it was touched meanwhile (a commit of the same
        bytes refreshes it just before its row is inserted); True when removed."""
        return self._remove_if_untouched(self.resolve(relative), older_than_s)

    @staticmethod
    def _remove_if_untouched(path: Path, older_than_s: float) -> bool:
        try:
            if time.time() - path.stat().st_mtime < older_than_s:
                return False
            path.unlink()
        except FileNotFoundError:
            return False
        return True
