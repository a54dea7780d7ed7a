"""Exceptions of the service package; only ``service.api`` turns them into HTTP answers.

    ServiceError
     ├── NotFound
     ├── Conflict
     ├── InvalidRequest   the request breaks a rule (HTTP 422, CLI exit 2)
     └── Busy             a limit on queued work is reached (HTTP 429, Retry-After)
"""


class ServiceError(Exception):
    """Base of every error raised by :mod:`service`."""


class NotFound(ServiceError):
    """The named crossing, recording, job, profile or schedule does not exist."""


class Conflict(ServiceError):
    """The request conflicts with what is stored."""


class InvalidRequest(ServiceError, ValueError):
    """The request or an input file breaks a rule; the message names it."""


class Busy(ServiceError):
    """A limit on queued work is reached; the message names it. ``retry_after_s``: when to try again."""

    def __init__(self, message: str, *, retry_after_s: int = 30):
        self.retry_after_s = retry_after_s
        super().__init__(message)
