"""``shm demo``: ingest a folder of recordings and profiles through the same path as uploads."""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from sqlalchemy import func, select

from service.core import crossings as crossings_core
from service.core.indicators import crossing_indicators
from service.core.recordings import RecordingRejected, accept_upload, validate_recording
from service.db.models import Job, Passage, Recording
from service.exceptions import InvalidRequest
from service.runtime import Runtime
from service.schemas import CrossingCreate


def register_from_installation(runtime: Runtime, installation: Any) -> None:
    """Register the crossing a recording describes, when it is not registered yet."""
    data = CrossingCreate(
        id=installation.crossing_id, crossing_angle=installation.crossing_angle,
        rail_profile=installation.rail_profile, accelerometer_x_m=installation.accelerometer_x_m,
        inductive_a_x_m=installation.inductive_a_x_m, inductive_b_x_m=installation.inductive_b_x_m,
    )
    with runtime.db.session() as session:
        if session.get(crossings_core.Crossing, data.id) is None:
            crossings_core.register_crossing(session=session, data=data)


def ingest_folder(runtime: Runtime, folder: Path, *, timeout_s: float = 600.0,
                  progress: Callable[[int, int, str], None] | None = None) -> dict[str, Any]:
    """Ingest every ``*.mcap`` (and crossing-profiles/1 ``*.json``) under ``folder``; waits for the jobs.

    ``progress(done, total, stage)`` is called as files are stored and as their jobs finish.
    """
    files = sorted(folder.rglob("*.mcap"))
    rejected: list[dict[str, str]] = []
    job_ids: list[str] = []
    for number, path in enumerate(files, start=1):
        if progress:
            progress(number, len(files), "stored")
        try:
            installation = validate_recording(str(path))
        except RecordingRejected as exc:
            rejected.append({"file": str(path), "error": str(exc)})
            continue
        register_from_installation(runtime, installation)
        staged = runtime.storage.stage_file(path)
        accepted = accept_upload(db=runtime.db, storage=runtime.storage, staged=staged,
                                 crossing_id=installation.crossing_id)
        if accepted.created and accepted.job_id:
            job_ids.append(accepted.job_id)
            runtime.runner.submit(accepted.job_id)
    profiles = 0
    for path in sorted(folder.rglob("*.json")):
        try:
            document = json.loads(path.read_text())
        except (OSError, UnicodeDecodeError, json.JSONDecodeError):
            continue
        if not isinstance(document, dict) or document.get("format") != "crossing-profiles/1":
            continue
        crossing_id = document.get("crossing_id")
        try:
            with runtime.db.read_session() as session:
                registered = bool(crossing_id) and session.get(crossings_core.Crossing, crossing_id) is not None
            if registered:
                crossings_core.add_profiles(db=runtime.db, storage=runtime.storage, crossing_id=crossing_id,
                                            body=path.read_bytes())
                profiles += 1
        except InvalidRequest as exc:
            rejected.append({"file": str(path), "error": str(exc)})
    _wait_for_jobs(runtime, job_ids, timeout_s=timeout_s, progress=progress)
    return {"n_files": len(files), "n_new_jobs": len(job_ids), "n_profiles": profiles, "rejected": rejected}


def _wait_for_jobs(runtime: Runtime, job_ids: list[str], *, timeout_s: float,
                   progress: Callable[[int, int, str], None] | None) -> None:
    deadline = time.monotonic() + timeout_s
    while True:
        with runtime.db.session() as session:
            finished = session.scalar(select(func.count()).select_from(Job).where(
                Job.id.in_(job_ids), Job.status.in_(("done", "failed")))) if job_ids else 0
        if progress and job_ids:
            progress(int(finished), len(job_ids), "ingested")
        if finished >= len(job_ids) or time.monotonic() > deadline:
            return
        time.sleep(0.2)


def crossing_summaries(runtime: Runtime) -> list[dict[str, Any]]:
    """A short condition summary per crossing: counts and the ingest indicators over all its wheels."""
    summaries = []
    with runtime.db.session() as session:
        for crossing in crossings_core.list_crossings(session=session):
            statuses = dict(session.execute(
                select(Recording.status, func.count()).where(Recording.crossing_id == crossing.id)
                .group_by(Recording.status)).all())
            n_passages = session.scalar(select(func.count()).select_from(Passage).join(Recording)
                                        .where(Recording.crossing_id == crossing.id))
            indicators = crossing_indicators(session=session, crossing_id=crossing.id, start=None, end=None)
            summaries.append({
                "crossing_id": crossing.id,
                "recordings": statuses,
                "n_passages": int(n_passages or 0),
                "indicators": indicators["indicators"],
                "days": len(indicators["per_day"]),
            })
    return summaries
