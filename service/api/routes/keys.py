from __future__ import annotations

from datetime import datetime
from typing import Annotated

from fastapi import APIRouter, Path, Response, status

from service.api.deps import AdminDep, ReadSessionDep, SessionDep
from service.api.paging import CursorQuery, LimitQuery
from service.core import keys
from service.core.pages import DEFAULT_PAGE, decode_cursor, page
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
def list_keys(session: ReadSessionDep, _: AdminDep, limit: LimitQuery = DEFAULT_PAGE,
              cursor: CursorQuery = None) -> KeyList:
    after = decode_cursor(cursor, int)[0] if cursor else None
    rows, next_cursor = page(keys.list_keys(session=session, limit=limit + 1, after_id=after), limit,
                             lambda row: (row.id,))
    return KeyList(items=[key_out(r) for r in rows], next=next_cursor)


@router.delete("/keys/{key_id}", status_code=status.HTTP_204_NO_CONTENT,
               summary="admin: revoke a key (its next request answers 401)",
               responses={404: {"description": "no such key"},
                          409: {"description": "the last active admin key"}})
def revoke_key(key_id: Annotated[int, Path(ge=1, le=2**62)], session: SessionDep, _: AdminDep) -> Response:
    keys.revoke_key(session=session, key_id=key_id)
    session.commit()
    return Response(status_code=status.HTTP_204_NO_CONTENT)
