"""The webhook delivery log: every attempt to send a result to a submission's callback URL."""

from __future__ import annotations

import datetime as dt
from typing import Annotated

from fastapi import APIRouter, HTTPException, Query
from pydantic import BaseModel
from sqlalchemy import or_, select

from server.api.deps import DB, Caller, Instructor, visible_submission
from server.models import WebhookDelivery
from server.schemas import SubmissionId
from server.webhooks import REFUSED

router = APIRouter(prefix="/api/v1", tags=["webhooks"])


class DeliveryPublic(BaseModel):
    """One delivery attempt: ``pending`` until made, then ``delivered``, ``failed`` or ``refused``."""

    id: int
    submission_id: str
    url: str
    attempt: int
    state: str
    status_code: int | None
    response_excerpt: str | None  # the start of the receiver's answer (its first 300 characters)
    error: str | None
    created_at: dt.datetime  # when the attempt was made (scheduled, while pending)
    next_attempt_at: dt.datetime | None  # when a pending attempt is due


def delivery_public(row: WebhookDelivery) -> DeliveryPublic:
    """A delivery attempt as the API and the instructor's pages show it."""
    if row.delivered:
        state = "delivered"
    elif row.error is not None and row.error.startswith(REFUSED):
        state = "refused"
    elif row.status_code is not None or row.error is not None:
        state = "failed"
    else:
        state = "pending"
    return DeliveryPublic(id=row.id, submission_id=row.submission_id, url=row.url, attempt=row.attempt, state=state,
                          status_code=row.status_code, response_excerpt=row.response_excerpt, error=row.error,
                          created_at=row.created_at,
                          next_attempt_at=row.next_attempt_at)


@router.get("/submissions/{submission_id}/deliveries")
def submission_deliveries(submission_id: SubmissionId, db: DB, who: Caller) -> list[DeliveryPublic]:
    """The delivery log of one submission's callback, oldest attempt first (instructor and lms tokens)."""
    if who.role not in ("instructor", "lms"):
        raise HTTPException(403, "the delivery log needs an instructor or lms token")
    visible_submission(db, who, submission_id)  # an lms token reads the deliveries its scope covers
    rows = db.scalars(select(WebhookDelivery).where(WebhookDelivery.submission_id == submission_id)
                      .order_by(WebhookDelivery.id))
    return [delivery_public(row) for row in rows]


@router.get("/webhooks/deliveries")
def deliveries(db: DB, who: Instructor, failed: bool = False,
               limit: Annotated[int, Query(ge=1, le=1000)] = 100) -> list[DeliveryPublic]:
    """Delivery attempts, newest first; ``failed=true`` keeps those that ended undelivered (instructor)."""
    query = select(WebhookDelivery).order_by(WebhookDelivery.id.desc()).limit(limit)
    if failed:
        query = query.where(WebhookDelivery.delivered.is_(False),
                            or_(WebhookDelivery.status_code.is_not(None), WebhookDelivery.error.is_not(None)))
    return [delivery_public(row) for row in db.scalars(query)]
