"""The submission corpora: one folder per assignment of correct and wrong solutions, found by its corpus.toml.

A corpus is any folder ``tests/<name>/`` holding a ``corpus.toml``::

    assignment = "exercise4"   # a built-in assignment id
    hint_rate = 0.8            # the share of hinted mistake cases whose hint the catalogue must name

and the cases ``correct/<case>/`` and ``mistakes/<case>/``, each one submission plus an ``expect.toml``:

- ``pass`` / ``fail``: task ids whose ``passed`` must be true / false (tasks in neither are not asserted);
  the submission must then be ``graded``.
- ``status`` (instead of pass/fail): the expected submission status, with ``error_file`` (a message must
  name that file) and optionally ``error_line`` (an int, or a list of acceptable lines: Mesa reports a
  missing semicolon on the line of the next token, a friendlier grader on the line that lacks it).
- ``messages_mention``: strings that some message of the result (top level, task or check) must contain.
- ``messages_omit``: strings that no message of the result may contain.
- ``not_attempted``: task ids whose ``state`` must be ``not_attempted`` (a bonus task nothing attempts).
- ``task_messages`` / ``task_omit``: per task id, strings that the task's messages or hint must / may not
  contain.
- a case holding a ``.zip`` hands in the zip itself, as a student uploads it.
- ``hint_task`` and ``hint``: the diagnostic hint id (or a list of acceptable ids) that task should get;
  ``tests/grader/test_hints.py`` holds the catalogue to the corpus's hint_rate over these, not each case
  to its id.

A new assignment's corpus is a folder with a corpus.toml: the parametrised tests of ``test_corpus.py``,
``test_hints.py`` and ``test_mutants.py`` pick it up with no code change.  Graded documents are kept per
session (``grade_case``), so the hint tests reuse what the corpus tests graded.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import pytest

from grader.assignment import Assignment, find_assignment, load_assignment

from ..conftest import ROOT, Graders

KINDS = ("correct", "mistakes")
STATUSES = ("graded", "compile_error", "link_error", "invalid_submission", "timeout", "crashed")


@dataclass(frozen=True)
class Corpus:
    """One assignment's corpus folder."""

    root: Path
    assignment_id: str
    hint_rate: float

    @cached_property
    def assignment(self) -> Assignment:
        return load_assignment(find_assignment(self.assignment_id))

    def cases(self, *kinds: str) -> list[Path]:
        """The case folders of these kinds (default: both), sorted."""
        return [d for kind in kinds or KINDS for d in sorted((self.root / kind).iterdir()) if d.is_dir()]


def _load(path: Path) -> Corpus:
    data = tomllib.loads(path.read_text(encoding="utf-8"))
    assert set(data) <= {"assignment", "hint_rate"}, f"{path}: unknown keys"
    return Corpus(path.parent, data["assignment"], float(data.get("hint_rate", 0.8)))


CORPORA = [_load(p) for p in sorted((ROOT / "tests").glob("*/corpus.toml"))]


def corpus_of(assignment_id: str) -> Corpus:
    """The corpus of a built-in assignment."""
    return next(c for c in CORPORA if c.assignment_id == assignment_id)


def case_params(*kinds: str) -> list[Any]:
    """(corpus, case) for every case of every corpus, with ids like ``exercise4/correct/blinn_only``."""
    return [pytest.param(c, d, id=f"{c.assignment_id}/{d.parent.name}/{d.name}") for c in CORPORA
            for d in c.cases(*kinds)]


def corpus_params() -> list[Any]:
    """Every corpus, by its assignment id."""
    return [pytest.param(c, id=c.assignment_id) for c in CORPORA]


def expect(case: Path) -> dict[str, Any]:
    """The case's expect.toml."""
    return tomllib.loads((case / "expect.toml").read_text(encoding="utf-8"))


def submission_paths(case: Path) -> list[Path]:
    """What a case hands in: its zip(s) when it holds any (as uploaded), else the folder itself."""
    zips = sorted(case.glob("*.zip"))
    return zips or [case]


def grade_case(graders: Graders, corpus: Corpus, case: Path) -> dict[str, Any]:
    """The case's result document, graded (with hints) once per session by its assignment's grader."""
    if case not in graders.documents:
        graders.documents[case] = graders(corpus.assignment_id).grade_paths(submission_paths(case)).to_json()
    return graders.documents[case]


def wanted_hints(exp: dict[str, Any]) -> list[str]:
    """The acceptable hint ids of a case."""
    return exp["hint"] if isinstance(exp["hint"], list) else [exp["hint"]]
