"""Content negotiation (RFC 9110, section 12.5.1) for the answers offered as JSON, CSV and Parquet."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from fastapi import HTTPException, Request, status
from fastapi.responses import Response

from service.tables import CSV_MEDIA_TYPE, PARQUET_MEDIA_TYPE, parquet_available, to_csv, to_parquet

JSON_MEDIA_TYPE = "application/json"


def _ranges(accept: str) -> list[tuple[str, float]]:
    ranges = []
    for part in accept.split(","):
        media, *params = (piece.strip() for piece in part.split(";"))
        if not media:
            continue
        quality = 1.0
        for param in params:
            name, _, value = param.partition("=")
            if name.strip().lower() == "q":
                try:
                    quality = float(value)
                except ValueError:
                    quality = 0.0
        ranges.append((media.lower(), quality))
    return ranges


def _quality(offered: str, ranges: list[tuple[str, float]]) -> float:
    # the most specific range that matches decides (text/csv over text/* over */*)
    kind = offered.split("/")[0]
    best, specificity = 0.0, -1
    for media, quality in ranges:
        rank = 2 if media == offered else 1 if media == f"{kind}/*" else 0 if media == "*/*" else -1
        if rank > specificity:
            best, specificity = quality, rank
    return best if specificity >= 0 else 0.0


def choose_media_type(accept: str | None, offered: Sequence[str]) -> str | None:
    """The offered media type the ``Accept`` header prefers (the first offered on a tie, or without Accept)."""
    if not accept or not accept.strip():
        return offered[0]
    ranges = _ranges(accept)
    scored = [(_quality(media, ranges), -k, media) for k, media in enumerate(offered)]
    quality, _, media = max(scored)
    return media if quality > 0 else None


def offered_media_types() -> list[str]:
    return [JSON_MEDIA_TYPE, CSV_MEDIA_TYPE, *([PARQUET_MEDIA_TYPE] if parquet_available() else [])]


def tabular(request: Request, document: Any, rows: Sequence[Mapping[str, Any]], columns: Sequence[str],
            filename: str, *, headers: dict[str, str] | None = None) -> Any:
    """``document`` for JSON, or ``rows`` as CSV or Parquet, as the request's Accept prefers; 406 otherwise."""
    offered = offered_media_types()
    media = choose_media_type(request.headers.get("accept"), offered)
    if media is None:
        raise HTTPException(status.HTTP_406_NOT_ACCEPTABLE,
                            f"this answer is offered as {', '.join(offered)} (Parquet needs the server's "
                            "optional pyarrow)")
    if media == JSON_MEDIA_TYPE:
        return document
    disposition = {"Content-Disposition": f'attachment; filename="{filename}.'
                                          f'{"csv" if media == CSV_MEDIA_TYPE else "parquet"}"',
                   "Vary": "Accept", **(headers or {})}
    if media == CSV_MEDIA_TYPE:
        return Response(to_csv(rows, columns), media_type=f"{CSV_MEDIA_TYPE}; charset=utf-8", headers=disposition)
    return Response(to_parquet(rows, columns), media_type=PARQUET_MEDIA_TYPE, headers=disposition)


def tabular_openapi(model_ref: str | None = None) -> dict[int | str, dict[str, Any]]:
    """``responses=`` of a route answered through :func:`tabular`."""
    return {
        200: {"content": {
            CSV_MEDIA_TYPE: {"schema": {"type": "string"}},
            PARQUET_MEDIA_TYPE: {"schema": {"type": "string", "format": "binary"},
                                 "description": "when the server has the optional pyarrow"},
        }, "headers": {"Vary": {"schema": {"type": "string"}}}},
        406: {"description": "none of the media types in Accept is offered (JSON, CSV, Parquet with pyarrow)"},
    }
