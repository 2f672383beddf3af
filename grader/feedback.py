"""Messages that tell a student what to change when a task fails."""

from __future__ import annotations

from grader.assignment import Assignment, Task
from grader.compare import Comparison
from grader.interface import Binding
from grader.results import CheckResult


def task_messages(assignment: Assignment, task: Task, binding: Binding, comparisons: list[Comparison],
                  checks: list[CheckResult]) -> list[str]:
    """Why a task failed: quantities not read, a term that does not respond, NaN pixels, failed checks."""
    out: list[str] = []
    bound = binding.bound_quantities()
    for qid in task.depends_on:
        if qid not in bound:
            q = assignment.quantity(qid)
            out.append(f"your shader reads no uniform for {q.description} (missing, misspelt or of the wrong "
                       "type), and the checks vary it, so a hard-coded value cannot pass them: declare "
                       f"`uniform {q.type} {qid};` and use it")
    silent = [c.name for c, v in zip(checks, comparisons, strict=True) if v.silent]
    if silent:
        names = " and ".join(f"`{q}`" for q in task.difference)
        out.append(f"your image does not change when {names} change{'s' if len(task.difference) == 1 else ''}"
                   f" (checks: {', '.join(silent)}): this task's term is missing or does not use them")
    nan = sum(v.nan_pixels for v in comparisons)
    if nan:
        out.append(f"{nan} pixels are NaN (not a number): typically pow() of a negative base; clamp the dot "
                   "product with max(..., 0.0) before pow()")
    failed = [c for c in checks if not c.passed]
    if failed:
        out.append(f"{len(failed)} of {len(checks)} checks failed: " + "; ".join(
            f"'{c.name}' on {c.scene} ({c.message})" for c in failed))
    return out
