"""The service's domain errors: what the rules refuse about a submission or a regrade.  They know nothing of
HTTP; the API translates them in one handler (``server/api/deps.py``, ``STATUS``) and the pages into their
messages."""

from __future__ import annotations


class SubmissionProblem(Exception):
    """A request about submissions the rules refuse; ``str(exc)`` is the message for the caller."""


class NoSuchSubmission(SubmissionProblem):
    """The submission does not exist, or the caller may not read it (which looks the same)."""


class UnknownAssignment(SubmissionProblem):
    """The submission names no assignment this service grades (or names none among several)."""


class InvalidSubmission(SubmissionProblem):
    """The submission itself breaks a rule: no files, a bad file name, a field a caller may not set."""


class UploadTooLarge(SubmissionProblem):
    """The files together are over the upload limit."""


class NotAllowed(SubmissionProblem):
    """The caller may not submit this (a token scoped to other assignments)."""


class LateRefused(SubmissionProblem):
    """The due date has passed and the assignment refuses late submissions."""


class AttemptLimitReached(SubmissionProblem):
    """The student has used every attempt the assignment allows."""


class AlreadyQueued(SubmissionProblem):
    """The submission is queued or being graded; a regrade waits for its result."""
