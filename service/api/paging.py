"""The query parameters of the paginated list endpoints (``service.core.pages``)."""

from __future__ import annotations

from typing import Annotated

from fastapi import Query

from service.core.pages import CURSOR_MAX_LENGTH, CURSOR_PATTERN, MAX_PAGE

LimitQuery = Annotated[int, Query(ge=1, le=MAX_PAGE, description="items per page")]
CursorQuery = Annotated[str | None, Query(max_length=CURSOR_MAX_LENGTH, pattern=CURSOR_PATTERN,
                                          description="the previous page's next")]
