"""Exceptions of the ingest package.

    IngestError
     └── RecordingError   an input file breaks a rule of docs/spec/recording-format.md
"""


class IngestError(Exception):
    """Base of every error raised by :mod:`ingest`."""


class RecordingError(IngestError, ValueError):
    """A recording breaks a rule of the esahm/1 format.

    ``file`` names the file, ``rule`` the first rule broken (short text that
    quotes the spec), ``detail`` what was found.
    """

    def __init__(self, file: str, rule: str, detail: str = ""):
        self.file = str(file)
        self.rule = rule
        self.detail = detail
        message = f"{self.file}: {rule}"
        if detail:
            message += f" ({detail})"
        super().__init__(message)
