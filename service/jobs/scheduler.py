"""Schedules on APScheduler 3.x; the ``schedules`` table is the persistent store.

APScheduler runs in memory; at start every stored schedule is added with its
stored ``next_run_at`` (a run missed while the service was down fires once,
right away: coalesced). Each run creates the task's jobs, moves
``next_run_at`` on and submits the jobs, so the table always says when a
schedule fires next and restarts lose nothing.
"""

from __future__ import annotations

import logging
from datetime import datetime, timedelta, timezone

from apscheduler.schedulers.background import BackgroundScheduler
from apscheduler.triggers.interval import IntervalTrigger

from service.core.schedules import list_schedules, task_jobs
from service.db.models import Schedule, utcnow
from service.db.session import Database
from service.jobs.runner import JobRunner
from service.storage import Storage

log = logging.getLogger("service.schedules")


class ScheduleRunner:
    def __init__(self, *, db: Database, storage: Storage, runner: JobRunner):
        self._db = db
        self._storage = storage
        self._runner = runner
        self._aps = BackgroundScheduler(timezone=timezone.utc, job_defaults={"coalesce": True, "max_instances": 1,
                                                                              "misfire_grace_time": None})

    def start(self) -> None:
        with self._db.session() as session:
            schedules = list_schedules(session=session)
            entries = [(s.id, s.every_s, s.next_run_at) for s in schedules]
        for schedule_id, every_s, next_run_at in entries:
            self._add(schedule_id, every_s, next_run_at)
        self._aps.start()

    def _add(self, schedule_id: str, every_s: float, next_run_at: datetime) -> None:
        if next_run_at.tzinfo is None:  # SQLite returns naive UTC
            next_run_at = next_run_at.replace(tzinfo=timezone.utc)
        now = datetime.now(timezone.utc)
        self._aps.add_job(self.fire, trigger=IntervalTrigger(seconds=every_s, start_date=next_run_at),
                          args=[schedule_id], id=schedule_id, replace_existing=True,
                          next_run_time=max(next_run_at, now))

    def sync(self) -> None:
        """Follow the table: add schedules other processes created, drop those they deleted."""
        with self._db.read_session() as session:
            entries = {s.id: (s.every_s, s.next_run_at) for s in list_schedules(session=session)}
        running = set(self.job_ids())
        for schedule_id in running - set(entries):
            self.removed(schedule_id)
        for schedule_id in set(entries) - running:
            self._add(schedule_id, *entries[schedule_id])

    def added(self, schedule: Schedule) -> None:
        self._add(schedule.id, schedule.every_s, schedule.next_run_at)

    def removed(self, schedule_id: str) -> None:
        if self._aps.get_job(schedule_id) is not None:
            self._aps.remove_job(schedule_id)

    def job_ids(self) -> list[str]:
        return [job.id for job in self._aps.get_jobs()]

    def fire(self, schedule_id: str) -> list[str]:
        """One run of a schedule: create its jobs (an assess run may reuse an identical queued or running
        assessment job; submitting that one again hands it over only if it is still queued, since the
        claim is an update of a queued row), persist the next run time, submit."""
        try:
            with self._db.session() as session:
                schedule = session.get(Schedule, schedule_id)
                if schedule is None:
                    self.removed(schedule_id)
                    return []
                jobs = task_jobs(session=session, storage=self._storage, schedule=schedule)
                now = utcnow()
                schedule.last_run_at = now
                schedule.next_run_at = now + timedelta(seconds=schedule.every_s)
                job_ids = [job.id for job in jobs]
            log.info("schedule fired", extra={"schedule_id": schedule_id, "jobs": job_ids})
            for job_id in job_ids:
                self._runner.submit(job_id)
            return job_ids
        except Exception:
            log.exception("schedule run failed", extra={"schedule_id": schedule_id})
            return []

    def shutdown(self) -> None:
        if self._aps.running:
            self._aps.shutdown(wait=False)
