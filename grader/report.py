"""The batch's static HTML report: ``report/index.html`` for the class, ``report/students/<id>.html`` each.

Plain files with relative links, so the report opens from disk with no server.  The pages are the
Jinja2 templates ``grader/templates/report/``, autoescaped: everything that comes from a student
(names, file names, messages, source lines) is escaped there.  This module only shapes the numbers.
The class table sorts by a click on a column header (a few lines of inline script; without script it
stays in student order).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from pathlib import Path
from typing import Any
from urllib.parse import quote

from markupsafe import Markup

from grader.assignment import Task
from grader.batch import BatchResult, Row
from grader.images import FIGURE_KINDS, image_name
from grader.results import Message, TaskResult
from grader.templates import render


def _task(row: Row, task_id: str) -> TaskResult | None:
    graded = row.result
    if graded is None:
        return None
    return next((t for t in graded.tasks if t.id == task_id), None)


def _failure(row: Row, task_id: str) -> str | None:
    """What went wrong with this task for this student (None when it passed)."""
    task = _task(row, task_id)
    if task is None:
        return row.error or "not graded"
    if task.passed:
        return None
    if task.verdict == "not_attempted":
        return "not attempted"
    if row.status != "graded":
        return row.status.replace("_", " ")
    if task.hint:
        return str(task.hint.get("id") or task.hint.get("text"))
    failed = [c.name for c in task.checks if not c.passed]
    return f"fails check '{failed[0]}'" if failed else (task.messages[0] if task.messages else "failed")


def _title(task: Task) -> str:
    return f"{task.id} (bonus)" if task.bonus else task.id


def _tasks(result: BatchResult) -> list[dict[str, Any]]:
    """Per task: pass rate, the most common failure and the hints given, most given first."""
    rows = result.rows
    out = []
    for task in result.assignment.tasks:
        passed = sum(1 for r in rows if (t := _task(r, task.id)) is not None and t.passed)
        failures = Counter(f for r in rows if r.status == "graded" and (f := _failure(r, task.id)) is not None)
        hints: Counter[tuple[str, str]] = Counter(
            (str(h.get("id")), str(h.get("text", ""))) for r in rows
            if (t := _task(r, task.id)) is not None and (h := t.hint))
        out.append({"title": _title(task), "hints": hints.most_common(),
                    "rate": f"{passed}/{len(rows)} ({100 * passed / len(rows):.0f}%)" if rows else "-",
                    "failure": failures.most_common(1)[0] if failures else None})
    return out


def _histogram(result: BatchResult) -> dict[str, Any] | None:
    scores = [graded.score for r in result.rows if (graded := r.result) is not None]
    if not scores:
        return None
    top = sum(t.points for t in result.assignment.tasks)
    bins = Counter(round(s * 2) / 2 for s in scores)  # half-point bins
    edges = [i / 2 for i in range(int(top * 2) + 1)]
    most = max(bins.values())
    width, height, bar, pad = 28, 120, 22, 14  # pad: room for the tallest bar's count above it
    bars = []
    for i, edge in enumerate(edges):
        n = bins.get(edge, 0)
        h = height * n / most
        bars.append({"x": i * width, "mid": i * width + bar / 2, "y": f"{pad + height - h:.1f}", "h": f"{h:.1f}",
                     "edge": f"{edge:g}", "n": n, "label_y": f"{pad + height - h - 3:.1f}"})
    return {"width": len(edges) * width, "height": pad + height + 20, "bar": bar, "axis": pad + height + 14,
            "bars": bars}


def _class_rows(result: BatchResult) -> list[dict[str, Any]]:
    out = []
    for row in result.rows:
        cells = []
        for task in result.assignment.tasks:
            t = _task(row, task.id)
            cells.append({"points": t.points if t is not None else 0, "passed": t is not None and t.passed})
        graded = row.result
        score, bonus = (graded.score, graded.bonus_score) if graded is not None else (0, 0)
        out.append({"id": row.student.id, "name": row.student.name, "status": row.status, "cells": cells,
                    "link": f"students/{quote(row.student.folder.name)}.html", "score": score, "bonus": bonus})
    return out


def _messages(messages: Sequence[Message]) -> list[dict[str, Any]]:
    return [{"severity": m.severity, "where": m.where + ": " if m.where else "", "text": m.text,
             "source_line": m.source_line} for m in messages]


def _figures(row: Row, task_id: str, index: int) -> list[tuple[str, str]]:
    """(kind, relative URL) of the feedback images written for check ``index`` (0-based)."""
    folder = row.images / task_id
    out = []
    for kind in FIGURE_KINDS:
        name = image_name(index + 1, kind)
        if (folder / name).is_file():
            out.append((kind, f"{quote(row.student.folder.name)}/img/{quote(task_id)}/{name}"))
    return out


def _task_section(row: Row, task: TaskResult) -> dict[str, Any]:
    checks = [{"name": c.name, "passed": c.passed, "match": 100 * c.match, "message": c.message,
               "figures": _figures(row, task.id, index)} for index, c in enumerate(task.checks)]
    return {"title": task.title, "passed": task.passed, "state": task.verdict, "points": task.points,
            "max_points": task.max_points,
            "messages": list(task.messages), "hint": task.hint.get("text", "") if task.hint else None,
            "checks": checks}


def student_page(result: BatchResult, row: Row) -> str:
    """One student's page: status, messages, and per task each check with the images beside the reference."""
    graded = row.result
    return render("report/student.html", title=f"{row.student.name} ({row.student.id})", doc=graded,
                  error=row.error, refused=[r for r in result.refused if r.student == row.student.id],
                  messages=_messages(graded.messages) if graded is not None else [],
                  tasks=[_task_section(row, t) for t in graded.tasks] if graded is not None else [])


def write_report(result: BatchResult, extra: str = "") -> Path:
    """Write ``report/index.html`` and a page per student; return the index's path.

    ``extra`` is HTML the caller built (trusted, not escaped), appended to the index.
    """
    folder = result.out / "report"
    (folder / "students").mkdir(parents=True, exist_ok=True)
    for row in result.rows:
        (folder / "students" / f"{row.student.folder.name}.html").write_text(student_page(result, row),
                                                                             encoding="utf-8")
    assignment = result.assignment
    index = folder / "index.html"
    index.write_text(render("report/index.html", title=f"{assignment.title}: class report", assignment=assignment,
                            rows=_class_rows(result), tasks=_tasks(result), histogram=_histogram(result),
                            refused=result.refused, extra=Markup(extra)),  # noqa: S704 - the caller's own HTML
                     encoding="utf-8")
    return index
