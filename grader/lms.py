"""Grades back into the LMS: Moodle's offline grading worksheet and a Canvas gradebook export, filled.

Rows are matched by id only (Moodle's participant id, Canvas's user id), never by name; every row or
student that cannot be matched is listed and left as it was.  The filled copy keeps every other column,
the column order and a UTF-8 byte-order mark when the original had one, so it uploads as exported.

Scale: the LMS's maximum (Moodle's "Maximum Grade", Canvas's "Points Possible") corresponds to the
assignment's maximum score without bonus.  Moodle refuses grades above the maximum, so bonus points there
are capped and named in the feedback; Canvas accepts extra credit, so its value is not capped.
"""

from __future__ import annotations

import csv
import html
import io
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from grader.assignment import Assignment
from grader.batch import Row
from grader.csvsafe import safe_cell
from grader.errors import GraderError
from grader.results import GradeResult

_TRAILING_ID = re.compile(r"(\d+)\s*$")
_CANVAS_FIXED = ("Student", "ID", "SIS User ID", "SIS Login ID", "Integration ID", "Section")
_CANVAS_ASSIGNMENT = re.compile(r"^(?P<title>.+?)\s*\((?P<id>\d+)\)$")


def _read(path: Path) -> tuple[list[list[str]], bool]:
    raw = path.read_bytes()
    bom = raw.startswith(b"\xef\xbb\xbf")
    text = raw.decode("utf-8-sig")
    return list(csv.reader(io.StringIO(text, newline=""))), bom


def _write(path: Path, table: list[list[str]], bom: bool) -> None:
    buffer = io.StringIO()
    csv.writer(buffer, lineterminator="\r\n").writerows(table)
    path.write_text(("\ufeff" if bom else "") + buffer.getvalue(), encoding="utf-8", newline="")


def _column(header: list[str], name: str, path: Path) -> int:
    for index, cell in enumerate(header):
        if cell.strip().lower() == name.lower():
            return index
    raise GraderError(f"{path}: no column {name!r} (found: {', '.join(header)})")


def _number(value: float) -> str:
    return f"{round(value, 2):g}"


def feedback(document: dict[str, Any]) -> str:
    """A short feedback text (HTML-escaped, lines joined by <br>): the score, then each task's verdict, or
    the errors (with file, line and source line) of a submission that could not be graded."""
    result = GradeResult.from_json(document)
    lines = [f"Score {result.score:g} / {result.max_score:g} (bonus {result.bonus_score:g}), "
             f"status: {result.status}"]
    for m in result.messages:
        if m.severity == "error":  # one line each: a gradebook cell
            source = f" [{m.source_line.strip()}]" if m.source_line else ""
            lines.append(f"error: {m.where + ': ' if m.where else ''}{m.text}{source}")
    if result.status != "graded":
        return "<br>".join(html.escape(line) for line in lines)
    for task in result.tasks:
        verdict = "passed" if task.passed else "not passed"
        detail = (task.hint or {}).get("text") or (task.messages[0] if task.messages else "")
        lines.append(f"{task.id}{' (bonus)' if task.bonus else ''}: {task.points:g}/{task.max_points:g} "
                     f"{verdict}{' - ' + str(detail) if detail else ''}")
    return "<br>".join(html.escape(line) for line in lines)


def fill_moodle(rows: Sequence[Row], assignment: Assignment, worksheet: Path, out: Path) -> list[str]:
    """Fill the worksheet's Grade and Feedback comments columns into ``out``; return what was not matched."""
    table, bom = _read(worksheet)
    if not table:
        raise GraderError(f"{worksheet}: the worksheet is empty")
    header = table[0]
    ident, grade, comments = (_column(header, n, worksheet) for n in ("Identifier", "Grade", "Feedback comments"))
    maximum = next((i for i, c in enumerate(header) if c.strip().lower() == "maximum grade"), None)
    by_id = {r.student.id: r for r in rows}
    unmatched: list[str] = []
    seen: set[str] = set()
    for line in table[1:]:
        if len(line) <= max(ident, grade, comments):
            continue
        found = _TRAILING_ID.search(line[ident])
        row = by_id.get(found.group(1)) if found else None
        graded = row.result if row is not None else None
        if row is None or row.document is None or graded is None:
            why = "no submission" if row is None else "the grader failed on it"
            unmatched.append(f"worksheet row {line[ident]!r}: {why}; left unchanged")
            continue
        seen.add(row.student.id)
        top = _float(line[maximum]) if maximum is not None else None
        score = graded.score
        value = score if top is None else min(score * top / assignment.max_score, top)
        line[grade] = _number(value)
        text = feedback(row.document)
        if top is not None and score * top / assignment.max_score > top:
            text += "<br>" + html.escape(f"(bonus beyond the maximum of {top:g}: the grade is capped)")
        line[comments] = safe_cell(text)  # the LMS's own cells are left as exported
    unmatched.extend(f"student {r.student.id} ({r.student.name}): no row in the worksheet"
                     for r in rows if r.student.id not in seen and r.document is not None)
    _write(out, table, bom)
    return unmatched


def _float(text: str) -> float | None:
    try:
        return float(text.strip().replace(",", "."))
    except ValueError:
        return None


def canvas_column(header: list[str], assignment: Assignment, wanted: str | None, path: Path) -> int:
    """The assignment's column: ``wanted`` exactly, else the only assignment column, else the one whose
    title matches the assignment's (``Exercise 4 (12345)`` for "Exercise 4: Lighting and Shading")."""
    if wanted is not None:
        return _column(header, wanted, path)
    candidates = [i for i, c in enumerate(header) if c not in _CANVAS_FIXED and _CANVAS_ASSIGNMENT.match(c)]
    if len(candidates) > 1:
        names = (assignment.title.lower(), assignment.title.split(":")[0].strip().lower(), assignment.id.lower())
        titled = []
        for i in candidates:
            match = _CANVAS_ASSIGNMENT.match(header[i])
            if match is not None and match["title"].strip().lower() in names:
                titled.append(i)
        candidates = titled or candidates
    if len(candidates) != 1:
        found = ", ".join(repr(header[i]) for i in candidates) or "none"
        raise GraderError(f"{path}: cannot tell which column is {assignment.id} (assignment columns: {found}); "
                          "name it with --canvas-column")
    return candidates[0]


def fill_canvas(rows: Sequence[Row], assignment: Assignment, gradebook: Path, out: Path,
                column: str | None = None) -> list[str]:
    """Fill the assignment's column of a Canvas gradebook export into ``out``; return what was not matched."""
    table, bom = _read(gradebook)
    if not table:
        raise GraderError(f"{gradebook}: the gradebook is empty")
    header = table[0]
    student, ident = _column(header, "Student", gradebook), _column(header, "ID", gradebook)
    target = canvas_column(header, assignment, column, gradebook)
    possible = next((_float(line[target]) for line in table[1:]
                     if len(line) > target and line[student].strip() == "Points Possible"), None)
    by_id = {r.student.id: r for r in rows}
    unmatched: list[str] = []
    seen: set[str] = set()
    for line in table[1:]:
        if len(line) <= max(target, ident) or not line[ident].strip():
            continue  # "Points Possible", "Manual Posting" and similar rows carry no student id
        row = by_id.get(line[ident].strip())
        graded = row.result if row is not None else None
        if row is None or graded is None:
            why = "no submission" if row is None else "the grader failed on it"
            unmatched.append(f"gradebook row {line[student]!r} (ID {line[ident]}): {why}; left unchanged")
            continue
        seen.add(row.student.id)
        score = graded.score
        line[target] = _number(score if possible is None else score * possible / assignment.max_score)
    unmatched.extend(f"student {r.student.id} ({r.student.name}): no row in the gradebook"
                     for r in rows if r.student.id not in seen and r.document is not None)
    _write(out, table, bom)
    return unmatched
