"""The one way an assessment job is queued: a report miss and a schedule's ``assess`` run both come here.

An assessment is identified by its inputs (the crossing's recordings, profiles and reference period, as
in :func:`service.core.schedules.assessment_payload`). :func:`enqueue_assessment` returns the queued or
running job for the same inputs when there is one, so two identical assessment jobs are never queued at
once, whoever asks. It lives in ``service.core`` (not in the report part) because the scheduler queues
assessments whether or not the report pages are mounted.
"""

from __future__ import annotations

import hashlib

from sqlalchemy import select, text
from sqlalchemy.orm import Session

from service.core.jobs import create_job
from service.db.models import Job

ACTIVE = ("queued", "running")


def same_inputs(stored: dict, payload: dict) -> bool:
    """Whether a job's payload assessed the same recordings, profiles and reference as ``payload``."""
    return (sorted(stored.get("recordings") or []) == sorted(payload["recordings"])
            and stored.get("profiles_id") == payload.get("profiles_id")
            and sorted(stored.get("reference") or []) == sorted(payload.get("reference") or [])
            and stored.get("reference_period") == payload.get("reference_period"))


def active_assessment(session: Session, crossing_id: str, payload: dict) -> Job | None:
    """The oldest queued or running assessment job of the crossing for the same inputs as ``payload``."""
    jobs = session.scalars(select(Job).where(Job.crossing_id == crossing_id, Job.kind == "assessment",
                                             Job.status.in_(ACTIVE)).order_by(Job.created_at)).all()
    return next((job for job in jobs if same_inputs(job.payload, payload)), None)


def _lock_crossing(session: Session, crossing_id: str) -> None:
    """Serialise enqueueing for one crossing until the transaction ends.

    SQLite transactions here start ``BEGIN IMMEDIATE`` (one writer at a time), which already does it;
    PostgreSQL's read-committed check-then-insert would not, so it takes a transaction advisory lock.
    """
    if session.get_bind().dialect.name == "postgresql":
        key = int.from_bytes(hashlib.sha256(f"assessment:{crossing_id}".encode()).digest()[:8], "big", signed=True)
        session.execute(text("SELECT pg_advisory_xact_lock(:key)"), {"key": key})


def enqueue_assessment(*, session: Session, crossing_id: str, payload: dict,
                       schedule_id: str | None = None) -> tuple[Job, bool]:
    """The queued or running assessment job for these inputs, or a new one: (job, created).

    In a write transaction; concurrent callers for the same crossing get the same job. ``schedule_id``
    marks a new job as a schedule's run; a job reused keeps the origin it had.
    """
    _lock_crossing(session, crossing_id)
    job = active_assessment(session, crossing_id, payload)
    if job is not None:
        return job, False
    return create_job(session=session, kind="assessment", payload=payload, crossing_id=crossing_id,
                      schedule_id=schedule_id), True
