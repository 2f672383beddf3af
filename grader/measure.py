"""Measuring a failing term: which parameter of the reference's formula the student's term has.

Many mistakes are the right formula with a wrong parameter.  Each family fits one parameter of the
student's isolated term against the reference's, in the renders the checks already made (no render of
its own), and a fit counts only where the fitted model reproduces the student's term within the pixel
tolerance on ``fit_match`` of the pixels it is judged on:

- ``gain``      term ≈ g · reference (a stray factor);
- ``offset``    term ≈ F · (a · t + b), t = reference / F, F the product of the task's factors (k_d·C_L):
                the reference's cosine shifted by b (``max(N·L + 0.1, 0)``), or wrapped ((N·L + w)/(1 + w));
- ``exponent``  term ≈ F · g · x^α where the reference is F · x^α0 (α0 the check's exponent quantity);
- ``falloff``   term ≈ g · reference · d^(p0 − p): a light whose distance d falls off as 1/d^p, not 1/d^p0;
- ``gamma``     the full image ≈ reference^(1/γ) (gamma-encoded output).

A family is reported when it holds in at least ``fit_checks`` of the failing checks where it could be
measured and its parameter is off by more than the family's margin; the value is the median over those
checks, with their range and a confidence (share of measured checks that agree, times the median share
of pixels the model reproduces).  Every threshold comes from the manifest's ``[feedback]`` table.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from grader.assignment import Check, FeedbackSettings, Task
from grader.compare import Image, Mask
from grader.render import scene_matrices
from grader.scene import Scene

Floats = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Sample:
    """One failing check's images, as the check judged them."""

    check: Check
    student_term: Image
    reference_term: Image
    student_image: Image
    reference_image: Image
    interior: Mask                 # the reference object's pixels, without the edge band
    positions: Floats | None       # world position per pixel (H×W×3), for ``falloff``
    tolerance: float
    # The same check against the task's other reference programs (a gated lobe, Blinn-Phong), each
    # fitted too: the check's verdict chose the closest reference, not the one of the same family.
    alternatives: tuple[Sample, ...] = ()


@dataclass(frozen=True)
class Fit:
    """One family fitted in one check: its parameter(s) and the share of pixels the model reproduces."""

    value: float
    share: float
    expected: float
    extra: float = 0.0             # the second parameter: a gain beside an exponent, power or offset


@dataclass(frozen=True)
class Measurement:
    """A parameter measured over the failing checks of a task."""

    family: str
    quantity: str                  # what was measured, in the task's words
    value: float                   # median over the checks where the fit holds
    expected: float                # the reference's value (median over those checks)
    low: float
    high: float
    holds: int                     # checks where the fit holds and the parameter is off
    measured: int                  # checks where the family could be measured
    share: float                   # median share of pixels the fitted model reproduces
    per_check: tuple[tuple[str, float, float], ...]  # (check, value, expected)
    gain: float = 1.0

    @property
    def confidence(self) -> float:
        """How sure the grader is: agreeing checks over measured ones, times the pixels reproduced."""
        return round(self.holds / self.measured * self.share, 2) if self.measured else 0.0

    def to_json(self) -> dict[str, Any]:
        """The measurement as the result document shows it (see grader.results)."""
        return {"family": self.family, "quantity": self.quantity, "value": round(self.value, 3),
                "expected": round(self.expected, 3), "range": [round(self.low, 3), round(self.high, 3)],
                "checks": [{"name": n, "value": round(v, 3), "expected": round(e, 3)} for n, v, e in self.per_check],
                "holds_in": self.holds, "measured_in": self.measured, "pixels": round(self.share, 3),
                "confidence": self.confidence}


def _factor(task: Task, check: Check) -> Floats:
    """The product of the task's ``difference`` quantities in this check, per channel."""
    values = check.uniform_map()
    out = np.ones(3)
    for qid in task.difference:
        v = np.asarray(values[qid], dtype=np.float64)[:3]
        out = out * (v if v.size == 3 else np.full(3, float(v[0])))
    return out


def _within(model: Floats, student: Floats, tolerance: float) -> float:
    """Share of pixels where the model is within the tolerance of the student's value in every channel."""
    if not model.shape[0]:
        return 0.0
    return float((np.abs(model - student).max(axis=-1) <= tolerance).mean())


def _pixels(sample: Sample) -> tuple[Floats, Floats, Mask]:
    """(student term, reference term, support) over the interior pixels that are finite in both."""
    st = sample.student_term[sample.interior].astype(np.float64)
    ref = sample.reference_term[sample.interior].astype(np.float64)
    finite = np.isfinite(st).all(axis=1) & np.isfinite(ref).all(axis=1)
    support = finite & ((np.abs(ref).max(axis=1) > sample.tolerance) | (np.abs(st).max(axis=1) > sample.tolerance))
    return np.nan_to_num(st), np.nan_to_num(ref), support


def fit_gain(sample: Sample, task: Task, settings: FeedbackSettings) -> Fit | None:
    """term ≈ g · reference over the pixels where either is lit."""
    st, ref, support = _pixels(sample)
    if support.sum() < settings.min_pixels:
        return None
    s, r = st[support], ref[support]
    denominator = float((r * r).sum())
    if denominator <= 0.0:
        return None
    g = float((s * r).sum()) / denominator
    return Fit(g, _within(g * r, s, sample.tolerance), 1.0)


def fit_offset(sample: Sample, task: Task, settings: FeedbackSettings) -> Fit | None:
    """term ≈ F · (a · t + b) where the reference is lit (t = reference / F > 0): value b, extra a."""
    st, ref, support = _pixels(sample)
    factor = _factor(task, sample.check)
    channels = factor > 0.05
    if not channels.any():
        return None
    t = ref[:, channels] / factor[channels]
    lit = support & (t.min(axis=1) > 0.02)
    if lit.sum() < settings.min_pixels or float(t[lit].std()) < 0.05:
        return None  # a constant reference (an ambient term) cannot tell a gain from an offset
    x = t[lit].ravel()
    y = (st[:, channels] / factor[channels])[lit].ravel()
    a, b = np.linalg.lstsq(np.stack([x, np.ones_like(x)], axis=1), y, rcond=None)[0]
    model = (a * t[lit] + b) * factor[channels]
    return Fit(float(b), _within(model, st[:, channels][lit], sample.tolerance), 0.0, float(a))


def fit_exponent(sample: Sample, task: Task, settings: FeedbackSettings, quantity: str) -> Fit | None:
    """term ≈ F · g · x^α where the reference is F · x^α0: value α, extra g."""
    alpha0 = float(sample.check.uniform_map()[quantity][0])
    st, ref, support = _pixels(sample)
    factor = _factor(task, sample.check)
    channels = factor > 0.05
    if alpha0 <= 0.0 or not channels.any():
        return None
    t = np.clip(ref[:, channels] / factor[channels], 0.0, None)
    u = st[:, channels] / factor[channels]
    usable = support & (t.min(axis=1) > 0.01) & (t.max(axis=1) < 0.97) & (u.min(axis=1) > 0.005)
    if usable.sum() < settings.min_pixels:
        return None
    x = (np.log(t[usable]) / alpha0).ravel()
    y = np.log(u[usable]).ravel()
    if float(x.std()) < 1e-3:
        return None
    alpha, c = np.linalg.lstsq(np.stack([x, np.ones_like(x)], axis=1), y, rcond=None)[0]
    gain = math.exp(float(c))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        model = gain * np.power(t[support], float(alpha) / alpha0) * factor[channels]
    return Fit(float(alpha), _within(np.nan_to_num(model), st[:, channels][support], sample.tolerance), alpha0, gain)


def fit_falloff(sample: Sample, task: Task, settings: FeedbackSettings, light: str, power: float) -> Fit | None:
    """term ≈ g · reference · d^(p0 − p), d the distance to the light: value p, extra g."""
    if sample.positions is None:
        return None
    st, ref, support = _pixels(sample)
    where = sample.positions[sample.interior]
    d = np.linalg.norm(where - np.asarray(sample.check.uniform_map()[light][:3], dtype=np.float64), axis=1)
    usable = support & (ref.min(axis=1) > 2 * sample.tolerance) & (st.min(axis=1) > sample.tolerance) & (d > 1e-3)
    if usable.sum() < settings.min_pixels:
        return None
    x = np.log(d[usable])
    if float(x.std()) < 0.05:
        return None  # the distance hardly changes over the object: the power cannot be told
    y = np.log(st[usable] / ref[usable]).mean(axis=1)
    k, c = np.linalg.lstsq(np.stack([x, np.ones_like(x)], axis=1), y, rcond=None)[0]
    gain = math.exp(float(c))
    model = gain * ref[support] * (d[support] ** float(k))[:, None]
    return Fit(power - float(k), _within(model, st[support], sample.tolerance), power, gain)


def fit_gamma(sample: Sample, task: Task, settings: FeedbackSettings) -> Fit | None:
    """full image ≈ reference^(1/γ): value γ."""
    st = sample.student_image[sample.interior].astype(np.float64)
    ref = sample.reference_image[sample.interior].astype(np.float64)
    finite = np.isfinite(st).all(axis=1) & np.isfinite(ref).all(axis=1)
    usable = finite & (ref.min(axis=1) > 0.02) & (ref.max(axis=1) < 0.98) & (st.min(axis=1) > 0.01) & \
        (st.max(axis=1) < 0.99)
    if usable.sum() < settings.min_pixels:
        return None
    x, y = np.log(ref[usable]).ravel(), np.log(st[usable]).ravel()
    slope = float((x * y).sum() / (x * x).sum())
    if slope <= 0.0:
        return None
    model = np.power(np.clip(ref[finite], 0.0, 1.0), slope)
    return Fit(1.0 / slope, _within(model, np.clip(st[finite], 0.0, 1.0), sample.tolerance), 1.0)


def _off(family: str, fit: Fit, settings: FeedbackSettings) -> bool:
    """Whether a fitted parameter differs from the reference's by more than the family's margin."""
    if family == "gain":
        return abs(fit.value - 1.0) > settings.gain_margin and fit.value > 0.05
    if family == "offset":
        return abs(fit.value) > settings.offset_margin
    if family == "exponent":
        return abs(fit.value - fit.expected) > settings.exponent_margin * fit.expected
    if family == "falloff":
        return abs(fit.value - fit.expected) > settings.power_margin
    return abs(fit.value - 1.0) > settings.gamma_margin  # gamma


QUANTITY = {"gain": "brightness of the term (a constant factor)", "offset": "constant added to the cosine",
            "gamma": "gamma of the output colour"}


def _fitter(task: Task, family: str, settings: FeedbackSettings) -> Callable[[Sample], Fit | None]:
    measure = task.measure
    assert measure is not None
    if family == "exponent":
        assert measure.exponent is not None
        quantity = measure.exponent
        return lambda s: fit_exponent(s, task, settings, quantity)
    if family == "falloff":
        assert measure.light is not None
        light, power = measure.light, measure.power
        return lambda s: fit_falloff(s, task, settings, light, power)
    plain = {"gain": fit_gain, "offset": fit_offset, "gamma": fit_gamma}[family]
    return lambda s: plain(s, task, settings)


def _quantity(task: Task, family: str) -> str:
    measure = task.measure
    assert measure is not None
    if family == "exponent":
        return f"exponent `{measure.exponent}`"
    if family == "falloff":
        return f"power of the distance to `{measure.light}` in the falloff"
    return QUANTITY[family]


def _best(fitter: Callable[[Sample], Fit | None], sample: Sample, family: str) -> Fit | None:
    """The fit against whichever reference program of the check the student's term is closest to (for
    the lobe's families: a gated or Blinn-Phong reference has the same exponent and falloff)."""
    alternatives = sample.alternatives if family in ("exponent", "falloff") else ()
    found = [f for alternative in (sample, *alternatives) if (f := fitter(alternative)) is not None]
    return max(found, key=lambda f: f.share) if found else None


def _fits(family: str, fitter: Callable[[Sample], Fit | None], samples: Sequence[Sample],
          settings: FeedbackSettings) -> tuple[list[tuple[str, Fit]], list[tuple[str, Fit]]]:
    """(the checks where the family could be measured, those where it holds and is off), stopping once
    too many checks disagree for it to hold in ``fit_checks`` of them (with m measured checks at most
    m − ⌈fit_checks·m⌉ may disagree, which grows with m: the bound at m = every check is safe)."""
    allowed = len(samples) - math.ceil(settings.fit_checks * len(samples))
    fits, holding = [], []
    for sample in samples:
        fit = _best(fitter, sample, family)
        if fit is None:
            continue
        fits.append((sample.check.name, fit))
        if fit.share >= settings.fit_match and _off(family, fit, settings):
            holding.append((sample.check.name, fit))
        elif len(fits) - len(holding) > allowed:
            return fits, []
    return fits, holding


def measure_task(task: Task, samples: Sequence[Sample], settings: FeedbackSettings) -> list[Measurement]:
    """Every family of the task's ``measure`` that holds over its failing checks, the most specific first."""
    if task.measure is None or not samples:
        return []
    out = []
    for family in task.measure.families:
        fits, holding = _fits(family, _fitter(task, family, settings), samples, settings)
        if not fits or len(holding) < max(1, math.ceil(settings.fit_checks * len(fits))):
            continue
        values = [f.value for _, f in holding]
        median = float(np.median(values))
        if family != "exponent" and (max(values) - min(values)) > settings.agreement * max(abs(median), 1.0):
            continue  # the checks disagree: not one parameter
        out.append(Measurement(
            family, _quantity(task, family), median, float(np.median([f.expected for _, f in holding])),
            min(values), max(values), len(holding), len(fits), float(np.median([f.share for _, f in holding])),
            tuple((n, f.value, f.expected) for n, f in holding),
            gain=float(np.median([f.extra for _, f in holding])) if family != "gain" else 1.0))
    order = {"gamma": 0, "falloff": 1, "exponent": 2, "offset": 3, "gain": 4}
    return sorted(out, key=lambda m: order[m.family])


def world_positions(scene: Scene, depth: Image) -> Floats:
    """The world position of every pixel (H×W×3, top row first) from a depth render of the scene."""
    size = depth.shape[0]
    centres = (np.arange(size) + 0.5) / size * 2.0 - 1.0
    x, y = np.meshgrid(centres, -centres)  # top row first: NDC y falls down the rows
    ndc = np.stack([x, y, 2.0 * depth.astype(np.float64) - 1.0, np.ones_like(x)], axis=-1)
    inverse = np.linalg.inv(scene_matrices(scene)["matVP"].astype(np.float64))
    world = ndc @ inverse.T
    with np.errstate(divide="ignore", invalid="ignore"):
        out: Floats = world[..., :3] / world[..., 3:4]
    return out
