"""Exceptions of the sim package.

    SimError
     ├── ProfileError     a crossing-profiles/1 document breaks a rule of docs/spec/profile-format.md
     └── ParameterError   an unknown effect, parameter or option, or a value out of range
"""


class SimError(Exception):
    """Base of every error raised by :mod:`sim`."""


class ProfileError(SimError, ValueError):
    """A crossing-profiles/1 document is invalid; the message names the section and point."""

    def __init__(self, source: str, rule: str, section: int | None = None, point: int | None = None):
        self.source = str(source)
        self.rule = rule
        self.section = section
        self.point = point
        where = ""
        if section is not None:
            where += f" section {section}"
        if point is not None:
            where += f" point {point}"
        super().__init__(f"{self.source}:{where}: {rule}" if where else f"{self.source}: {rule}")


class ParameterError(SimError, ValueError):
    """An option, effect id, parameter name or value is not valid."""
