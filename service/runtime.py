"""The running service: settings, database, storage, job runner and schedules, started together."""

from __future__ import annotations

import logging
from dataclasses import dataclass

from service.core.validation import VALIDATORS
from service.db.migrate import upgrade_head
from service.db.session import Database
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
        runner = JobRunner(db=db, executor=executor, max_attempts=settings.job_max_attempts)
        recovered = runner.recover()
        if recovered:
            log.info("jobs resubmitted after restart", extra={"n_jobs": len(recovered)})
        schedules = None
        if settings.run_schedules:
            schedules = ScheduleRunner(db=db, storage=storage, runner=runner)
            schedules.start()
        maintenance = Maintenance(db=db, storage=storage, every_s=settings.maintenance_every_s).start()
        log.info("service started", extra={"executor": runner.executor_name, "database": db.engine.dialect.name,
                                           "data_dir": str(storage.root)})
        return cls(settings=settings, db=db, storage=storage, runner=runner, schedules=schedules,
                   maintenance=maintenance)

    def close(self) -> None:
        if self.maintenance is not None:
            self.maintenance.shutdown()
        if self.schedules is not None:
            self.schedules.shutdown()
        self.runner.shutdown()
        self.db.dispose()
