"""What the result page reads from a result document: the summary (per task passed, failed or not
attempted, points and the hint), the score line, whether the submission used an attempt, the tasks and
checks in reading order (failed first), and the submitted sources (zips and SHADERed projects opened)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from grader.errors import SubmissionError
from grader.submission import read_sources
from server import policy
from server.models import Submission

# The statuses the summary names in words (the rest are shown as they are).
STATES = {"graded": "graded", "compile_error": "did not compile", "link_error": "did not link",
          "invalid_submission": "could not be read as shaders", "timeout": "timed out", "crashed": "crashed",
          "queued": "waiting in the queue", "running": "being graded"}


def task_state(task: dict[str, Any]) -> str:
    """``passed``, ``failed`` or ``not attempted`` (the document's ``not_attempted`` state: a bonus task no
    program attempts; or no program of the submission was graded on it)."""
    if task.get("passed"):
        return "passed"
    if task.get("state") == "not_attempted":
        return "not attempted"
    return "failed" if task.get("checks") else "not attempted"


def _number(value: float) -> str:
    return f"{value:g}"


def score_line(document: dict[str, Any], late: Any | None) -> str:
    """The score as a sentence, e.g. "3 / 3 + 1 bonus = 4; after the late penalty 3.6"."""
    score, bonus = float(document["score"]), float(document.get("bonus_score") or 0)
    line = f"{_number(score - bonus)} / {_number(float(document['max_score']))}"
    if bonus:
        line += f" + {_number(bonus)} bonus = {_number(score)}"
    if late is not None and late.penalty:
        line += f"; after the late penalty {_number(late.score_after)}"
    return line


def summary(document: dict[str, Any]) -> list[dict[str, Any]]:
    """One row per task, in the assignment's order, for the summary table."""
    return [{"id": t["id"], "title": t["title"], "state": task_state(t), "points": t["points"],
             "max_points": t["max_points"], "bonus": t.get("bonus", False),
             "hint": (t.get("hint") or {}).get("text")} for t in document.get("tasks", [])]


_ORDER = {"failed": 0, "not attempted": 1, "passed": 2}


def tasks_in_order(document: dict[str, Any]) -> list[dict[str, Any]]:
    """The tasks, failed ones first, each with its checks numbered as graded and failed checks first."""
    out = []
    for task in document.get("tasks", []):
        checks = [{**c, "index": i} for i, c in enumerate(task.get("checks", []), 1)]
        checks.sort(key=lambda c: c["passed"])  # stable: failed ones first, each group in graded order
        out.append({**task, "state": task_state(task), "ordered_checks": checks})
    return sorted(out, key=lambda t: _ORDER[t["state"]])


def counted(status: str) -> bool:
    """Whether this submission uses an attempt (one that could not be graded does not)."""
    return policy.counts_as_attempt(status)


def _shown_names(sub: Submission, document: dict[str, Any] | None) -> set[str]:
    """The sources inside a zip worth showing: the programs' shaders and any file a message names."""
    names: set[str] = set()
    for program in (document or {}).get("programs", []):
        names.update(str(program[k]) for k in ("vertex", "fragment") if program.get(k))
    names.update(str(m["file"]) for m in (document or {}).get("messages", []) if m.get("file"))
    return names


def sources(sub: Submission, document: dict[str, Any] | None) -> list[dict[str, Any]]:
    """The submitted text files, line-numbered, with the lines that compile errors point at marked; the
    shaders inside an uploaded zip (or SHADERed project) are shown as pasted ones are."""
    marked: dict[str, set[int]] = {}
    for m in (document or {}).get("messages", []):
        if m.get("severity") == "error" and m.get("file") and m.get("line"):
            marked.setdefault(str(m["file"]), set()).add(int(m["line"]))
            marked.setdefault(Path(str(m["file"])).name, set()).add(int(m["line"]))
    texts: list[tuple[str, str]] = []
    for f in sub.files:
        if f.name.lower().endswith(".zip"):
            try:
                found = read_sources([(f.name, f.content)], _shown_names(sub, document))
            except SubmissionError:
                continue  # the result's messages already say why the zip could not be read
            texts.extend((name, source.text) for name, source in sorted(found.items()))
        elif b"\0" not in f.content[:4096]:
            texts.append((f.name, f.content.decode("utf-8", errors="replace")))
    out = []
    for name, text in texts:
        bad = marked.get(name) or marked.get(Path(name).name, set())
        out.append({"name": name, "has_error": bool(bad),
                    "lines": [{"number": i, "text": line, "error": i in bad}
                              for i, line in enumerate(text.split("\n"), 1)]})
    return out


def context(public: Any, document: dict[str, Any] | None) -> dict[str, Any]:
    """The result page's summary variables for a submission (``SubmissionPublic``) and its document."""
    if document is None:
        return {"summary": [], "score_line": None, "tasks": [], "counted": counted(public.status),
                "state_words": STATES.get(public.status, public.status)}
    return {"summary": summary(document), "score_line": score_line(document, public.late),
            "tasks": tasks_in_order(document), "counted": counted(public.status),
            "state_words": STATES.get(public.status, public.status)}
