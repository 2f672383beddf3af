"""The batch's static HTML report: ``report/index.html`` for the class, ``report/students/<id>.html`` each.

Plain files with relative links, so the report opens from disk with no server.  Everything that comes
from a student (names, file names, messages, source lines) is escaped.  The class table sorts by a
click on a column header (a few lines of inline script; without script it stays in student order).
"""

from __future__ import annotations

import html
from collections import Counter
from pathlib import Path
from typing import Any
from urllib.parse import quote

from grader.assignment import Task
from grader.batch import BatchResult, Row

_STYLE = """
body{font:14px/1.4 system-ui,sans-serif;margin:1.5em;color:#222}
table{border-collapse:collapse;margin:.5em 0 1.5em}
th,td{border:1px solid #ccc;padding:.25em .6em;text-align:left;vertical-align:top}
th{background:#f3f3f3}
#class-table th{cursor:pointer}
.pass{color:#0a6e31}.fail{color:#b00020}
.bar{fill:#0072b2}
figure{display:inline-block;margin:.2em .6em .2em 0;text-align:center}
figure img{width:144px;height:144px;image-rendering:pixelated;border:1px solid #ccc}
pre{background:#f7f7f7;padding:.3em .6em}
"""

_SORT = """
document.querySelectorAll('#class-table th').forEach(function (th, col) {
  th.addEventListener('click', function () {
    var body = th.closest('table').tBodies[0], rows = Array.from(body.rows);
    var dir = th.dataset.dir === 'asc' ? -1 : 1; th.dataset.dir = dir === 1 ? 'asc' : 'desc';
    rows.sort(function (a, b) {
      var x = a.cells[col].dataset.value, y = b.cells[col].dataset.value;
      var nx = parseFloat(x), ny = parseFloat(y);
      if (!isNaN(nx) && !isNaN(ny)) { return (nx - ny) * dir; }
      return x.localeCompare(y) * dir;
    });
    rows.forEach(function (r) { body.appendChild(r); });
  });
});
"""


def _e(value: object) -> str:
    return html.escape(str(value), quote=True)


def _page(title: str, body: str, script: str = "") -> str:
    tail = f"<script>{script}</script>" if script else ""
    return (f"<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{_e(title)}</title>"
            f"<style>{_STYLE}</style></head><body>\n{body}\n{tail}</body></html>\n")


def _task(row: Row, task_id: str) -> dict[str, Any] | None:
    if row.document is None:
        return None
    return next((t for t in row.document["tasks"] if t["id"] == task_id), None)


def _failure(row: Row, task_id: str) -> str | None:
    """What went wrong with this task for this student (None when it passed)."""
    task = _task(row, task_id)
    if task is None:
        return row.error or "not graded"
    if task["passed"]:
        return None
    if row.status != "graded":
        return row.status.replace("_", " ")
    hint = task.get("hint")
    if hint:
        return str(hint.get("id") or hint.get("text"))
    failed = [c["name"] for c in task["checks"] if not c["passed"]]
    return f"fails check '{failed[0]}'" if failed else (task["messages"][0] if task["messages"] else "failed")


def _task_table(result: BatchResult) -> str:
    rows = result.rows
    out = ["<h2>Tasks</h2><table id=\"task-table\"><thead><tr><th>task</th><th>pass rate</th>"
           "<th>most common failure</th><th>hints</th></tr></thead><tbody>"]
    for task in result.assignment.tasks:
        passed = sum(1 for r in rows if (t := _task(r, task.id)) is not None and t["passed"])
        failures = Counter(f for r in rows if r.status == "graded" and (f := _failure(r, task.id)) is not None)
        common = failures.most_common(1)
        hints: Counter[tuple[str, str]] = Counter(
            (str(h.get("id")), str(h.get("text", ""))) for r in rows
            if (t := _task(r, task.id)) is not None and (h := t.get("hint")))
        hint_text = "<br>".join(f"{n} student{'s' if n != 1 else ''}: <span title=\"{_e(text)}\">{_e(hid)}</span>"
                                for (hid, text), n in hints.most_common())
        rate = f"{passed}/{len(rows)} ({100 * passed / len(rows):.0f}%)" if rows else "-"
        failure = f"{_e(common[0][0])} ({common[0][1]})" if common else "-"
        out.append(f"<tr><td>{_e(_title(task))}</td><td>{rate}</td><td>{failure}</td><td>{hint_text or '-'}</td></tr>")
    out.append("</tbody></table>")
    return "".join(out)


def _title(task: Task) -> str:
    return f"{task.id} (bonus)" if task.bonus else task.id


def _histogram(result: BatchResult) -> str:
    scores = [float(r.document["score"]) for r in result.rows if r.document is not None]
    if not scores:
        return ""
    top = sum(t.points for t in result.assignment.tasks)
    bins = Counter(round(s * 2) / 2 for s in scores)  # half-point bins
    edges = [i / 2 for i in range(int(top * 2) + 1)]
    most = max(bins.values())
    width, height, bar, pad = 28, 120, 22, 14  # pad: room for the tallest bar's count above it
    parts = []
    for i, edge in enumerate(edges):
        n = bins.get(edge, 0)
        h = height * n / most
        x = i * width
        label = f"font-size=\"10\" text-anchor=\"middle\" x=\"{x + bar / 2}\""
        parts.append(f"<rect class=\"bar\" x=\"{x}\" y=\"{pad + height - h:.1f}\" width=\"{bar}\" height=\"{h:.1f}\">"
                     f"<title>{edge:g}: {n}</title></rect>"
                     f"<text {label} y=\"{pad + height + 14}\">{edge:g}</text>"
                     f"<text {label} y=\"{pad + height - h - 3:.1f}\">{n or ''}</text>")
    return (f"<h2>Score histogram</h2><svg id=\"histogram\" width=\"{len(edges) * width}\" "
            f"height=\"{pad + height + 20}\" role=\"img\" aria-label=\"score histogram\">{''.join(parts)}</svg>")


def _class_table(result: BatchResult) -> str:
    tasks = result.assignment.tasks
    head = "".join(f"<th>{_e(_title(t))}</th>" for t in tasks)
    out = [f"<h2>Class</h2><table id=\"class-table\"><thead><tr><th>student</th><th>name</th>{head}<th>score</th>"
           "<th>bonus</th><th>status</th></tr></thead><tbody>"]
    for row in result.rows:
        link = f"students/{quote(row.student.folder.name)}.html"
        cells = [f"<td data-value=\"{_e(row.student.id)}\"><a href=\"{link}\">{_e(row.student.id)}</a></td>",
                 f"<td data-value=\"{_e(row.student.name)}\">{_e(row.student.name)}</td>"]
        for task in tasks:
            t = _task(row, task.id)
            points = t["points"] if t is not None else 0
            css = "pass" if t is not None and t["passed"] else "fail"
            cells.append(f"<td class=\"{css}\" data-value=\"{points}\">{points:g}</td>")
        doc = row.document
        score, bonus = (doc["score"], doc["bonus_score"]) if doc is not None else (0, 0)
        cells.append(f"<td data-value=\"{score}\">{score:g}</td><td data-value=\"{bonus}\">{bonus:g}</td>")
        cells.append(f"<td data-value=\"{_e(row.status)}\">{_e(row.status)}</td>")
        out.append(f"<tr>{''.join(cells)}</tr>")
    out.append("</tbody></table>")
    return "".join(out)


def _refused(result: BatchResult) -> str:
    if not result.refused:
        return "<h2>Refused entries</h2><p>none</p>"
    rows = "".join(f"<tr><td>{_e(r.entry)}</td><td>{_e(r.student or '')}</td><td>{_e(r.reason)}</td></tr>"
                   for r in result.refused)
    return (f"<h2>Refused entries</h2><table id=\"refused\"><thead><tr><th>entry</th><th>student</th>"
            f"<th>reason</th></tr></thead><tbody>{rows}</tbody></table>")


def _messages(messages: list[dict[str, Any]]) -> str:
    items = []
    for m in messages:
        where = ":".join(str(m[k]) for k in ("file", "line", "column") if k in m)
        source = f"<pre>{_e(m['source_line'])}</pre>" if m.get("source_line") is not None else ""
        items.append(f"<li>{_e(m['severity'])}: {_e(where + ': ' if where else '')}{_e(m['text'])}{source}</li>")
    return f"<ul class=\"messages\">{''.join(items)}</ul>" if items else ""


def _figures(row: Row, task_id: str, index: int) -> str:
    folder = row.images / task_id
    stem = f"{index + 1:02d}"
    out = []
    for kind in ("student", "reference", "diff"):
        if (folder / f"{stem}-{kind}.png").is_file():
            src = f"{quote(row.student.folder.name)}/img/{quote(task_id)}/{stem}-{kind}.png"
            out.append(f"<figure><img src=\"{src}\" alt=\"{kind}\"><figcaption>{kind}</figcaption></figure>")
    return "".join(out)


def student_page(result: BatchResult, row: Row) -> str:
    """One student's page: status, messages, and per task each check with the images beside the reference."""
    student = row.student
    title = f"{student.name} ({student.id})"
    parts = [f"<p><a href=\"../index.html\">class report</a></p><h1>{_e(title)}</h1>"]
    refused = [r for r in result.refused if r.student == student.id]
    if refused:
        items = "".join(f"<li>{_e(r.entry)}: {_e(r.reason)}</li>" for r in refused)
        parts.append(f"<p>Refused from this submission (not graded):</p><ul class=\"refused\">{items}</ul>")
    doc = row.document
    if doc is None:
        parts.append(f"<p class=\"fail\">{_e(row.error or 'not graded')}</p>")
        return _page(title, "".join(parts))
    parts.append(f"<p>status: <b>{_e(doc['status'])}</b>, score {doc['score']:g} / {doc['max_score']:g} "
                 f"(bonus {doc['bonus_score']:g})</p>")
    parts.append(_messages(doc["messages"]))
    for task in doc["tasks"]:
        css = "pass" if task["passed"] else "fail"
        verdict = "passed" if task["passed"] else "not passed"
        parts.append(f"<h2 class=\"{css}\">{_e(task['title'])}: {task['points']:g}/{task['max_points']:g} "
                     f"{verdict}</h2>")
        parts.extend(f"<p>{_e(m)}</p>" for m in task["messages"])
        if task.get("hint"):
            parts.append(f"<p class=\"hint\">hint: {_e(task['hint'].get('text', ''))}</p>")
        for index, check in enumerate(task["checks"]):
            mark = "pass" if check["passed"] else "fail"
            parts.append(f"<div class=\"check\"><p class=\"{mark}\">{_e(check['name'])}: match "
                         f"{100 * check['match']:.1f}%{' - ' + _e(check['message']) if check.get('message') else ''}"
                         f"</p>{_figures(row, task['id'], index)}</div>")
    return _page(title, "".join(parts))


def write_report(result: BatchResult, extra: str = "") -> Path:
    """Write ``report/index.html`` and a page per student; return the index's path."""
    folder = result.out / "report"
    (folder / "students").mkdir(parents=True, exist_ok=True)
    for row in result.rows:
        (folder / "students" / f"{row.student.folder.name}.html").write_text(student_page(result, row),
                                                                             encoding="utf-8")
    assignment = result.assignment
    body = (f"<h1>{_e(assignment.title)}</h1><p>{len(result.rows)} submissions, assignment version "
            f"{_e(assignment.version)}</p>{_class_table(result)}{_task_table(result)}{_histogram(result)}"
            f"{_refused(result)}{extra}")
    index = folder / "index.html"
    index.write_text(_page(f"{assignment.title}: class report", body, _SORT), encoding="utf-8")
    return index
