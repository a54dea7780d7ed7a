"""The running service: settings, database, storage, job runner and schedules, started together.

Every API process has a runtime; one per database is the job runner
(:mod:`service.jobs.election`): it recovers interrupted jobs, submits queued
ones and runs the schedules. A thread of each process tries for the runner's
lock every ``SHM_JOB_POLL_S`` seconds, so a runner that dies is replaced, and
the runner polls queued jobs and the schedules table as often.
"""

from __future__ import annotations

import logging
import threading
from dataclasses import dataclass, field

from service.core.validation import VALIDATORS
from service.db.migrate import upgrade_head
from service.db.session import Database
from service.jobs.election import RunnerLock
from service.jobs.executors import make_executor
from service.jobs.maintenance import Maintenance
from service.jobs.runner import JobRunner
from service.jobs.scheduler import ScheduleRunner
from service.settings import Settings
from service.storage import Storage

log = logging.getLogger("service")


@dataclass
class Runtime:
    settings: Settings
    db: Database
    storage: Storage
    runner: JobRunner
    schedules: ScheduleRunner | None
    maintenance: Maintenance | None = None
    runner_lock: RunnerLock | None = None
    _stop: threading.Event = field(default_factory=threading.Event)
    _coordinator: threading.Thread | None = None

    @property
    def is_runner(self) -> bool:
        return self.runner.active

    @classmethod
    def start(cls, settings: Settings) -> "Runtime":
        from service.core.keys import bootstrap_admin

        storage = Storage(settings.data_dir)
        VALIDATORS.start()
        url = settings.resolved_database_url
        upgrade_head(url)
        db = Database(url, sqlite_synchronous=settings.sqlite_synchronous)
        with db.session() as session:
            if bootstrap_admin(session=session, key=settings.admin_key):
                log.info("bootstrap admin key stored (from SHM_ADMIN_KEY)")
        executor = make_executor(dask_scheduler=settings.dask_scheduler, workers=settings.job_workers)
        runner = JobRunner(db=db, executor=executor, max_attempts=settings.job_max_attempts,
                           backoff_s=settings.job_backoff_s, active=False)
        maintenance = Maintenance(db=db, storage=storage, every_s=settings.maintenance_every_s).start()
        runtime = cls(settings=settings, db=db, storage=storage, runner=runner, schedules=None,
                      maintenance=maintenance, runner_lock=RunnerLock(db.engine))
        runtime._elect()  # at once, so a lone process recovers and runs jobs before it answers
        runtime._coordinator = threading.Thread(target=runtime._coordinate, name="shm-runner", daemon=True)
        runtime._coordinator.start()
        log.info("service started", extra={"executor": runner.executor_name, "database": db.engine.dialect.name,
                                           "data_dir": str(storage.root), "job_runner": runtime.is_runner})
        return runtime

    def _elect(self) -> None:
        if self.runner.active or not self.runner_lock.try_acquire():
            return
        log.info("job runner elected: this process recovers, submits and schedules jobs")
        self.runner.active = True
        recovered = self.runner.recover()
        if recovered:
            log.info("jobs resubmitted after restart", extra={"n_jobs": len(recovered)})
        if self.settings.run_schedules:
            schedules = ScheduleRunner(db=self.db, storage=self.storage, runner=self.runner)
            schedules.start()
            self.schedules = schedules

    def _coordinate(self) -> None:
        while not self._stop.wait(self.settings.job_poll_s):
            try:
                if self.runner.active and not self.runner_lock.held:
                    # The lock went with its connection: another process may be the runner now.
                    log.warning("job runner's lock lost: this process stops submitting jobs")
                    self.runner.active = False
                    if self.schedules is not None:
                        self.schedules.shutdown()
                        self.schedules = None
                self._elect()
                if self.runner.active:
                    self.runner.poll()
                    if self.schedules is not None:
                        self.schedules.sync()
            except Exception:  # the database away for a moment: the next round tries again
                log.exception("job runner round failed")

    def close(self) -> None:
        self._stop.set()
        if self._coordinator is not None:
            self._coordinator.join(timeout=10)
        if self.maintenance is not None:
            self.maintenance.shutdown()
        if self.schedules is not None:
            self.schedules.shutdown()
        self.runner.shutdown()
        if self.runner_lock is not None:
            self.runner_lock.release()
        self.db.dispose()
