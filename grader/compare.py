"""Comparing a student's image with a reference: per-pixel tolerance, an edge band, and clusters."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy import ndimage

from grader.assignment import CompareSettings

Image = npt.NDArray[np.float32]
Mask = npt.NDArray[np.bool_]

_EIGHT = np.ones((3, 3), dtype=bool)


@dataclass(frozen=True)
class Geometry:
    """Where the reference object covers the image, and the band around its edges."""

    coverage: Mask
    edges: Mask


def geometry_from_depth(depth: Image, radius: int) -> Geometry:
    """Coverage from depth < 1; the edge band holds silhouettes and depth discontinuities, ±radius."""
    covered = depth < 1.0
    if radius == 0:
        return Geometry(covered, np.zeros_like(covered))
    boundary = ndimage.binary_dilation(covered, _EIGHT) & ~ndimage.binary_erosion(covered, _EIGHT)
    gy, gx = np.gradient(np.where(covered, depth, 1.0).astype(np.float64))
    # A step of more than 0.002 in window depth between neighbours is an occluding edge inside the
    # object (e.g. the torus's near ring over its far side), not smooth curvature.
    boundary |= (np.hypot(gx, gy) > 0.002) & covered
    band = ndimage.binary_dilation(boundary, _EIGHT, iterations=radius)
    return Geometry(covered, band)


@dataclass(frozen=True)
class Comparison:
    """The verdict on one image pair."""

    passed: bool
    match: float
    largest_cluster: int
    wrong: Mask
    nan_pixels: int
    silent: bool
    mean_error: float = 0.0


def _channel_max(diff: Image) -> npt.NDArray[np.float32]:
    """Largest absolute channel difference per pixel (faster than ``.max(axis=-1)`` on 3 channels)."""
    a = np.abs(diff)
    out: npt.NDArray[np.float32] = np.maximum(np.maximum(a[..., 0], a[..., 1]), a[..., 2])
    return out


def _near_match(a: Image, b: Image, ys: npt.NDArray[np.intp], xs: npt.NDArray[np.intp], radius: int
                ) -> npt.NDArray[np.float32]:
    """For the given pixels of ``a``, the smallest difference to ``b`` within ±radius pixels."""
    padded = np.pad(b, ((radius, radius), (radius, radius), (0, 0)), mode="edge")
    best = np.full(ys.shape, np.inf, dtype=np.float32)
    here = a[ys, xs]
    for dy in range(2 * radius + 1):
        for dx in range(2 * radius + 1):
            best = np.minimum(best, _channel_max(here - padded[ys + dy, xs + dx]))
    return best


def _split_nan(image: Image) -> tuple[Mask, Image]:
    """(where the image is NaN, the image with NaN as 0); cheap when there is none, the usual case."""
    if not np.isnan(image.sum()):
        return np.zeros(image.shape[:2], dtype=bool), image
    mask: Mask = np.asarray(np.isnan(image).any(axis=2), dtype=bool)
    return mask, np.nan_to_num(image, nan=0.0)


def compare(student: Image, reference: Image, geometry: Geometry, settings: CompareSettings,
            ignore_nan: bool = False, give_up_below: float | None = None) -> Comparison:
    """Compare two images (or two isolated terms) of the same scene.

    A pixel is wrong when a channel differs by more than the tolerance; in the edge band it may match
    within ±edge_radius pixels, both ways round.  NaN is wrong (NaN against NaN matches), or left out
    with ``ignore_nan`` as long as no more than ``nan_share`` of the object is NaN (an image that is
    mostly NaN shows nothing to judge, and fails).  With ``give_up_below``, a pair that cannot reach
    that match even after the edge band is forgiven is answered early (a failed verdict, the match an
    upper bound).
    """
    tol = settings.pixel_tolerance
    student_nan, s = _split_nan(student)
    reference_nan, reference = _split_nan(reference)
    # NaN where the other image has NaN too is a match (a mistake program can reproduce a student's NaN).
    nan = student_nan ^ reference_nan
    if ignore_nan and nan.any():
        covered = int(geometry.coverage.sum())
        ignore_nan = bool(covered) and int((nan & geometry.coverage).sum()) <= settings.nan_share * covered
    error = _channel_max(s - reference)
    student_energy = _channel_max(s)
    region = geometry.coverage | geometry.edges | (student_energy > tol)
    region = region & ~nan if ignore_nan else region | nan
    count = int(region.sum())
    ref_energy = float(np.abs(reference).max())
    silent = ref_energy > 4 * tol and float(student_energy.max()) <= tol
    if give_up_below is not None and count:
        hopeless = ((error > tol) & ~geometry.edges & region) | (nan & ~geometry.edges & region)
        best_match = 1.0 - float(hopeless.sum()) / count
        if best_match < give_up_below:
            mean_error = float(np.where(nan, 1.0, error)[region].mean())
            return Comparison(False, best_match, 0, hopeless, int(student_nan.sum()), silent, mean_error)
    ys, xs = np.nonzero(geometry.edges & (error > tol))
    if settings.edge_radius and ys.size:
        near = np.maximum(_near_match(s, reference, ys, xs, settings.edge_radius),
                          _near_match(reference, s, ys, xs, settings.edge_radius))
        error[ys, xs] = np.minimum(error[ys, xs], near)
    wrong = (error > tol) & ~nan if ignore_nan else (error > tol) | nan
    match = 1.0 - float(wrong.sum()) / count if count else 1.0
    largest = 0
    if wrong.any():
        labels, n = ndimage.label(wrong, structure=_EIGHT)
        largest = int(np.bincount(labels.ravel())[1:].max()) if n else 0
    passed = match >= settings.min_match and largest <= settings.max_cluster
    mean_error = float(np.where(nan, 1.0, error)[region].mean()) if count else 0.0
    return Comparison(passed, match, largest, wrong, int(student_nan.sum()), silent, mean_error)
