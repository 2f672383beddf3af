"""The result document as a plain-text table for a terminal."""

from __future__ import annotations

from typing import Any


def _first_message(task: dict[str, Any]) -> str:
    messages = task.get("messages") or []
    text = str(messages[0]) if messages else ""
    return text if len(text) <= 90 else text[:87] + "..."


def _result(task: dict[str, Any]) -> str:
    """pass, FAIL, or "not attempted" (a bonus task no program attempts; documents without ``state`` too)."""
    if task["passed"]:
        return "pass"
    return "not attempted" if task.get("state") == "not_attempted" else "FAIL"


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
    rows = [("task", "points", "result", "match", "message")]
    for t in doc["tasks"]:
        matches = [c["match"] for c in t["checks"]]
        title = t["id"] + (" (bonus)" if t["bonus"] else "")
        shown = matches and t.get("state") != "not_attempted"
        rows.append((title, f"{t['points']:g}/{t['max_points']:g}", _result(t),
                     f"{min(matches):.3f}" if shown else "-", _first_message(t)))
    widths = [max(len(r[i]) for r in rows) for i in range(4)]
    lines = ["  ".join(r[i].ljust(widths[i]) for i in range(4)) + "  " + r[4] for r in rows]
    lines.insert(1, "  ".join("-" * w for w in widths) + "  " + "-" * 7)
    for t in doc["tasks"]:
        if t.get("hint"):
            lines.append(f"hint for {t['id']} ({t['hint']['id']}):")
            lines.extend(_wrap(t["hint"]["text"]))
    lines.append("")
    lines.append(f"status: {doc['status']}   score: {doc['score']:g} / {doc['max_score']:g}"
                 f"   (bonus {doc['bonus_score']:g})")
    for m in doc["messages"]:
        where = ":".join(str(m[k]) for k in ("file", "line", "column") if k in m)
        lines.append(f"{m['severity']}: {where + ': ' if where else ''}{m['text']}")
        if m.get("source_line") is not None:
            lines.append(f"    | {m['source_line']}")
    lines.append(f"renderer: {doc['renderer']}")
    return "\n".join(lines)
