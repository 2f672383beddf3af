"""Which mistake a failing task shows: an interface hint when it is certain, the catalogue's hint when the
evidence is clear, else an interface hint (a hard-coded or unused quantity), else a measured parameter
(grader/measure.py), else what a silent term responds to, else none."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from grader.assignment import Assignment, Mistake, Task
from grader.compare import Comparison
from grader.feedback import silent_words
from grader.interface import Binding

# A mistake explains a failing check when its image passes the check's own verdict against the
# student's, or nearly does (99 % of pixels) with at most a tenth of the correct reference's error.
NEAR_MATCH = 0.99
ERROR_RATIO = 0.1
# ... and it must explain at least 60 % of the task's failing checks, clearly more than any other.
MIN_SHARE = 0.6


@dataclass(frozen=True)
class Evidence:
    """How many failing checks one mistake explains, and its summed error over those it was tried on."""

    mistake: Mistake
    explained: int
    error: float


def explains(mistake: Comparison, reference: Comparison) -> bool:
    """Whether a mistake's image is clearly closer to the student's than the correct reference is."""
    if mistake.passed:
        return True
    return mistake.match >= NEAR_MATCH and mistake.mean_error <= ERROR_RATIO * reference.mean_error


def needed(failing: int) -> int:
    """How many failing checks a mistake must explain to be named."""
    return max(1, math.ceil(MIN_SHARE * failing))


def choose(evidence: list[Evidence], failing: int) -> Mistake | None:
    """The mistake that explains most failing checks, if it explains enough of them and clearly wins."""
    scored = sorted(evidence, key=lambda e: (-e.explained, e.error))
    if not scored or scored[0].explained < needed(failing):
        return None
    first = scored[0]
    if len(scored) > 1 and scored[1].explained == first.explained and scored[1].error <= 2.0 * first.error:
        return None  # two mistakes explain the image equally well: no clear evidence
    return first.mistake


def attempted(task: Task, declared: set[str], texts: list[str]) -> bool:
    """Whether the program attempts the task: no rule, a declared attempt uniform, or an attempt word in
    its file names or source (an untried bonus task gets no hint)."""
    if not task.attempt_uniforms and not task.attempt_words:
        return True
    if declared & set(task.attempt_uniforms):
        return True
    lowered = "\n".join(texts).lower()
    return any(word in lowered for word in task.attempt_words)


def interface_hint(assignment: Assignment, task: Task, binding: Binding, declared: set[str],
                   active: set[str], own_term_only: bool = False) -> dict[str, str] | None:
    """A hint from the interface: a quantity of this task (with ``own_term_only``, of the task's own term)
    that the shader does not read as a uniform."""
    bound = binding.bound_quantities()
    # Lighting in view space needs no camera position (the eye is the origin there).
    view_space = any(assignment.quantity(b).role == "matrix" and b.lower() == "matview" for b in bound)
    for qid in task.depends_on:
        if own_term_only and qid not in task.difference:
            continue
        if qid in bound:
            continue
        q = assignment.quantity(qid)
        if q.role == "camera" and view_space:
            continue
        if qid in active:
            return {"id": f"wrong_type:{qid}",
                    "text": f"`{qid}` has the wrong type, so the grader cannot set it and your "
                            f"{task.title.lower()} sees zero: declare `{q.declaration()}`."}
        if qid in declared:
            return {"id": f"unused_uniform:{qid}",
                    "text": f"`{qid}` is declared but never used, so the compiler removed it and your "
                            f"{task.title.lower()} ignores {q.description}: use it in the formula."}
        return {"id": f"hard_coded:{qid}",
                "text": f"Your image does not change when the grader varies {q.description}: declare "
                        f"`{q.declaration()}` and use it in your {task.title.lower()} (instead of a "
                        "fixed value, or add the term if it is missing)."}
    return None


def missing_term_hint(task: Task, comparisons: list[Comparison], responses: list[dict[str, bool]],
                      locate: Callable[[str], str | None]) -> dict[str, str] | None:
    """When the task's term is absent from every failing check, say what the image responds to instead:
    none of the term's quantities (``term_missing``), only some (``term_lacks:<quantity>``, the first one
    it lacks), or each separately but not their product (``term_not_product``)."""
    if not comparisons or not all(c.silent for c in comparisons):
        return None
    responds = [q for q in task.difference if any(r.get(q) for r in responses)]
    lacking = [q for q in task.difference if q not in responds]
    kind = "term_missing" if not responds else f"term_lacks:{lacking[0]}" if lacking else "term_not_product"
    text = silent_words(task, responses, locate)
    return {"id": kind, "text": text[0].upper() + text[1:] + "."}
