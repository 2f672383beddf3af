"""The result document as a plain-text table for a terminal."""

from __future__ import annotations

from typing import Any

from grader.results import GradeResult, TaskResult


def _first_message(task: TaskResult) -> str:
    text = task.messages[0] if task.messages else ""
    return text if len(text) <= 90 else text[:87] + "..."


_RESULT = {"passed": "pass", "failed": "FAIL", "not_attempted": "not attempted"}  # by TaskResult.verdict


def _wrap(text: str, width: int = 100, indent: str = "    ") -> list[str]:
    lines, line = [], ""
    for word in text.split():
        if line and len(line) + 1 + len(word) > width:
            lines.append(indent + line)
            line = word
        else:
            line = f"{line} {word}" if line else word
    return lines + ([indent + line] if line else [])


def format_result(doc: dict[str, Any]) -> str:
    """Task, points, pass/fail, worst match and the first message, then the submission's messages."""
    result = GradeResult.from_json(doc)
    rows = [("task", "points", "result", "match", "message")]
    for t in result.tasks:
        matches = [c.match for c in t.checks]
        title = t.id + (" (bonus)" if t.bonus else "")
        shown = matches and t.verdict != "not_attempted"
        rows.append((title, f"{t.points:g}/{t.max_points:g}", _RESULT[t.verdict],
                     f"{min(matches):.3f}" if shown else "-", _first_message(t)))
    widths = [max(len(r[i]) for r in rows) for i in range(4)]
    lines = ["  ".join(r[i].ljust(widths[i]) for i in range(4)) + "  " + r[4] for r in rows]
    lines.insert(1, "  ".join("-" * w for w in widths) + "  " + "-" * 7)
    for t in result.tasks:
        if t.hint:
            lines.append(f"hint for {t.id} ({t.hint['id']}):")
            lines.extend(_wrap(t.hint["text"]))
    lines.append("")
    lines.append(f"status: {result.status}   score: {result.score:g} / {result.max_score:g}"
                 f"   (bonus {result.bonus_score:g})")
    lines.extend(m.describe() for m in result.messages)
    lines.append(f"renderer: {result.renderer}")
    return "\n".join(lines)
