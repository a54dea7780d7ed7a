from __future__ import annotations

from datetime import datetime
from typing import Annotated

from fastapi import APIRouter, Path, Query, Response, status

from service.api.deps import AdminDep, ReadSessionDep, SessionDep
from service.core import keys
from service.db.models import ApiKey
from service.schemas import KeyCreate, KeyCreated, KeyList, KeyOut
from service.security import display_prefix

router = APIRouter(tags=["keys"])


def _iso(moment: datetime | None) -> str | None:
    return None if moment is None else moment.isoformat()


def key_out(row: ApiKey) -> KeyOut:
    return KeyOut(id=row.id, role=row.role, prefix=row.prefix, created_at=_iso(row.created_at),
                  last_used_at=_iso(row.last_used_at), expires_at=_iso(row.expires_at),
                  revoked_at=_iso(row.revoked_at), active=keys.is_active(row))


@router.post("/keys", status_code=status.HTTP_201_CREATED, response_model=KeyCreated,
             summary="admin: create an API key (the key is shown once)")
def create_key(body: KeyCreate, session: SessionDep, _: AdminDep) -> KeyCreated:
    key, row = keys.issue_key(session=session, role=body.role, expires_at=body.expires_at)
    session.commit()
    return KeyCreated(key=key, id=row.id, role=body.role, prefix=display_prefix(key), expires_at=_iso(row.expires_at))


@router.get("/keys", response_model=KeyList,
            summary="admin: the keys (id, role, created, last used, expiry, revocation; never the key), by id")
def list_keys(
    session: ReadSessionDep, _: AdminDep,
    limit: Annotated[int, Query(ge=1, le=1000)] = 100,
    cursor: Annotated[str | None, Query(pattern=r"^[0-9]{1,18}$", description="the previous page's next")] = None,
) -> KeyList:
    rows = keys.list_keys(session=session, limit=limit + 1, after_id=None if cursor is None else int(cursor))
    page = rows[:limit]
    return KeyList(items=[key_out(r) for r in page], next=str(page[-1].id) if len(rows) > limit else None)


@router.delete("/keys/{key_id}", status_code=status.HTTP_204_NO_CONTENT,
               summary="admin: revoke a key (its next request answers 401)",
               responses={404: {"description": "no such key"},
                          409: {"description": "the last active admin key"}})
def revoke_key(key_id: Annotated[int, Path(ge=1, le=2**62)], session: SessionDep, _: AdminDep) -> Response:
    keys.revoke_key(session=session, key_id=key_id)
    session.commit()
    return Response(status_code=status.HTTP_204_NO_CONTENT)
