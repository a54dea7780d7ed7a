"""Report routes: ``GET /api/v1/crossings/{id}/report`` and the pages ``/crossings``, ``/crossings/{id}``.

Mount with ``create_app(routers=ROUTERS)``. The report is the newest done
``assessment`` job of the crossing when it covers the crossing's current
recordings and profiles; otherwise it is computed now (the same function
the job runs), stored as a done job, and returned. It carries the newest
done ``diagnosis`` job of the crossing under ``diagnosis`` (its report with
``status: "done"``, ``job_id``, ``diagnosed_at``), or ``status: "not_run"``
with how to run one; the page never runs a diagnosis itself.

The pages take the API key as the API does (``Authorization: Bearer``) or,
for a browser, from the ``shm_key`` cookie, which ``?key=...`` on any page
sets (HttpOnly, SameSite=Strict) before redirecting to the page without it.
"""

from __future__ import annotations

from datetime import datetime, timezone
from typing import Annotated, Any

from fastapi import APIRouter, Cookie, HTTPException, Request, status
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import HTMLResponse, RedirectResponse

from service.api.deps import CrossingId, RuntimeDep, ViewerDep
from service.exceptions import NotFound

api_router = APIRouter(tags=["report"])
pages_router = APIRouter(include_in_schema=False)
KEY_COOKIE = "shm_key"


def _latest_report(session, crossing_id: str, payload: dict) -> dict | None:
    from service.core.jobs import latest_done_jobs

    for job in latest_done_jobs(session=session, crossing_id=crossing_id, kind="assessment", limit=5):
        same = (sorted(job.payload.get("recordings") or []) == sorted(payload["recordings"])
                and job.payload.get("profiles_id") == payload.get("profiles_id")
                and sorted(job.payload.get("reference") or []) == sorted(payload.get("reference") or [])
                and job.payload.get("reference_period") == payload.get("reference_period"))
        if same and job.result:
            return dict(job.result, job_id=job.id, assessed_at=_iso(job.finished_at))
    return None


def _iso(moment: datetime | None) -> str | None:
    if moment is None:
        return None
    if moment.tzinfo is None:
        moment = moment.replace(tzinfo=timezone.utc)
    return moment.isoformat().replace("+00:00", "Z")


def how_to_diagnose(crossing_id: str) -> list[str]:
    return [f"POST /api/v1/crossings/{crossing_id}/diagnoses (an engineer key; body: baseline and recordings periods)",
            "shm diagnose --baseline DIR --recordings DIR [--profiles FILE] [--assessment FILE] --json"]


def latest_diagnosis(session, crossing_id: str) -> dict[str, Any]:
    """The newest done diagnosis job's report, or ``{"status": "not_run", "how_to_run": [...]}``."""
    from service.core.jobs import latest_done_jobs

    for job in latest_done_jobs(session=session, crossing_id=crossing_id, kind="diagnosis", limit=1):
        if job.result:
            return dict(job.result, status="done", job_id=job.id, diagnosed_at=_iso(job.finished_at))
    return {"status": "not_run", "how_to_run": how_to_diagnose(crossing_id)}


def _with_diagnosis(runtime, crossing_id: str, doc: dict) -> dict:
    with runtime.db.session() as session:
        return dict(doc, diagnosis=latest_diagnosis(session, crossing_id))


def crossing_report(runtime, crossing_id: str) -> dict[str, Any]:
    """The report with the crossing's latest diagnosis (``diagnosis``); see :func:`assessment_report`."""
    return _with_diagnosis(runtime, crossing_id, assessment_report(runtime, crossing_id))


def assessment_report(runtime, crossing_id: str) -> dict[str, Any]:
    """The report document of a crossing (stored or computed now). NotFound without crossing or recordings."""
    from service.jobs.assessment import run_assessment
    from service.core.crossings import get_crossing
    from service.core.jobs import create_job
    from service.core.schedules import assessment_payload

    with runtime.db.session() as session:
        crossing = get_crossing(session=session, crossing_id=crossing_id)
        payload = assessment_payload(session=session, storage=runtime.storage, crossing=crossing)
        stored = _latest_report(session, crossing_id, payload)
    if stored is not None:
        return stored
    if not payload["recordings"]:
        after = " after its reference period" if payload.get("reference_period") else ""
        raise NotFound(f"crossing {crossing_id!r} has no ingested recording{after} to assess yet")
    started = datetime.now(timezone.utc)
    result = run_assessment(payload)
    with runtime.db.session() as session:
        job = create_job(session=session, kind="assessment", payload=payload, crossing_id=crossing_id)
        job.status, job.result, job.attempts = "done", result, 1
        job.started_at, job.finished_at = started, datetime.now(timezone.utc)
        job_id, finished = job.id, job.finished_at
        session.commit()
    return dict(result, job_id=job_id, assessed_at=_iso(finished))


@api_router.get("/crossings/{crossing_id}/report")
async def get_report(crossing_id: CrossingId, runtime: RuntimeDep, _caller: ViewerDep) -> dict[str, Any]:
    """Condition stage, trend, damage sources with evidence, measured and simulated indicators, latest diagnosis."""
    return await run_in_threadpool(crossing_report, runtime, crossing_id)


def _page_caller(request: Request, runtime: RuntimeDep,
                 shm_key: Annotated[str | None, Cookie()] = None) -> str:
    """The viewer's role from the Bearer header or the cookie; 401 otherwise."""
    from service.core.keys import authenticate
    from service.security import role_allows

    header = request.headers.get("authorization", "")
    key = header[7:].strip() if header.lower().startswith("bearer ") else shm_key
    if key:
        with runtime.db.session() as session:
            row = authenticate(session=session, key=key)
            role = None if row is None else row.role
        if role is not None and role_allows(role, "viewer"):
            return role
    raise HTTPException(status.HTTP_401_UNAUTHORIZED, "an API key is required: open the page with ?key=<your key>",
                        headers={"WWW-Authenticate": "Bearer"})


def _key_redirect(request: Request) -> RedirectResponse | None:
    key = request.query_params.get("key")
    if not key:
        return None
    response = RedirectResponse(request.url.remove_query_params("key").path, status_code=303)
    response.set_cookie(KEY_COOKIE, key, httponly=True, samesite="strict")
    return response


@pages_router.get("/crossings", response_class=HTMLResponse)
async def crossing_list(request: Request, runtime: RuntimeDep):
    if (redirect := _key_redirect(request)) is not None:
        return redirect
    _page_caller(request, runtime, request.cookies.get(KEY_COOKIE))
    from service.core.crossings import list_crossings
    from service.core.jobs import latest_done_jobs
    from service.report.html import crossing_list_page

    rows = []
    with runtime.db.session() as session:
        for c in list_crossings(session=session):
            jobs = latest_done_jobs(session=session, crossing_id=c.id, kind="assessment", limit=1)
            result = (jobs[0].result or {}) if jobs else {}
            rows.append({"id": c.id, "crossing_angle": c.crossing_angle, "rail_profile": c.rail_profile,
                         "stage": result.get("stage"), "trend": result.get("trend"),
                         "assessed_at": _iso(jobs[0].finished_at) if jobs else None})
    return HTMLResponse(crossing_list_page(rows))


@pages_router.get("/crossings/{crossing_id}", response_class=HTMLResponse)
async def crossing_page(crossing_id: CrossingId, request: Request, runtime: RuntimeDep):
    if (redirect := _key_redirect(request)) is not None:
        return redirect
    _page_caller(request, runtime, request.cookies.get(KEY_COOKIE))
    from service.report.html import report_page

    doc = await run_in_threadpool(crossing_report, runtime, crossing_id)
    return HTMLResponse(await run_in_threadpool(report_page, doc))


ROUTERS = ((api_router, "/api/v1"), (pages_router, ""))
