"""Exceptions of the comparator; ``service.cli`` maps them to exit 2, ``service.api`` to HTTP 422.

    ComparatorError
     └── AssessmentInputError        the recordings, profiles or reference cannot be assessed (message names them)
          └── ReferenceMismatch      the reference period is not comparable (other crossing, direction,
                                     sensor position, or no common speed range)

The comparator keeps its own hierarchy so that it needs nothing of the web or
database layers; messages name the inputs by the labels the caller gave (a
folder on the command line, a period in the service), never a server path.
"""


class ComparatorError(Exception):
    """Base of every error raised by :mod:`service.comparator`."""


class AssessmentInputError(ComparatorError, ValueError):
    """The input of an assessment breaks a rule; the message names the input and the rule."""


class ReferenceMismatch(AssessmentInputError):
    """The reference period cannot be compared with the assessed recordings."""
