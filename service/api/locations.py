"""Where the API's resources are: the prefix, and the ``Location`` header of 201 and 202 answers."""

API_PREFIX = "/api/v1"

LOCATION = {"Location": {"description": "the created resource, or the job that will give the result",
                         "schema": {"type": "string"}}}
