"""Indicators of a crossing over a period and per day in the crossing's time zone, from the stored wheels.

The statistics themselves are ``ingest.indicators.compute_indicators`` (the
same function ``shm ingest`` uses); the service only selects the wheels.
A wheel belongs to the day and period of its impact time, as in ``ingest.indicators``.
"""

from __future__ import annotations

from typing import Any

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from service.core.crossings import get_crossing
from service.core.periods import ns_to_iso, period_ns
from service.db.models import Wheel
from service.exceptions import InvalidRequest

# A wheel's impact lies within a second of its time at the TP (crossing zone -0.5..1.0 m).
_MARGIN_NS = 10_000_000_000


def _as_ingest_wheel(row: Wheel):
    from ingest.model import Wheel as IngestWheel

    return IngestWheel(
        index=row.index, time_ns=row.time_ns, speed_kmh=row.speed_kmh, impact_g=row.impact_g,
        lateral_g=row.lateral_g, x_m=row.x_m, contact=row.contact, clipped=row.clipped,
        direction=row.direction, passage_index=row.passage_index, time_at_tp_ns=row.time_at_tp_ns,
        sensor_a_time_ns=row.sensor_a_time_ns, sensor_b_time_ns=row.sensor_b_time_ns,
    )


def _in_period(query, *, crossing_id: str, start_ns: int | None, end_ns: int | None, direction: str | None):
    """``query`` narrowed to a crossing's wheels by the time at the TP (with the margin) and the direction."""
    query = query.where(Wheel.crossing_id == crossing_id)
    if start_ns is not None:
        query = query.where(Wheel.time_at_tp_ns >= start_ns - _MARGIN_NS)
    if end_ns is not None:
        query = query.where(Wheel.time_at_tp_ns < end_ns + _MARGIN_NS)
    if direction:
        query = query.where(Wheel.direction == direction)
    return query


def crossing_wheels(*, session: Session, crossing_id: str, start_ns: int | None = None, end_ns: int | None = None,
                    direction: str | None = None) -> list:
    """The stored wheels of a crossing as ``ingest.model.Wheel`` objects, in time order.

    The database narrows by the time at the TP (indexed) with a margin; pass the
    same period to ``ingest.indicators`` functions, which apply it to the impact time.
    """
    query = _in_period(select(Wheel), crossing_id=crossing_id, start_ns=start_ns, end_ns=end_ns, direction=direction)
    rows = session.scalars(query.order_by(Wheel.time_at_tp_ns, Wheel.id)).all()
    return [_as_ingest_wheel(row) for row in rows]


#: Most stored wheels one indicators request loads (a few hundred MB as ingest wheels): 78 days of a
#: crossing passed by 200 trains of 32 wheels a day; a longer period is asked for in parts.
MAX_INDICATOR_WHEELS = 500_000


def _check_wheel_count(*, session: Session, crossing_id: str, start_ns: int | None, end_ns: int | None,
                       direction: str | None) -> None:
    query = _in_period(select(func.count()).select_from(Wheel), crossing_id=crossing_id, start_ns=start_ns,
                       end_ns=end_ns, direction=direction)
    n_wheels = session.scalar(query)
    if n_wheels > MAX_INDICATOR_WHEELS:
        raise InvalidRequest(f"the period holds {n_wheels} wheels, more than {MAX_INDICATOR_WHEELS} "
                             "(MAX_INDICATOR_WHEELS): ask for a shorter period with from and to")


def crossing_indicators(*, session: Session, crossing_id: str, start: str | None, end: str | None,
                        direction: str | None = None,
                        speed_kmh: tuple[float, float] | None = None) -> dict[str, Any]:
    """Indicators over the period and per day in the crossing's time zone; ``speed_kmh`` is an inclusive band."""
    from ingest.indicators import compute_indicators, indicators_per_day

    crossing = get_crossing(session=session, crossing_id=crossing_id)
    timezone = crossing.timezone or "UTC"
    start_ns, end_ns = period_ns(start, end)
    _check_wheel_count(session=session, crossing_id=crossing_id, start_ns=start_ns, end_ns=end_ns,
                       direction=direction)
    wheels = crossing_wheels(session=session, crossing_id=crossing_id, start_ns=start_ns, end_ns=end_ns,
                             direction=direction)
    filters = {"direction": direction, "start_ns": start_ns, "end_ns": end_ns, "speed_kmh": speed_kmh}
    return {
        "crossing_id": crossing_id,
        "from": ns_to_iso(start_ns),
        "to": ns_to_iso(end_ns),
        "direction": direction,
        "speed_kmh": list(speed_kmh) if speed_kmh else None,
        "indicators": compute_indicators(wheels, **filters),
        "timezone": timezone,
        "per_day": indicators_per_day(wheels, timezone=timezone, **filters),
    }
