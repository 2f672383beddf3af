"""Messages that tell a student what to change when a task fails."""

from __future__ import annotations

import numpy as np

from grader.assignment import Assignment, Task
from grader.compare import Comparison
from grader.interface import Binding
from grader.isolate import Leak
from grader.measure import Measurement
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


def not_attempted_note(task: Task) -> str:
    """The one message of a bonus task that no program attempts, saying how that was decided."""
    signs = []
    if task.attempt_uniforms:
        signs.append("reads " + " or ".join(f"`{q}`" for q in task.attempt_uniforms))
    if task.attempt_words:
        signs.append("has the word " + " or ".join(f"'{w}'" for w in task.attempt_words) +
                     " in its file names or its fragment shader's code (comments and declarations aside)")
    return (f"not attempted (a bonus task, no points lost): none of your programs {', or '.join(signs)}. "
            "A wrong attempt is graded as failed, with feedback")


def _names(quantities: tuple[str, ...]) -> str:
    return " and ".join(f"`{q}`" for q in quantities)


def _colour(offset: tuple[float, ...]) -> str:
    return f"({', '.join(f'{v:.2f}' for v in offset)})"


def _what(leak: Leak, task: Task) -> str:
    """What was left out of a leaking check's term, in words."""
    parts = []
    if leak.constant:
        varied = _names(tuple(dict.fromkeys(v.quantity for v in leak.varied)))
        parts.append(f"a constant {_colour(leak.offset)} that does not change with {varied}")
    if leak.moving:
        parts.append(f"a part that changes with {_names(task.independent)}, which this term does not depend on "
                     f"({leak.moving} pixels)")
    return " and ".join(parts)


def excuse_note(task: Task, leak: Leak, charged: tuple[str, ...]) -> str:
    """The message of one excused check: what was left out and which task is charged for it."""
    return (f"passed once another term's share is left out: your term is the correct one plus {_what(leak, task)}; "
            f"charged to {' and '.join(f'`{t}`' for t in dict.fromkeys(charged))}")


def _titles(assignment: Assignment, ids: tuple[str, ...] | list[str]) -> str:
    """Task ids as the feedback names them: ``id`` (its title)."""
    titles = {t.id: t.title for t in assignment.tasks}
    return " or ".join(f"`{i}` ({titles[i].lower()})" for i in dict.fromkeys(ids))


def _changes(quantities: tuple[str, ...]) -> str:
    return f"{_names(quantities)} change{'s' if len(quantities) == 1 else ''}"


def leak_notes(assignment: Assignment, task: Task, checks: list[CheckResult], leaks: list[Leak | None]) -> list[str]:
    """What the task's feedback says when other terms leak into the task's factors: which checks were
    excused and why, or why a leak that fits was not excused.  Every name comes from the manifest."""
    pairs = [(c, leak) for c, leak in zip(checks, leaks, strict=True) if leak is not None]
    excused = [(c, leak) for c, leak in pairs if c.isolation == "varied"]
    kept = [(c, leak) for c, leak in pairs if c.isolation != "varied"]
    factors = _names(task.difference)
    out = []
    if excused:
        names = ", ".join(repr(c.name) for c, _ in excused)
        kinds = {k for _, leak in excused for k in leak.kinds()}
        what = []
        if "constant" in kinds:
            what.append(f"a constant that stays the same when {_changes(task.vary)} (the kind of term "
                        f"{_titles(assignment, task.constant_explained_by)} grades, multiplied by {factors})")
        if "independent" in kinds:
            what.append(f"a part that changes with {_names(task.independent)}, which this term does not depend "
                        f"on (the kind of term {_titles(assignment, task.moving_explained_by)} grades, "
                        f"multiplied by {factors})")
        out.append(
            f"another term leaks into this task's factors ({factors}): in {len(excused)} check"
            f"{'s' if len(excused) > 1 else ''} ({names}) your term is the correct one plus "
            f"{' and '.join(what)}. Those checks were judged with that share left out, on renders with "
            f"{_names(task.vary + task.independent)} changed, and passed; the task that fails for it is "
            f"charged instead (see each check). {task.title} is the only term that should be multiplied by "
            f"all of {factors}")
    if kept:
        names = ", ".join(repr(c.name) for c, _ in kept)
        kinds = {k for _, leak in kept for k in leak.kinds()}
        owners = [t for kind, tasks in (("constant", task.constant_explained_by),
                                        ("independent", task.moving_explained_by)) if kind in kinds for t in tasks]
        out.append(
            f"in {len(kept)} check{'s' if len(kept) > 1 else ''} ({names}) your term is the correct one plus "
            f"{_what(kept[0][1], task)}: something besides this task's term is multiplied by {factors}. It "
            f"would be another term's mistake if {_titles(assignment, owners)} failed, but it passes, so the "
            "share counts here")
    return out


def charge_notes(charges: list[tuple[Task, Leak, str]]) -> list[str]:
    """What a task that is charged for another task's leak says: where its share was found, and as what.

    ``charges``: (the task whose checks found the share, the leak, its kind: "constant" or "independent").
    """
    out = []
    for kind in ("constant", "independent"):
        found = [(task, leak) for task, leak, k in charges if k == kind]
        if not found:
            continue
        tasks = ", ".join(dict.fromkeys(f"`{task.id}`" for task, _ in found))
        factors = " and ".join(dict.fromkeys(_names(task.difference) for task, _ in found))
        if kind == "constant":
            worst = max((leak.offset for _, leak in found), key=max)
            varied = tuple(dict.fromkeys(q for task, _ in found for q in task.vary))
            out.append(f"the checks of {tasks} found a constant (up to {_colour(worst)}) multiplied by {factors} "
                       f"that stays the same when {_changes(varied)}: a term of this task's kind in another "
                       "term's factors; it is counted here, not there")
        else:
            moved = " and ".join(dict.fromkeys(_names(task.independent) for task, _ in found))
            out.append(f"the checks of {tasks} found a part multiplied by {factors} that moves with {moved}: a "
                       "term of this task's kind in another term's factors; it is counted here, not there")
    return out


def _sure(m: Measurement) -> str:
    return (f"measured in {m.holds} of the {m.measured} failing checks where it could be, reproducing "
            f"{100 * m.share:.0f}% of the pixels; confidence {m.confidence:.2f}")


def _exponent_words(m: Measurement, quantity: str) -> str:
    """How the measured exponent relates to the checks' values: a shift, a factor, or a fixed number."""
    shifts = [v - e for _, v, e in m.per_check]
    ratios = [v / e for _, v, e in m.per_check]
    if len(m.per_check) > 1 and max(ratios) - min(ratios) <= 0.1 * float(np.median(ratios)) and \
            max(shifts) - min(shifts) > 1.0:
        return f"about {float(np.median(ratios)):.2f} × `{quantity}`"
    if len(m.per_check) == 1 or max(shifts) - min(shifts) <= 1.0:
        shift = float(np.median(shifts))
        return f"`{quantity}` {'+' if shift >= 0 else '−'} {abs(shift):.1f}"
    values = [v for _, v, _ in m.per_check]
    return f"a fixed ≈ {float(np.median(values)):.1f}, whatever `{quantity}` is"


def measurement_hint(task: Task, m: Measurement) -> dict[str, str]:
    """The hint of a measured parameter: the number, the reference's, and how sure the grader is."""
    measure = task.measure
    assert measure is not None
    factors = " · ".join(f"`{q}`" for q in task.difference)
    checks = "; ".join(f"'{n}': ≈ {v:.2f} where the reference has {e:g}" for n, v, e in m.per_check[:3])
    if m.family == "exponent":
        quantity = measure.exponent or "the exponent"
        text = (f"Your {task.title.lower()} has the right shape but the wrong exponent: it matches "
                f"{_exponent_words(m, quantity)} ({checks}): raise the clamped cosine to exactly `{quantity}`, "
                "with no constant added to or multiplied into the exponent")
    elif m.family == "falloff":
        text = (f"Your {task.title.lower()} falls off as 1/d^{m.value:.1f} with the distance d to "
                f"`{measure.light}`, expected 1/d^{m.expected:g} ({checks}): divide the light's colour by "
                f"d^{m.expected:g} (d = `distance({measure.light}, position)`), and use a normalised light vector "
                "in the cosines (an unnormalised one is d times too long)")
    elif m.family == "offset":
        if abs(m.gain + m.value - 1.0) <= 0.05 and m.gain < 1.0:
            w = m.value / m.gain
            shape = f"wrapped: (N·L + {w:.2f}) / (1 + {w:.2f}) instead of max(N·L, 0)"
        else:
            scaled = f" and scaled by ≈ {m.gain:.2f}" if abs(m.gain - 1) > 0.05 else ""
            shape = f"shifted by ≈ {m.value:+.2f}{scaled}"
        text = (f"Your {task.title.lower()} divided by {factors} is the reference's cosine {shape} "
                f"({checks}): clamp the plain cosine, with nothing added to it or folded into it")
    elif m.family == "gain":
        text = (f"Your {task.title.lower()} has the right shape but is about {m.value:.2f}× as bright as it should "
                f"be ({checks}): look for a stray constant factor (or a missing one) in it")
    else:
        text = (f"Your output looks gamma-encoded: it is ≈ colour^(1/{m.value:.1f}) of the reference's colour "
                f"({checks}). The exercise compares linear colour: remove the `pow(color, vec3(1.0 / {m.value:.1f}))`")
    return {"id": f"measured:{m.family}", "text": f"{text} ({_sure(m)})."}
