"""Messages that tell a student what to change when a task fails."""

from __future__ import annotations

import re
from collections.abc import Callable

import numpy as np

from grader.assignment import Assignment, Task
from grader.compare import Comparison
from grader.glsl import declarations
from grader.interface import Binding
from grader.isolate import Leak
from grader.measure import Measurement
from grader.program import PreparedProgram
from grader.results import CheckResult, Message

# A program that covers less than this share of the pixels the reference covers draws "nothing".
NOTHING_DRAWN = 0.05


def _position_line(text: str) -> tuple[int, str] | None:
    """(line, source line) of the last write to gl_Position in a vertex shader."""
    found = None
    for number, line in enumerate(text.split("\n"), start=1):
        if re.search(r"\bgl_Position\s*=", line):
            found = (number, line)
    return found


def drawn_where(prepared: PreparedProgram) -> str:
    """Where gl_Position is written: "phong.vert:12" (or the vertex file alone)."""
    vertex = prepared.source.vertex
    found = _position_line(vertex.text)
    return f"{vertex.name}:{found[0]}" if found else vertex.name


def nothing_drawn_message(assignment: Assignment, prepared: PreparedProgram, covered: float, scene: str) -> Message:
    """The error of a program that draws (almost) nothing: what gl_Position received, which position input
    and matrix uniforms were bound and which matrix uniforms were not."""
    assert prepared.binding is not None
    vertex = prepared.source.vertex
    found = _position_line(vertex.text)
    bound = [f"`{b.name}` as {b.quantity}" for b in prepared.binding.uniforms
             if assignment.quantity(b.quantity).role == "matrix"]
    names = {b.name.split(".")[0].split("[")[0] for b in prepared.binding.uniforms}
    unbound = [f"`{d.name}`" for source in (vertex, prepared.source.fragment) for d in declarations(source.text)
               if d.qualifier == "uniform" and d.type.startswith("mat") and d.name not in names]
    parts = [f"nothing of the object is drawn: your program covers {100 * covered:.0f}% of the pixels the "
             f"reference covers in the scene '{scene}', so every term would look missing"]
    if found:
        parts.append(f"gl_Position receives `{found[1].strip().rstrip(';').split('=', 1)[1].strip()}`")
    parts.append("matrix uniforms the grader sets: " + (", ".join(bound) if bound else "none"))
    if unbound:
        parts.append("matrix uniforms it does not recognise (left at zero, which collapses gl_Position): " +
                     ", ".join(unbound) + "; use the interface's names (matVP and matGeo, or matMVP)")
    parts.append(f"position input: `{prepared.binding.position}`" if prepared.binding.position else
                 "no position input is bound")
    return Message("error", "; ".join(parts), file=vertex.name, line=found[0] if found else None,
                   source_line=found[1] if found else None)


Locate = Callable[[str], str | None]  # quantity id -> "file:line" of the uniform that reads it


def _listed(qids: list[str], locate: Locate) -> str:
    """`k_d` (phong.frag:12) and `light_color` (phong.frag:13): names with where the shader reads them."""
    out = []
    for qid in qids:
        where = locate(qid)
        out.append(f"`{qid}`" + (f" ({where})" if where else ""))
    return " and ".join(out)


def _unread(assignment: Assignment, task: Task, bound: set[str]) -> list[str]:
    """The quantities the task depends on that no uniform reads (a camera position is not needed where the
    shader lights in view space)."""
    view_space = "matView" in bound
    return [q for q in task.depends_on if q not in bound
            and not (assignment.quantity(q).role == "camera" and view_space)]


def silent_words(task: Task, responses: list[dict[str, bool]], locate: Locate) -> str:
    """What a term that is zero in some checks does respond to, quantity by quantity: "at all" only when
    the image responds to none of them."""
    responds = [q for q in task.difference if any(r.get(q) for r in responses)]
    still = [q for q in task.difference if q not in responds]
    if not responds:
        verb = "change" if len(still) > 1 else "changes"
        return (f"your image does not change at all when {' or '.join(f'`{q}`' for q in still)} {verb}: this "
                "term is missing from the colour you output, does not use them, or lights none of the object in "
                "these situations (a light aimed away from it, or cut off)")
    if still:
        return (f"your image changes with {_listed(responds, locate)} but not with {_listed(still, locate)}: "
                f"this term must be multiplied by {_names(tuple(still))} too (or it is out of sight here)")
    return (f"your image changes with each of {_listed(responds, locate)}, but no part of it is multiplied by "
            f"all of them together: this term must be their product (`{' * '.join(task.difference)} * ...`), "
            "not a sum, and must be visible in these situations")


def task_messages(assignment: Assignment, task: Task, binding: Binding, comparisons: list[Comparison],
                  checks: list[CheckResult], responses: list[dict[str, bool] | None], locate: Locate,
                  hint_id: str | None = None) -> list[str]:
    """Why a task failed, as one message: quantities not read, checks where the term is not there (and what
    it responds to instead), NaN pixels where the task counts them, and the other failed checks, each
    check named once.  A sentence the hint already says is left out."""
    parts: list[str] = []
    unread = _unread(assignment, task, binding.bound_quantities())
    if unread:
        described = "; ".join(f"{assignment.quantity(q).description}: declare `{assignment.quantity(q).declaration()}` "
                              "and use it" for q in unread)
        parts.append(f"your shader reads no uniform for {len(unread)} quantit{'ies' if len(unread) > 1 else 'y'} "
                     f"this task depends on (missing, misspelt or of the wrong type), and the checks vary them, so "
                     f"a fixed value cannot pass: {described}")
    silent = [(c, r) for c, v, r in zip(checks, comparisons, responses, strict=True)
              if v.silent and not c.passed]
    if (hint_id or "").startswith("term_"):
        silent = []  # the hint says what the term responds to; its checks are listed below
    if silent:
        names = ", ".join(f"'{c.name}'" for c, _ in silent)
        words = silent_words(task, [r for _, r in silent if r is not None], locate)
        parts.append(f"in {len(silent)} check{'s' if len(silent) > 1 else ''} ({names}) {words}")
    nan = sum(v.nan_pixels for v, c in zip(comparisons, checks, strict=True) if not c.passed)
    if nan and not task.ignore_nan:
        parts.append(f"{nan} pixels of the failing checks are NaN (not a number): typically pow() of a negative "
                     "base; clamp the dot product with max(..., 0.0) before pow()")
    shown = {c.name for c, _ in silent}
    failed = [c for c in checks if not c.passed and c.name not in shown]
    if failed:
        total = sum(not c.passed for c in checks)
        parts.append(f"{total} of {len(checks)} checks failed" + (" (the others above)" if shown else "") + ": " +
                     "; ".join(f"'{c.name}' on {c.scene} ({c.message})" for c in failed))
    return [". ".join(parts)] if parts else []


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
