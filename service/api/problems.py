"""RFC 9457 problem details: the one error format of the API, and its place in the OpenAPI document.

Every error answer is ``application/problem+json`` with ``type``, ``title``,
``status`` and ``detail``; a broken recording or profile rule adds ``rule``
(and ``file`` where ingest names one), a request that fails validation adds
``errors`` (one entry per field). ``type`` is ``about:blank`` when the status
says it all, otherwise one of :data:`PROBLEM_TYPES` (docs/service.md lists them).

:func:`add_problem_handlers` maps exceptions to problems; :func:`document_problems`
adds the error answers each operation can give to the OpenAPI document, from
what the operation declares (its key dependency, path parameters, body).
"""

from __future__ import annotations

import http
import os
from collections.abc import Iterable
from typing import Any

from fastapi import APIRouter, FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from fastapi.routing import APIRoute
from pydantic import BaseModel, ConfigDict, Field
from starlette.exceptions import HTTPException as StarletteHTTPException
from starlette.routing import compile_path

from service.exceptions import Busy, Conflict, InvalidRequest, NotFound

PROBLEM_MEDIA_TYPE = "application/problem+json"
_TYPE_PREFIX = "urn:crossing-shm:problem:"
PROBLEM_TYPES = {
    "validation": "the request's parameters or body do not match the OpenAPI document",
    "rule-broken": "a recording, profiles document or request breaks a rule of the format or the service",
    "not-found": "the named crossing, recording, job, profiles document, schedule or reference does not exist",
    "conflict": "the request conflicts with what is stored",
}


class ValidationItem(BaseModel):
    loc: list[str | int] = Field(description="where: body, query, path, then the field names")
    msg: str
    type: str


class Problem(BaseModel):
    """An error answer (RFC 9457)."""

    model_config = ConfigDict(extra="allow", json_schema_extra={"additionalProperties": True})

    type: str = Field(description="about:blank, or urn:crossing-shm:problem:<name> (docs/service.md)")
    title: str
    status: int = Field(ge=400, le=599)
    detail: str
    rule: str | None = Field(default=None, description="the rule broken, quoting the format's text")
    file: str | None = Field(default=None, description="the file that breaks it (a name, never a server path)")
    errors: list[ValidationItem] | None = Field(default=None, description="validation errors, one per field")


def problem_type(name: str) -> str:
    return _TYPE_PREFIX + name


def problem_response(status: int, detail: str, *, type_: str = "about:blank", title: str | None = None,
                     headers: dict[str, str] | None = None, **extra: Any) -> JSONResponse:
    body: dict[str, Any] = {"type": type_, "title": title or http.HTTPStatus(status).phrase, "status": status,
                            "detail": detail}
    body.update({key: value for key, value in extra.items() if value is not None})
    return JSONResponse(body, status_code=status, headers=headers, media_type=PROBLEM_MEDIA_TYPE)


def _without_server_paths(request: Request, text: str) -> str:
    """Drop the data folder's absolute path from a message: answers name files, never server paths."""
    runtime = getattr(request.app.state, "runtime", None)
    data_dir = getattr(getattr(runtime, "settings", None), "data_dir", None)
    if data_dir is None:
        return text
    for prefix in {str(data_dir), os.path.realpath(str(data_dir))}:
        text = text.replace(prefix.rstrip("/") + "/", "")
    return text


def _documented_methods(app: FastAPI, path: str) -> list[str]:
    """The methods the OpenAPI document lists for the path template that matches ``path``."""
    for template, operations in app.openapi().get("paths", {}).items():
        regex, _format, _convertors = compile_path(template)
        if regex.match(path):
            return sorted(method.upper() for method in operations)
    return []


def _field_errors(exc: RequestValidationError) -> list[dict[str, Any]]:
    # The rejected input is not echoed: it may be large, and a body may carry a key.
    return [{"loc": [part if isinstance(part, int) else str(part) for part in error.get("loc", ())],
             "msg": str(error.get("msg", "")), "type": str(error.get("type", ""))}
            for error in exc.errors()]


def add_problem_handlers(app: FastAPI) -> None:
    """Every error the API answers, as problem details."""

    @app.exception_handler(StarletteHTTPException)
    async def _http(request: Request, exc: StarletteHTTPException):
        detail = exc.detail if isinstance(exc.detail, str) else http.HTTPStatus(exc.status_code).description
        headers = dict(getattr(exc, "headers", None) or {})
        if exc.status_code == 405 and (allowed := _documented_methods(app, request.url.path)):
            # Starlette's Allow names one route's methods; a path has one route per method here
            headers["Allow"] = ", ".join(allowed)
        return problem_response(exc.status_code, _without_server_paths(request, detail), headers=headers or None)

    @app.exception_handler(RequestValidationError)
    async def _validation(_request: Request, exc: RequestValidationError):
        errors = _field_errors(exc)
        first = errors[0] if errors else {"loc": [], "msg": "invalid request"}
        where = ".".join(str(part) for part in first["loc"])
        more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
        return problem_response(422, f"{where}: {first['msg']}{more}" if where else first["msg"] + more,
                                type_=problem_type("validation"), title="Request validation failed", errors=errors)

    @app.exception_handler(Exception)
    async def _internal(_request: Request, _exc: Exception):
        # Starlette logs the exception after this answer; the answer itself says nothing of it
        return problem_response(500, "an internal error; the server's log has the details")

    @app.exception_handler(NotFound)
    async def _not_found(request: Request, exc: NotFound):
        return problem_response(404, _without_server_paths(request, str(exc)), type_=problem_type("not-found"))

    @app.exception_handler(Conflict)
    async def _conflict(request: Request, exc: Conflict):
        return problem_response(409, _without_server_paths(request, str(exc)), type_=problem_type("conflict"))

    @app.exception_handler(Busy)
    async def _busy(request: Request, exc: Busy):
        return problem_response(429, _without_server_paths(request, str(exc)), type_=problem_type("busy"),
                                headers={"Retry-After": str(exc.retry_after_s)})

    async def _rule_broken(request: Request, exc: Exception):
        rule = getattr(exc, "rule", None)
        file = getattr(exc, "file", None)
        detail = str(exc)
        if file:
            file = os.path.basename(str(file))
            # ingest's message starts with the file's (server) path; the problem names it in ``file``
            detail = detail.replace(str(exc.file), file, 1)
        return problem_response(422, _without_server_paths(request, detail), type_=problem_type("rule-broken"),
                                title="A rule is broken", rule=rule if isinstance(rule, str) else None,
                                file=file or None)

    from ingest.exceptions import RecordingError
    from service.comparator.exceptions import AssessmentInputError
    from service.diagnosis.exceptions import DiagnosisInputError
    from sim.exceptions import ParameterError, ProfileError

    for exc_type in (InvalidRequest, RecordingError, ProfileError, ParameterError, AssessmentInputError,
                     DiagnosisInputError):
        app.add_exception_handler(exc_type, _rule_broken)


ERROR_TEXT = {
    400: "the body is not valid JSON",
    401: "no API key, or a key that is not valid (WWW-Authenticate: Bearer)",
    403: "the key's role is too small for this operation",
    404: "a crossing, recording, job or other object named in the request does not exist",
    406: "none of the media types in Accept is offered",
    409: "the request conflicts with what is stored",
    413: "the request body is larger than the limit",
    415: "the body's Content-Type is not the one this operation takes",
    422: "the request breaks a rule: a parameter or the body does not validate, or a named rule of a format",
    429: "a limit on queued work is reached (named in detail); try again after Retry-After seconds",
}


def _dependency_names(route: APIRoute) -> set[str]:
    names: set[str] = set()
    stack = list(route.dependant.dependencies)
    while stack:
        dependant = stack.pop()
        names.add(getattr(dependant.call, "__name__", ""))
        stack.extend(dependant.dependencies)
    return names


def _problem_content() -> dict[str, Any]:
    return {PROBLEM_MEDIA_TYPE: {"schema": {"$ref": "#/components/schemas/Problem"}}}


def document_problems(app: FastAPI, mounted: Iterable[tuple[APIRouter, str]]) -> None:
    """Replace ``app.openapi`` by one whose operations list every error answer they give, as problems.

    ``mounted`` are the ``(router, prefix)`` pairs included in the app: their routes tell which
    dependencies (a key, a role) each operation has.
    """
    plain_openapi = app.openapi
    routes = {(prefix + route.path_format, method.lower()): route
              for router, prefix in mounted for route in router.routes if isinstance(route, APIRoute)
              for method in route.methods}

    def openapi() -> dict[str, Any]:
        if app.openapi_schema is not None:
            return app.openapi_schema
        schema = plain_openapi()
        components = schema.setdefault("components", {}).setdefault("schemas", {})
        problem_schema = Problem.model_json_schema(ref_template="#/components/schemas/{model}")
        components.update(problem_schema.pop("$defs", {}))
        components["Problem"] = problem_schema
        for path, operations in schema.get("paths", {}).items():
            for method, operation in operations.items():
                route = routes.get((path, method))
                codes = set()
                # A key is required where current_caller is a dependency (an optional key never answers 401);
                # 403 only where a role above viewer is required (every key is at least a viewer).
                needs = _dependency_names(route) if route is not None else set()
                if "current_caller" in needs:
                    codes.add(401)
                elif "optional_caller" in needs:
                    # open, and says more to a key: the key is optional ({} is "no security" in OpenAPI)
                    operation["security"] = [{}, *operation.get("security", [])]
                if needs & {"require_engineer", "require_admin"}:
                    codes.add(403)
                if "{" in path:
                    codes.add(404)
                if operation.get("parameters") or "requestBody" in operation:
                    codes.add(422)
                if "requestBody" in operation:
                    codes.add(413)
                    if "application/json" in operation["requestBody"].get("content", {}):
                        codes.add(400)
                responses = operation.setdefault("responses", {})
                # FastAPI's own validation-error answer is replaced by the problem (the handler above)
                for code in codes | {int(c) for c in responses if str(c).isdigit() and int(c) >= 400}:
                    entry = responses.setdefault(str(code), {"description": ERROR_TEXT.get(code, "error")})
                    entry["content"] = _problem_content()
        components.pop("HTTPValidationError", None)
        components.pop("ValidationError", None)
        app.openapi_schema = schema
        return schema

    app.openapi = openapi
