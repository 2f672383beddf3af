"""Assignment and Grade Services: a student's score posted to the line item of the link they launched.

Each ``ScorePost`` row is one student's cell of one line item (made at launch).  Storing a result sets
its ``next_try`` in the storing transaction; the ``ScorePoster`` thread computes the score at send time
(best or latest, after the late penalty: ``AssignmentSettings.lti_score``), creates the line item when
the link has none, and posts it with an OAuth2 client-credentials token got with a JWT client assertion
signed by the tool's key.  A failed post is retried after 1, 2, 4 ... times ``SHADERGRADE_LTI_BACKOFF``
seconds, up to ``SHADERGRADE_LTI_ATTEMPTS`` posts; the row keeps the attempts and the last error, so
what is owed when the service stops is posted after it starts again, and each row is retried on its own.
"""

from __future__ import annotations

import datetime as dt
import logging
import threading
import time
from typing import Any
from urllib.parse import urlsplit, urlunsplit

import httpx2
from sqlalchemy import select, update
from sqlalchemy.orm import Session, sessionmaker

from grader import Assignment
from server import policy
from server.background import BackgroundLoop
from server.config import Settings
from server.lti import keys
from server.lti.messages import SCOPE_LINEITEM, SCOPE_SCORE
from server.lti.models import LtiUser, Platform, ResourceLink, ScorePost
from server.models import Submission, now

log = logging.getLogger(__name__)

POLL_SECONDS = 1.0
MAX_DELAY = 6 * 60 * 60.0  # seconds: six hours between posts at most, however many have failed
LINEITEM = "application/vnd.ims.lis.v2.lineitem+json"
LINEITEMS = "application/vnd.ims.lis.v2.lineitemcontainer+json"
SCORE = "application/vnd.ims.lis.v1.score+json"
ASSERTION_TYPE = "urn:ietf:params:oauth:client-assertion-type:jwt-bearer"


class PlatformCallFailed(Exception):
    """A call to the platform that did not succeed; the message says which and how."""


class PlatformClient:
    """Calls to a platform's services with OAuth2 access tokens, cached per platform and scopes."""

    def __init__(self, timeout: float) -> None:
        self.timeout = timeout
        self._tokens: dict[tuple[int, str], tuple[float, str]] = {}
        self._lock = threading.Lock()

    def _token(self, db: Session, platform: Platform, scopes: str) -> str:
        with self._lock:
            expires, token = self._tokens.get((platform.id, scopes), (0.0, ""))
        if expires > time.monotonic():
            return token
        assertion = keys.sign(db, {"iss": platform.client_id, "sub": platform.client_id, "aud": platform.token_url})
        answer = self._send("POST", platform.token_url, data={
            "grant_type": "client_credentials", "client_assertion_type": ASSERTION_TYPE,
            "client_assertion": assertion, "scope": scopes})
        body = answer.json()
        if not isinstance(body, dict) or not isinstance(body.get("access_token"), str):
            raise PlatformCallFailed(f"the token endpoint {platform.token_url} answered without an access_token")
        lifetime = float(body.get("expires_in") or 3600)
        with self._lock:
            self._tokens[(platform.id, scopes)] = (time.monotonic() + lifetime - 30, body["access_token"])
        return str(body["access_token"])

    def _send(self, method: str, url: str, **kwargs: Any) -> httpx2.Response:
        try:
            answer = httpx2.request(method, url, timeout=self.timeout, follow_redirects=False, **kwargs)
        except httpx2.HTTPError as exc:
            raise PlatformCallFailed(f"{method} {url}: {type(exc).__name__}: {exc}") from None
        if not answer.is_success:
            raise PlatformCallFailed(f"{method} {url} answered {answer.status_code}: {answer.text[:300]}")
        return answer

    def call(self, db: Session, platform: Platform, scopes: list[str], method: str, url: str,
             **kwargs: Any) -> httpx2.Response:
        """One authorised call (a rejected token is dropped from the cache, so the next call gets another)."""
        scope = " ".join(sorted(scopes))
        token = self._token(db, platform, scope)
        headers = {**kwargs.pop("headers", {}), "Authorization": f"Bearer {token}"}
        try:
            return self._send(method, url, headers=headers, **kwargs)
        except PlatformCallFailed as exc:
            if " answered 401" in str(exc):
                with self._lock:
                    self._tokens.pop((platform.id, scope), None)
            raise


def score_of(db: Session, assignment: Assignment, student: str) -> float | None:
    """The score to send: of the student's latest or best graded submission, after the late penalty."""
    rules = policy.rules(db, assignment.id)
    scores: list[float] = []
    for sub in db.scalars(select(Submission).where(Submission.assignment == assignment.id,
                                                   Submission.student == student)
                          .order_by(Submission.created_at, Submission.id)):
        if sub.results:
            score = sub.results[-1].score
            late = policy.late(rules, sub.created_at, score)
            scores.append(late.score_after if late is not None else score)
    if not scores:
        return None
    return max(scores) if (rules.lti_score or "latest") == "best" else scores[-1]


def _scores_url(lineitem: str) -> str:
    parts = urlsplit(lineitem)
    return urlunsplit(parts._replace(path=parts.path.rstrip("/") + "/scores"))


def line_item(db: Session, client: PlatformClient, platform: Platform, link: ResourceLink,
              assignment: Assignment) -> str:
    """The link's line item URL: the one the launch gave, else the one for this link, else a new one."""
    if link.lineitem_url:
        return link.lineitem_url
    if not link.lineitems_url:
        raise PlatformCallFailed("the launch gave no line items service (the LMS grants no grade passback)")
    found = client.call(db, platform, [SCOPE_LINEITEM], "GET", link.lineitems_url,
                        params={"resource_link_id": link.resource_link_id}, headers={"Accept": LINEITEMS}).json()
    items = [i for i in found if isinstance(i, dict) and i.get("resourceLinkId") == link.resource_link_id] \
        if isinstance(found, list) else []
    if items and isinstance(items[0].get("id"), str):
        link.lineitem_url = items[0]["id"]
    else:
        made = client.call(db, platform, [SCOPE_LINEITEM], "POST", link.lineitems_url, headers={
            "Content-Type": LINEITEM, "Accept": LINEITEM}, json={
            "scoreMaximum": assignment.max_score, "label": assignment.title, "resourceId": assignment.id,
            "resourceLinkId": link.resource_link_id, "tag": "shadergrade"}).json()
        if not isinstance(made, dict) or not isinstance(made.get("id"), str):
            raise PlatformCallFailed(f"creating a line item at {link.lineitems_url} gave no id")
        link.lineitem_url = made["id"]
    db.commit()
    assert link.lineitem_url is not None
    return link.lineitem_url


def post(db: Session, client: PlatformClient, post_id: int, assignments: dict[str, Assignment]) -> float | None:
    """Send the score a cell is owed; the score sent (None when there is nothing to send)."""
    row = db.get(ScorePost, post_id)
    link = db.get(ResourceLink, row.link_id) if row is not None else None
    user = db.get(LtiUser, row.user_id) if row is not None else None
    platform = db.get(Platform, link.platform_id) if link is not None else None
    if link is None or user is None or platform is None or user.student is None:
        return None
    assignment = assignments.get(link.assignment)
    if assignment is None:
        raise PlatformCallFailed(f"assignment {link.assignment!r} is not served any more")
    given = score_of(db, assignment, user.student)
    if given is None:
        return None
    url = _scores_url(line_item(db, client, platform, link, assignment))
    stamp = dt.datetime.now(dt.UTC).isoformat(timespec="milliseconds")
    client.call(db, platform, [SCOPE_SCORE], "POST", url, headers={"Content-Type": SCORE}, json={
        "userId": user.sub, "scoreGiven": given, "scoreMaximum": assignment.max_score,
        "activityProgress": "Completed", "gradingProgress": "FullyGraded", "timestamp": stamp})
    return given


class ScorePoster:
    """The background thread that posts owed scores and schedules the retries of failed posts."""

    def __init__(self, sessions: sessionmaker[Session], settings: Settings,
                 assignments: dict[str, Assignment]) -> None:
        self.sessions, self.settings, self.assignments = sessions, settings, assignments
        self.client = PlatformClient(settings.lti_timeout)
        self.loop = BackgroundLoop("shadergrade-lti-scores", self._post_due, POLL_SECONDS)

    def start(self) -> None:
        """Start posting (what an earlier run left owed included)."""
        self.loop.start()

    def stop(self) -> None:
        """Stop after the post in flight; what is owed stays stored for the next start."""
        self.loop.stop(self.settings.lti_timeout * 3 + 5)

    def schedule(self, session: Session, sub: Submission, document: dict[str, Any], seconds: float | None) -> None:
        """Result hook: the student's cells of this assignment's links are owed a score (same transaction)."""
        owe(session, sub)
        self.loop.wake()

    def _post_due(self) -> None:
        while not self.loop.stopping and (claimed := self._claim()) is not None:
            self._attempt(*claimed)

    def _claim(self) -> tuple[int, dt.datetime] | None:
        """Lease the earliest due post (a second service on the database leaves it alone): id and lease."""
        lease = dt.timedelta(seconds=self.settings.lti_timeout * 3 + 30)
        for _ in range(10):
            with self.sessions() as session:
                current = now()
                row = session.scalars(select(ScorePost).where(ScorePost.next_try <= current)
                                      .order_by(ScorePost.next_try, ScorePost.id).limit(1)).first()
                if row is None:
                    return None
                until = current + lease
                claimed = session.execute(update(ScorePost).where(
                    ScorePost.id == row.id, ScorePost.next_try == row.next_try).values(next_try=until))
                session.commit()
                if getattr(claimed, "rowcount", 1) == 1:
                    return row.id, until
        return None

    def _attempt(self, post_id: int, lease: dt.datetime) -> None:
        error: str | None = None
        sent: float | None = None
        try:
            with self.sessions() as session:
                sent = post(session, self.client, post_id, self.assignments)
        except PlatformCallFailed as exc:
            error = str(exc)[:2000]
        except Exception as exc:  # a database hiccup or a malformed answer: retried like a failed post
            log.exception("grade post %s failed unexpectedly", post_id)
            error = f"{type(exc).__name__}: {exc}"[:2000]
        self._record(post_id, lease, sent, error)

    def _record(self, post_id: int, lease: dt.datetime, sent: float | None, error: str | None) -> None:
        with self.sessions() as session:
            row = session.get(ScorePost, post_id)
            if row is None or row.next_try != lease:
                return  # deleted, or a newer result made it owed again meanwhile: that post follows
            row.attempts += 1
            if error is None:
                row.next_try, row.last_error, row.done_at = None, None, now()
                row.sent_score = sent if sent is not None else row.sent_score
            else:
                row.last_error = error
                retry = row.attempts < self.settings.lti_attempts
                delay = min(MAX_DELAY, self.settings.lti_backoff * 2 ** (row.attempts - 1))
                row.next_try = now() + dt.timedelta(seconds=delay) if retry else None
                log.warning("grade post %s (attempt %d%s): %s", post_id, row.attempts,
                            "" if retry else ", given up", error)
            session.commit()


def owe(session: Session, sub: Submission) -> None:
    """Mark the submitter's cells of the submission's assignment as owed a score now."""
    users = select(LtiUser.id).where(LtiUser.student == sub.student)
    links = select(ResourceLink.id).where(ResourceLink.assignment == sub.assignment)
    session.execute(update(ScorePost).where(ScorePost.user_id.in_(users), ScorePost.link_id.in_(links))
                    .values(next_try=now(), attempts=0, last_error=None))


def owed_hook(session: Session, sub: Submission, document: dict[str, Any], seconds: float | None) -> None:
    """Result hook of a process that does not post (a Celery worker): the web service's poster sends them."""
    owe(session, sub)
