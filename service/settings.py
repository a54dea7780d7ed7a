"""Settings of the service: one pydantic-settings class read from ``SHM_`` environment variables.

The names and defaults of docs/spec/interfaces.md ("Settings") are kept exactly; the
extra ones are documented in the README's "Settings" section.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

from pydantic import Field
from pydantic_settings import BaseSettings, SettingsConfigDict


class Settings(BaseSettings):
    """Every setting of the service; environment variable = ``SHM_`` + upper-case name."""

    model_config = SettingsConfigDict(env_prefix="SHM_", extra="ignore")

    database_url: str | None = Field(
        default=None,
        description="SQLAlchemy URL (postgresql+psycopg://...); default: SQLite file shm.sqlite3 in the data folder",
    )
    data_dir: Path = Field(default=Path("./shm-data"), description="recordings, results, the SQLite file")
    admin_key: str | None = Field(
        default=None, description="bootstrap admin key, stored hashed on start when no admin key exists"
    )
    dask_scheduler: str | None = Field(
        default=None, description="tcp://host:port: run jobs on that Dask cluster instead of the local process pool"
    )
    max_upload_bytes: int = Field(default=2 * 1024**3, gt=0, description="larger uploads answer 413")
    max_profiles_bytes: int = Field(
        default=64 * 1024**2, gt=0, description="larger crossing-profiles/1 uploads answer 413"
    )
    max_json_bytes: int = Field(
        default=1024**2, gt=0, description="larger bodies of every other request (JSON) answer 413, before parsing"
    )
    job_workers: int = Field(default=2, ge=1, description="processes of the local job pool")
    job_poll_s: float = Field(
        default=2.0, gt=0, description="seconds between the runner's looks at queued jobs and schedules, and "
                                       "between other processes' tries to become the runner")
    job_backoff_s: float = Field(
        default=2.0, ge=0, description="wait before a job's first retry, doubled each attempt (at most 300 s)")
    max_queued_jobs: int = Field(
        default=1000, ge=1, description="uploads, simulations and diagnoses answer 429 while this many jobs are queued")
    min_schedule_every_s: float = Field(
        default=60.0, ge=1, description="a schedule fires at most this often (each run creates jobs)")
    job_max_attempts: int = Field(
        default=3, ge=1, description="a job interrupted or failed by a crash is retried up to this many attempts"
    )
    log_level: str = Field(default="INFO", description="level of the JSON log lines on stderr")
    metrics_public: bool = Field(
        default=False, description="serve /metrics without a key (default: any valid key; for a scraper on a private network)"
    )
    page_cookie_max_age_s: int = Field(
        default=8 * 3600, gt=0, description="lifetime of the report pages' key cookie (shorter when the key expires sooner)"
    )
    run_schedules: bool = Field(default=True, description="run the APScheduler schedules in this process")
    maintenance_every_s: float = Field(
        default=600.0, gt=0, description="seconds between clean-ups of stale partial uploads and orphan stored files")
    sqlite_synchronous: Literal["FULL", "NORMAL"] = Field(
        default="FULL", description="SQLite only: FULL fsyncs every commit (an answered upload survives a power "
                                    "loss); NORMAL is faster and survives a crash of the process only")

    @property
    def resolved_database_url(self) -> str:
        """The database URL, defaulting to a SQLite file inside :attr:`data_dir`."""
        if self.database_url:
            return self.database_url
        return f"sqlite:///{(self.data_dir / 'shm.sqlite3').resolve()}"

    @property
    def recordings_dir(self) -> Path:
        return self.data_dir / "recordings"

    @property
    def profiles_dir(self) -> Path:
        return self.data_dir / "profiles"

    @property
    def tmp_dir(self) -> Path:
        return self.data_dir / "tmp"
