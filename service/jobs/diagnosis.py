"""The ``diagnosis`` job of the service (service.jobs.registry): a plain function on a JSON payload, composing
the domain code of ``service.diagnosis``."""

from __future__ import annotations

import json
import multiprocessing
from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager
from pathlib import Path

from service.diagnosis.candidates import MECHANISMS
from service.diagnosis.diagnose import diagnose
from service.diagnosis.loading import load_periods
from service.diagnosis.residuals import check_residuals, residuals_from_assessment_file
from service.exceptions import InvalidRequest


def candidate_mechanisms(profiles_path) -> tuple[str, ...]:
    """With measured profiles the wear is background (diagnosis.md), so it is not a candidate."""
    if not profiles_path:
        return MECHANISMS
    path = Path(profiles_path)
    if not path.is_file():
        raise InvalidRequest(f"{path}: profiles file not found")
    return tuple(m for m in MECHANISMS if m != "rail_geometry_wear")


def _in_dask_worker() -> bool:
    try:
        from distributed import get_worker
    except ImportError:
        return False
    try:
        get_worker()
    except ValueError:   # not inside a task of a Dask worker
        return False
    return True


@contextmanager
def candidate_executor(workers: int):
    """Where the calibration's starts and the candidates' fits run: tasks of the Dask cluster when the job runs
    on one (the service at scale), else a process pool of ``workers`` (the CLI, the embedded service's job
    processes), or in turn (``workers`` <= 1, or a daemonic process, which may not start children)."""
    if workers <= 1:
        yield None
    elif _in_dask_worker():
        from distributed import worker_client

        # the job's task secedes from the worker's thread while it waits, so on a one-thread worker the
        # candidates still run; pure=False: two equal fits are two tasks, not one cached result
        with worker_client() as client:
            yield client.get_executor(pure=False)
    elif multiprocessing.current_process().daemon:
        yield None
    else:
        with ProcessPoolExecutor(workers) as pool:
            yield pool


def payload_residuals(payload: dict) -> list[dict]:
    """The comparator's residuals the payload carries: ``residuals`` (the list of an assessment), or
    ``assessment`` (an assessment document), or ``assessment_path`` (a ``shm assess --json`` file)."""
    if payload.get("residuals") is not None:
        return check_residuals(payload["residuals"], "diagnosis payload")
    if isinstance(payload.get("assessment"), dict):
        return check_residuals(payload["assessment"].get("residuals") or [], "diagnosis payload: assessment")
    if payload.get("assessment_path"):
        return residuals_from_assessment_file(payload["assessment_path"])
    return []


def _mechanisms(payload: dict) -> tuple[str, ...]:
    allowed = candidate_mechanisms(payload.get("profiles_path"))
    asked = payload.get("mechanisms")
    if not asked:
        return allowed
    unknown = [m for m in asked if m not in MECHANISMS]
    if unknown:
        raise InvalidRequest(f"diagnosis payload: unknown mechanism(s) {unknown}; known: {list(MECHANISMS)}")
    return tuple(m for m in asked if m in allowed)


def run_diagnosis(payload: dict) -> dict:
    """``payload``: ``baseline`` and ``recordings`` (lists of esahm/1 file paths), optional ``profiles_path``,
    ``crossing`` ({"id", ...}), ``plot_path``, ``workers`` (default 2), the comparator's residuals
    (``residuals``, ``assessment`` or ``assessment_path``, see :func:`payload_residuals`), and for a quick
    check a subset of ``mechanisms`` and smaller ``max_evaluations`` (per candidate, default 40) and
    ``calibration_evaluations`` (default 60). Returns the diagnosis.md report."""
    crossing_id = (payload.get("crossing") or {}).get("id", "")
    baseline, under_test = load_periods(payload.get("baseline") or [], payload.get("recordings") or [])
    mechanisms = _mechanisms(payload)
    residuals = payload_residuals(payload)
    with candidate_executor(int(payload.get("workers", 2))) as executor:
        report = diagnose(baseline, under_test, crossing_id or under_test.crossing_id, mechanisms=mechanisms,
                          executor=executor, plot_path=payload.get("plot_path"), residuals=residuals,
                          profiles=payload.get("profiles_path") or None,
                          max_evaluations=int(payload.get("max_evaluations", 40)),
                          calibration_evaluations=int(payload.get("calibration_evaluations", 60)))
    report["profiles"] = {"path": payload.get("profiles_path"), "id": payload.get("profiles_id"),
                          "note": "measured profiles given: the period under test runs on their contact tables (wear is background), "
                                  "rail_geometry_wear not a candidate"
                          if payload.get("profiles_path") else None}
    # plain JSON types only: the service stores the result and answers it from GET /jobs/{id}
    return json.loads(json.dumps(report))
