"""The ``assessment`` job kind (service.jobs.registry): a plain function on files, no database."""

from __future__ import annotations

from typing import Any

DEFAULT_MC_WHEELS = 200


def run_assessment(payload: dict[str, Any]) -> dict[str, Any]:
    """The report document for ``{"recordings": [paths], "profiles_path": path|None, "profiles_id", "wheels", "seed"}``.

    Deterministic for the same payload (the Monte Carlo seed is in it), so a
    retried job stores the same result.
    """
    from service.comparator.crossing import assess_crossing
    from service.exceptions import InvalidRequest

    recordings = payload.get("recordings") or []
    if not recordings:
        raise InvalidRequest("assessment: the crossing has no ingested recording")
    crossing_id = (payload.get("crossing") or {}).get("id")
    doc = assess_crossing(recordings, payload.get("profiles_path"), mc_wheels=int(payload.get("wheels", DEFAULT_MC_WHEELS)),
                          seed=int(payload.get("seed", 0)), crossing_id=crossing_id)
    if payload.get("profiles_id"):
        doc["versions"]["profiles"] = payload["profiles_id"]
    return doc


def latest_residuals(*, session, crossing_id: str) -> list[dict[str, Any]]:
    """The unexplained residuals of the crossing's newest done assessment (``[]`` without one).

    For the diagnosis job's payload (``residuals``, service.diagnosis.jobs.run_diagnosis): the comparator's
    residuals then feed the diagnosis as mismatch indicators and a tie-only prior on the candidates.
    """
    from service.core.jobs import latest_done_jobs

    for job in latest_done_jobs(session=session, crossing_id=crossing_id, kind="assessment", limit=1):
        return list((job.result or {}).get("residuals") or [])
    return []
