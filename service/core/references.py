"""A crossing's reference period (``/crossings/{id}/reference``): the healthy period the comparator's history
mode decides against (docs/comparator.md, "Modes")."""

from __future__ import annotations

from sqlalchemy.orm import Session

from service.core.crossings import get_crossing
from service.core.periods import ns_to_iso, period_ns
from service.db.models import ReferencePeriod, utcnow
from service.exceptions import NotFound
from service.schemas import Period, ReferencePeriodOut


def set_reference(*, session: Session, crossing_id: str, period: Period) -> ReferencePeriod:
    """Set (or replace) the crossing's reference period; ``to`` must lie after ``from`` (InvalidRequest)."""
    get_crossing(session=session, crossing_id=crossing_id)
    start_ns, end_ns = period_ns(period.from_, period.to)
    reference = session.get(ReferencePeriod, crossing_id)
    if reference is None:
        reference = ReferencePeriod(crossing_id=crossing_id, start_ns=start_ns, end_ns=end_ns)
        session.add(reference)
    else:
        reference.start_ns, reference.end_ns, reference.set_at = start_ns, end_ns, utcnow()
    session.flush()
    return reference


def find_reference(*, session: Session, crossing_id: str) -> ReferencePeriod | None:
    return session.get(ReferencePeriod, crossing_id)


def get_reference(*, session: Session, crossing_id: str) -> ReferencePeriod:
    get_crossing(session=session, crossing_id=crossing_id)
    reference = find_reference(session=session, crossing_id=crossing_id)
    if reference is None:
        raise NotFound(f"crossing {crossing_id!r} has no reference period")
    return reference


def delete_reference(*, session: Session, crossing_id: str) -> None:
    session.delete(get_reference(session=session, crossing_id=crossing_id))


def reference_out(reference: ReferencePeriod) -> ReferencePeriodOut:
    return ReferencePeriodOut.model_validate({
        "crossing_id": reference.crossing_id, "from": ns_to_iso(reference.start_ns), "to": ns_to_iso(reference.end_ns),
        "set_at": reference.set_at.isoformat()})
