"""The assignments a service grades: every folder of the assignments directory (``SHADERGRADE_ASSIGNMENTS``),
loaded and validated at start; a broken one is reported by name and skipped, never taking the service down."""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from sqlalchemy import update
from sqlalchemy.orm import Session, sessionmaker

from grader import Assignment, GraderError, load_assignment
from server.models import Submission

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Skipped:
    """An assignment folder that was not loaded, and why."""

    folder: Path
    problem: str

    def __str__(self) -> str:
        return f"assignment folder {self.folder.name!r} skipped: {self.problem}"


def load_course(directory: Path) -> tuple[dict[str, Assignment], list[Skipped]]:
    """Every valid assignment under ``directory`` by id (in folder order), and the folders skipped (each logged)."""
    loaded: dict[str, Assignment] = {}
    skipped: list[Skipped] = []
    folders = sorted(p for p in directory.iterdir() if p.is_dir() and not p.name.startswith((".", "_"))) \
        if directory.is_dir() else []
    for folder in folders:
        try:
            if not (folder / "assignment.toml").is_file():
                raise GraderError("no assignment.toml")
            assignment = load_assignment(folder)
            if assignment.id in loaded:
                raise GraderError(f"its id {assignment.id!r} is already the id of {loaded[assignment.id].root.name!r}")
        except (GraderError, OSError, ValueError) as exc:
            skipped.append(Skipped(folder, str(exc)))
            log.error("%s", skipped[-1])
            continue
        loaded[assignment.id] = assignment
    if not loaded:
        log.error("no assignment could be loaded from %s: nothing can be submitted", directory)
    return loaded, skipped


def reloader(directory: Path, assignments: dict[str, Assignment], sessions: sessionmaker[Session],
             on_change: Callable[[dict[str, Assignment]], None] | None = None
             ) -> Callable[[], list[Skipped]]:
    """A function that loads ``directory`` again into ``assignments`` (in place: every holder sees it),
    stamps the queued submissions of a changed assignment with its new version (a queued submission is
    graded with the version the service holds), and calls ``on_change`` (the pool's reload)."""

    def reload() -> list[Skipped]:
        loaded, skipped = load_course(directory)
        if not loaded:
            return skipped  # keep grading what was there rather than nothing
        changed = {i: a.version for i, a in loaded.items() if i in assignments and assignments[i].version != a.version}
        if on_change is not None:
            on_change(loaded)
        for gone in set(assignments) - set(loaded):
            del assignments[gone]
        assignments.update(loaded)
        with sessions() as session:
            for assignment_id, version in changed.items():
                session.execute(update(Submission).where(Submission.assignment == assignment_id,
                                                         Submission.status == "queued")
                                .values(assignment_version=version))
            session.commit()
        return skipped

    return reload


def choose(assignments: dict[str, Assignment], wanted: str | None) -> str:
    """The assignment a submission is for: the one it names, or the only one; ValueError says the choices."""
    if wanted is not None:
        if wanted not in assignments:
            raise ValueError(f"no assignment {wanted!r} (choose one of: {', '.join(assignments) or 'none'})")
        return wanted
    if len(assignments) == 1:
        return next(iter(assignments))
    raise ValueError(f"name the `assignment`: this service grades {', '.join(assignments) or 'none'}")
