"""Recording uploads: validation, content-addressed storage, the ingest job; stored wheels."""

from __future__ import annotations

import uuid
from dataclasses import dataclass
from typing import Any

from pydantic import ValidationError
from sqlalchemy import select
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session, selectinload

from service.core.crossings import get_crossing, register_crossing
from service.core.jobs import check_queue, create_job
from service.core.pages import DEFAULT_PASSAGES, decode_cursor, page, time_ordered_page
from service.core.validation import VALIDATORS, ValidatorDied
from service.db.models import Crossing, Passage, Recording
from service.db.session import Database
from service.exceptions import InvalidRequest, NotFound
from service.schemas import CrossingCreate
from service.storage import StagedFile, Storage

# Sensor positions in a recording agree with the registration within 1 mm:
# the installation record is written from the same survey as the registration.
POSITION_TOLERANCE_M = 0.001


class RecordingRejected(InvalidRequest):
    """An upload breaks a rule; ``rule`` names it (docs/spec/recording-format.md or the registration)."""

    def __init__(self, rule: str, detail: str = ""):
        self.rule = rule
        self.detail = detail
        super().__init__(f"{rule} ({detail})" if detail else rule)


@dataclass(frozen=True)
class Accepted:
    recording_id: str
    status: str
    job_id: str | None
    created: bool


def _existing(session: Session, sha256: str) -> Recording | None:
    return session.scalar(select(Recording).where(Recording.sha256 == sha256))


def _same_bytes_answer(recording: Recording, crossing_id: str) -> Accepted:
    if recording.crossing_id != crossing_id:
        raise RecordingRejected(
            "crossing_id must be the crossing of the path",
            f"these bytes are recording {recording.id} of crossing {recording.crossing_id!r}",
        )
    return Accepted(recording.id, public_status(recording.status), recording.job_id, created=False)


def public_status(status: str) -> str:
    return status if status in ("queued", "processing", "done", "failed") else "queued"


def check_installation(installation: Any, crossing: Crossing) -> None:
    """The recording's esahm.installation must describe the registered crossing."""
    if installation.crossing_id != crossing.id:
        raise RecordingRejected(
            "crossing_id must be the crossing of the path",
            f"recording has crossing_id {installation.crossing_id!r}, path names {crossing.id!r}",
        )
    for name in ("accelerometer_x_m", "inductive_a_x_m", "inductive_b_x_m"):
        recorded, registered = float(getattr(installation, name)), float(getattr(crossing, name))
        if abs(recorded - registered) > POSITION_TOLERANCE_M:
            raise RecordingRejected(
                f"{name} must agree with the registered crossing (within {POSITION_TOLERANCE_M * 1000:g} mm)",
                f"recording {recorded:g} m, registered {registered:g} m",
            )
    for name in ("crossing_angle", "rail_profile"):
        if str(getattr(installation, name)) != str(getattr(crossing, name)):
            raise RecordingRejected(
                f"{name} must agree with the registered crossing",
                f"recording {getattr(installation, name)!r}, registered {getattr(crossing, name)!r}",
            )




def validate_recording(path: str) -> Any:
    """Every rule of docs/spec/recording-format.md, by the validator ``shm ingest`` uses, in a validator
    process; returns the installation."""
    try:
        outcome, value = VALIDATORS.validate(path)
    except ValidatorDied as exc:
        raise RecordingRejected("file level: the recording must be readable by the validator", str(exc)) from None
    if outcome == "rejected":
        raise RecordingRejected(*value)
    return value


def find_same_bytes(*, db: Database, sha256: str, crossing_id: str) -> Accepted | None:
    with db.read_session() as session:
        recording = _existing(session, sha256)
        return None if recording is None else _same_bytes_answer(recording, crossing_id)


def registration_from_installation(installation: Any, crossing_id: str) -> CrossingCreate:
    """The registration a recording's esahm.installation describes (``?register=true``); ``design`` empty."""
    if installation.crossing_id != crossing_id:
        raise RecordingRejected(
            "crossing_id must be the crossing of the path",
            f"recording has crossing_id {installation.crossing_id!r}, path names {crossing_id!r}",
        )
    try:
        return CrossingCreate(id=crossing_id, crossing_angle=str(installation.crossing_angle),
                              rail_profile=str(installation.rail_profile),
                              accelerometer_x_m=float(installation.accelerometer_x_m),
                              inductive_a_x_m=float(installation.inductive_a_x_m),
                              inductive_b_x_m=float(installation.inductive_b_x_m))
    except ValidationError as exc:
        first = exc.errors()[0]
        raise RecordingRejected(f"the installation's {'.'.join(map(str, first['loc']))} must be one a crossing "
                                f"can be registered with", first["msg"]) from None


def accept_upload(*, db: Database, storage: Storage, staged: StagedFile, crossing_id: str,
                  register: bool = False, max_queued_jobs: int | None = None) -> Accepted:
    """Validate a staged upload completely, store it under its sha256, create its ingest job.

    Runs in a worker thread (validation reads the whole file). Nothing is
    stored when a rule is broken; the staged file is always consumed. With
    ``register`` an unregistered crossing is registered from the recording's
    installation metadata, in the transaction that stores the recording.
    """
    registration = None
    try:
        same = find_same_bytes(db=db, sha256=staged.sha256, crossing_id=crossing_id)
        if same is not None:
            return same
        if staged.size_bytes == 0:
            raise RecordingRejected("an esahm/1 recording is an MCAP file", "the body is empty")
        with db.read_session() as session:  # before the work of validating (repeats above still answer)
            check_queue(session=session, max_queued=max_queued_jobs)
        installation = validate_recording(str(staged.path))
        with db.read_session() as session:
            crossing = session.get(Crossing, crossing_id)
            if crossing is None and not register:
                raise NotFound(f"crossing {crossing_id!r} is not registered (register it with POST "
                               "/api/v1/crossings, or upload with ?register=true to take its installation metadata)")
            if crossing is None:
                registration = registration_from_installation(installation, crossing_id)
            else:
                check_installation(installation, crossing)
        relative = storage.commit(staged, kind="recordings", suffix=".mcap")
    finally:
        storage.discard(staged)
    recording_id = uuid.uuid4().hex
    try:
        with db.session() as session:
            if registration is not None:
                # another upload may have registered it meanwhile: the same fields pass, others are a Conflict
                register_crossing(session=session, data=registration)
            job = create_job(
                session=session, kind="ingest", crossing_id=crossing_id, recording_id=recording_id,
                payload={"path": str(storage.resolve(relative)), "file": relative.rsplit("/", 1)[-1]},
            )
            session.add(Recording(
                id=recording_id, crossing_id=crossing_id, sha256=staged.sha256, path=relative,
                size_bytes=staged.size_bytes, status="queued", job_id=job.id,
            ))
            job_id = job.id
    except IntegrityError:
        # A concurrent upload of the same bytes won the unique sha256; answer as a repeat.
        same = find_same_bytes(db=db, sha256=staged.sha256, crossing_id=crossing_id)
        if same is None:
            raise
        return same
    return Accepted(recording_id, "queued", job_id, created=True)


def get_recording(*, session: Session, recording_id: str) -> Recording:
    recording = session.get(Recording, recording_id)
    if recording is None:
        raise NotFound(f"recording {recording_id!r} not found")
    return recording


def recording_wheels(*, session: Session, recording_id: str, limit: int = DEFAULT_PASSAGES,
                     cursor: str | None = None) -> dict[str, Any]:
    """The recording as ``shm ingest --json`` prints it (``recordings[]`` entry), ``limit`` passages at a
    time (in order), with ``next``: the cursor of the next passages, or None when these are the last."""
    recording = get_recording(session=session, recording_id=recording_id)
    query = (select(Passage).where(Passage.recording_id == recording.id).order_by(Passage.index)
             .options(selectinload(Passage.wheels)).limit(limit + 1))
    if cursor:
        (after,) = decode_cursor(cursor, int)
        query = query.where(Passage.index > after)
    passages, after = page(list(session.scalars(query)), limit, lambda p: (p.index,))
    return {
        "id": recording.id,
        "status": public_status(recording.status),
        "file": recording.path.rsplit("/", 1)[-1],
        "crossing_id": recording.crossing_id,
        "passages": [{**passage.data, "wheels": [wheel.data for wheel in passage.wheels]} for passage in passages],
        "next": after,
    }


def recording_out(recording: Recording) -> dict[str, Any]:
    """``GET /recordings/{rid}``'s fields."""
    return {"id": recording.id, "status": public_status(recording.status), "error": recording.error,
            "crossing_id": recording.crossing_id, "sha256": recording.sha256, "size_bytes": recording.size_bytes,
            "job_id": recording.job_id, "uploaded_at": recording.uploaded_at.isoformat()}


def recordings_page(*, session: Session, crossing_id: str, limit: int, cursor: str | None = None) -> dict[str, Any]:
    """A crossing's recordings, oldest upload first: ``{"items": [recording_out], "next"}``."""
    get_crossing(session=session, crossing_id=crossing_id)
    rows, after = time_ordered_page(session=session, query=select(Recording).where(Recording.crossing_id == crossing_id),
                                    time_column=Recording.uploaded_at, id_column=Recording.id, limit=limit,
                                    cursor=cursor)
    return {"items": [recording_out(r) for r in rows], "next": after}


def recordings_in_period(*, session: Session, crossing_id: str, start_ns: int | None, end_ns: int | None) -> list[Recording]:
    """Done recordings of a crossing with a passage starting in [start_ns, end_ns)."""
    query = (select(Recording).join(Passage, Passage.recording_id == Recording.id)
             .where(Recording.crossing_id == crossing_id, Recording.status == "done"))
    if start_ns is not None:
        query = query.where(Passage.start_time_ns >= start_ns)
    if end_ns is not None:
        query = query.where(Passage.start_time_ns < end_ns)
    return list(session.scalars(query.distinct().order_by(Recording.id)).all())
