"""The ``assessment`` job kind (service.jobs.registry): the comparator on files, no database in ``run_assessment``.

The comparator (``service.comparator``) knows nothing of the service; this adapter turns a job payload into
its call and names the inputs by what they are to the service (the crossing's recordings, its reference
period), never by their paths on the server.
"""

from __future__ import annotations

from typing import Any

from service.comparator.crossing import assess_crossing
from service.exceptions import InvalidRequest

DEFAULT_MC_WHEELS = 200


def run_assessment(payload: dict[str, Any]) -> dict[str, Any]:
    """The report document for ``{"crossing": {"id"}, "recordings": [paths], "profiles_path": path|None,
    "profiles_id", "wheels", "seed", "reference": [paths], "reference_period": {"from", "to"}}``; the
    crossing's ``timezone`` (default UTC) sets the days of the per-day indicators.

    With ``reference_period`` the assessment is in history mode against the ``reference`` recordings.
    Deterministic for the same payload (the Monte Carlo seed is in it), so a retried job stores the same result.
    """
    recordings = payload.get("recordings") or []
    period = payload.get("reference_period")
    if not recordings:
        after = " after the reference period" if period else ""
        raise InvalidRequest(f"assessment: the crossing has no ingested recording{after}")
    reference = None
    reference_label = None
    if period:
        reference = payload.get("reference") or []
        reference_label = f"the reference period {period.get('from')} to {period.get('to')}"
        if not reference:
            raise InvalidRequest(f"assessment: {reference_label} holds no ingested recording of the crossing; "
                                 f"set another period (PUT /crossings/{{id}}/reference) or remove it")
    crossing = payload.get("crossing") or {}
    crossing_id = crossing.get("id")
    doc = assess_crossing(recordings, payload.get("profiles_path"), mc_wheels=int(payload.get("wheels", DEFAULT_MC_WHEELS)),
                          seed=int(payload.get("seed", 0)), crossing_id=crossing_id, reference=reference,
                          label="the crossing's recordings", reference_label=reference_label,
                          timezone=crossing.get("timezone") or "UTC")
    if payload.get("profiles_id"):
        doc["versions"]["profiles"] = payload["profiles_id"]
    if period:
        doc["reference"]["period_set"] = dict(period)
    return doc


def latest_residuals(*, session, crossing_id: str) -> list[dict[str, Any]]:
    """The unexplained residuals of the crossing's newest done assessment (``[]`` without one).

    For the diagnosis job's payload (``residuals``, service.jobs.diagnosis.run_diagnosis): the comparator's
    residuals then feed the diagnosis as mismatch indicators and a tie-only prior on the candidates.
    """
    from service.core.jobs import latest_done_jobs

    for job in latest_done_jobs(session=session, crossing_id=crossing_id, kind="assessment", limit=1):
        return list((job.result or {}).get("residuals") or [])
    return []
