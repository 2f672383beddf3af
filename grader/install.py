"""Adding an assignment to a course's folder: unpack a zip with the extraction's safety rules, validate the
copy where it will live (so a path that only worked beside the original is caught), then move it in.

An id already present is replaced: the new files make a new version (``Assignment.version``), and results
graded before keep theirs.  Nothing is left half-written: the work happens in a hidden staging folder of
the destination, which front ends skip (server/course.py) and which is removed in every case.
"""

from __future__ import annotations

import os
import re
import shutil
import uuid
from dataclasses import dataclass
from pathlib import Path

from grader.assignment import Assignment, load_assignment
from grader.errors import GraderError
from grader.extract import extract
from grader.validate import Problem, validate

FOLDER_ID = re.compile(r"[A-Za-z0-9_-][A-Za-z0-9_.-]{0,99}")  # the id becomes the folder's name


@dataclass(frozen=True)
class Installed:
    """What an install did: the assignment as now loaded, and the version it replaced (None: it is new)."""

    assignment: Assignment
    replaced: str | None


class InstallRefused(Exception):
    """The source is not a valid assignment; ``problems`` say where (``file: key: problem``)."""

    def __init__(self, problems: list[Problem]) -> None:
        self.problems = problems
        super().__init__("; ".join(map(str, problems)))


def _unpacked(source: Path, staging: Path) -> Path:
    """The assignment folder inside ``source`` (a folder, or a zip holding one folder); InstallRefused."""
    if source.is_dir():
        return source
    extraction = extract(source, staging / "unpacked")
    if extraction.refused:
        raise InstallRefused([Problem(source.name, r.entry, r.reason) for r in extraction.refused])
    found = [s.folder for s in extraction.students if (s.folder / "assignment.toml").is_file()]
    if len(found) != 1:
        raise InstallRefused([Problem(source.name, "", "the zip must hold one folder with an assignment.toml "
                                      f"(found {len(found)})")])
    return found[0]


def install(source: Path, directory: Path, renderer: str | None = None) -> Installed:
    """Validate the assignment at ``source`` (a folder or a zip) as a copy in ``directory`` and move it in
    as ``directory/<id>``; InstallRefused with the validator's problems, file names relative to the folder."""
    staging = directory / f".adding-{uuid.uuid4().hex[:12]}"
    staging.mkdir(parents=True)
    try:
        copy = staging / "assignment"
        shutil.copytree(_unpacked(source, staging), copy)
        assignment, problems = validate(copy, staging / "previews", renderer)
        relative = [Problem(os.path.relpath(p.file, copy) if Path(p.file).is_absolute() else p.file, p.key, p.text)
                    for p in problems]
        if assignment is None or relative:
            raise InstallRefused(relative)
        if not FOLDER_ID.fullmatch(assignment.id):
            raise InstallRefused([Problem("assignment.toml", "id", f"{assignment.id!r} cannot name a folder: use "
                                          "letters, digits, '_', '-' and '.'")])
        target = directory / assignment.id
        replaced = None
        if target.exists():
            try:
                replaced = load_assignment(target).version
            except (GraderError, OSError, ValueError):  # the folder it replaces was broken: replaced all the same
                replaced = "unloadable"
            target.rename(staging / "replaced")
        copy.rename(target)
        return Installed(load_assignment(target), replaced)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
