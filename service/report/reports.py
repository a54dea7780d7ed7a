"""Where a crossing's report comes from: the newest done ``assessment`` job for its current inputs.

The web process never assesses. :func:`report_state` reads what is stored
and answers one of

* ``done``: the stored report (the job's result) for the crossing's current recordings and profiles;
* ``computing``: no such report yet; one assessment job for these inputs is queued or running
  (a miss enqueues it, and concurrent misses share it: :func:`enqueue_assessment`);
* ``insufficient_data``: fewer regular unclipped wheels than an assessment needs, so none is queued;
  what exists (recordings, wheels, indicators) is returned instead;
* ``failed``: the assessment job for these inputs failed; its message (no server path) and what exists;
* ``no_recordings``: nothing ingested to assess yet.

A new recording or profiles document changes the inputs, so the next read
queues a new job; a failed job is not retried by reads (a schedule's
``assess`` task, or new data, runs another).
"""

from __future__ import annotations

import time
from datetime import datetime, timezone
from typing import Any

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from service.core.assessments import enqueue_assessment, same_inputs
from service.core.crossings import get_crossing
from service.core.indicators import crossing_indicators
from service.core.jobs import latest_done_jobs
from service.core.recordings import recordings_in_period
from service.core.references import find_reference
from service.core.schedules import assessment_payload
from service.db.models import Job, Recording, Wheel
from service.exceptions import InvalidRequest
from service.security import public_message

def iso(moment: datetime | None) -> str | None:
    if moment is None:
        return None
    if moment.tzinfo is None:
        moment = moment.replace(tzinfo=timezone.utc)
    return moment.isoformat().replace("+00:00", "Z")


def stored_report(session: Session, crossing_id: str, payload: dict) -> dict | None:
    for job in latest_done_jobs(session=session, crossing_id=crossing_id, kind="assessment", limit=5):
        if job.result and same_inputs(job.payload, payload):
            return dict(job.result, job_id=job.id, assessed_at=iso(job.finished_at))
    return None


def _latest_failed(session: Session, crossing_id: str, payload: dict) -> Job | None:
    jobs = session.scalars(select(Job).where(Job.crossing_id == crossing_id, Job.kind == "assessment",
                                             Job.status == "failed")
                           .order_by(Job.finished_at.desc()).limit(5)).all()
    return next((job for job in jobs if same_inputs(job.payload, payload)), None)


def what_exists(session: Session, crossing_id: str) -> dict[str, Any]:
    """The crossing's recordings and wheels as stored (counts).

    ``regular_wheels`` is the largest count of regular unclipped wheels with an impact in one direction
    among the recordings an assessment would use: the assessment takes one direction, so fewer than
    ``needed_wheels`` there means it cannot run.
    """
    from service.comparator.measured import MIN_WHEELS  # the comparator (numpy) loads with the first report

    reference = find_reference(session=session, crossing_id=crossing_id)
    assessed = recordings_in_period(session=session, crossing_id=crossing_id,
                                    start_ns=None if reference is None else reference.end_ns, end_ns=None)
    ids = [r.id for r in assessed]
    by_status = dict(session.execute(select(Recording.status, func.count()).where(
        Recording.crossing_id == crossing_id).group_by(Recording.status)).all())
    per_direction: dict[str, int] = {}
    n_wheels_all = 0
    if ids:
        n_wheels_all = session.scalar(select(func.count()).select_from(Wheel).where(Wheel.recording_id.in_(ids)))
        per_direction = dict(session.execute(
            select(Wheel.direction, func.count()).where(
                Wheel.recording_id.in_(ids), Wheel.contact == "regular", Wheel.clipped.is_(False),
                Wheel.impact_g.is_not(None)).group_by(Wheel.direction)).all())
    return {
        "recordings": {"assessed": len(ids), "by_status": by_status},
        "wheels": {"n_wheels_all": n_wheels_all, "regular_by_direction": per_direction},
        "regular_wheels": max(per_direction.values(), default=0),
        "needed_wheels": MIN_WHEELS,
        "after_reference_period": reference is not None,
    }


def report_state(runtime, crossing_id: str) -> dict[str, Any]:
    """``{"status", ...}`` as in the module docstring; NotFound without the crossing. Enqueues on a miss."""
    with runtime.db.read_session() as session:
        crossing = get_crossing(session=session, crossing_id=crossing_id)
        payload = assessment_payload(session=session, storage=runtime.storage, crossing=crossing)
        stored = stored_report(session, crossing_id, payload)
        if stored is not None:
            return {"status": "done", "report": stored}
        exists = what_exists(session, crossing_id)
        status = None
        failed = None
        if not payload["recordings"]:
            status = "no_recordings"
        elif exists["regular_wheels"] < exists["needed_wheels"]:
            status = "insufficient_data"
        elif (failed := _latest_failed(session, crossing_id, payload)) is not None:
            status = "failed"
        if status is not None:  # nothing will be computed: show what exists, indicators included
            exists["indicators"] = crossing_indicators(session=session, crossing_id=crossing_id, start=None, end=None)
        state: dict[str, Any] = {"crossing_id": crossing_id, **exists}
        for job in latest_done_jobs(session=session, crossing_id=crossing_id, kind="assessment", limit=1):
            if job.result:
                state["previous"] = {"stage": job.result.get("stage"), "trend": job.result.get("trend"),
                                     "job_id": job.id, "assessed_at": iso(job.finished_at)}
        if failed is not None:
            state.update(job_id=failed.id, error=public_message(failed.error or "the assessment failed",
                                                                runtime.settings.data_dir))
    if status is not None:
        return dict(state, status=status)
    with runtime.db.session() as session:
        job, created = enqueue_assessment(session=session, crossing_id=crossing_id, payload=payload)
        job_id = job.id
    if created:
        runtime.runner.submit(job_id)
    return dict(state, status="computing", job_id=job_id)


def assessed_report(runtime, crossing_id: str, *, timeout_s: float = 3600.0, poll_s: float = 0.5) -> dict[str, Any]:
    """The crossing's report, waiting for its assessment job when one has to run (``shm demo``: not a request).

    InvalidRequest when the crossing cannot be assessed (too few wheels, no recording, a failed job),
    with the reason; NotFound without the crossing.
    """
    deadline = time.monotonic() + timeout_s
    while True:
        state = report_state(runtime, crossing_id)
        if state["status"] == "done":
            return state["report"]
        if state["status"] == "no_recordings":
            raise InvalidRequest(f"crossing {crossing_id!r} has no ingested recording to assess yet")
        if state["status"] == "insufficient_data":
            raise InvalidRequest(f"crossing {crossing_id!r}: the assessment needs {state['needed_wheels']} regular "
                                 f"wheels in one direction, {state['regular_wheels']} so far")
        if state["status"] == "failed":
            raise InvalidRequest(f"crossing {crossing_id!r}: the assessment failed: {state['error']}")
        if time.monotonic() > deadline:
            raise TimeoutError(f"crossing {crossing_id!r}: assessment job {state['job_id']} still running "
                               f"after {timeout_s:.0f} s")
        time.sleep(poll_s)
