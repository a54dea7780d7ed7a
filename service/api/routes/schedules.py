from __future__ import annotations

from fastapi import APIRouter, Response, status

from service.api.deps import EngineerDep, ObjectId, ReadSessionDep, RuntimeDep, SessionDep, ViewerDep
from service.api.paging import CursorQuery, LimitQuery
from service.core import schedules
from service.core.pages import DEFAULT_PAGE
from service.exceptions import InvalidRequest
from service.schemas import ScheduleCreate, ScheduleOut, SchedulePage

router = APIRouter(tags=["schedules"])


@router.post("/schedules", status_code=status.HTTP_201_CREATED, response_model=ScheduleOut,
             responses={404: {"description": "the crossing is not registered"}})
def create_schedule(body: ScheduleCreate, runtime: RuntimeDep, session: SessionDep, _: EngineerDep) -> ScheduleOut:
    if (rule := body.every_rule()) is not None:
        raise InvalidRequest(rule)
    schedule = schedules.create_schedule(session=session, data=body,
                                         min_every_s=runtime.settings.min_schedule_every_s)
    session.commit()
    if runtime.schedules is not None:
        runtime.schedules.added(schedule)
    return schedules.schedule_out(schedule)


@router.get("/schedules", response_model=SchedulePage, summary="schedules, oldest first, a page at a time")
def list_schedules(session: ReadSessionDep, _: ViewerDep, limit: LimitQuery = DEFAULT_PAGE,
                   cursor: CursorQuery = None) -> SchedulePage:
    return schedules.schedules_page(session=session, limit=limit, cursor=cursor)


@router.delete("/schedules/{schedule_id}", status_code=status.HTTP_204_NO_CONTENT, response_class=Response)
def delete_schedule(schedule_id: ObjectId, runtime: RuntimeDep, session: SessionDep, _: EngineerDep) -> Response:
    schedules.delete_schedule(session=session, schedule_id=schedule_id)
    session.commit()
    if runtime.schedules is not None:
        runtime.schedules.removed(schedule_id)
    return Response(status_code=status.HTTP_204_NO_CONTENT)
