"""The diagnosis' errors: the CLI answers them with exit 2, the API with 422."""


class DiagnosisInputError(ValueError):
    """Recordings or options that a diagnosis cannot take; the message names the folder or file and the rule,
    never a server path beyond what the caller gave."""
