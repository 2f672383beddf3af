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


def _neighbourhood_min(a: Image, b: Image, radius: int) -> npt.NDArray[np.float32]:
    """For each pixel of ``a``, the smallest channel-max difference to ``b`` within ±radius."""
    best = np.full(a.shape[:2], np.inf, dtype=np.float32)
    padded = np.pad(b, ((radius, radius), (radius, radius), (0, 0)), mode="edge")
    h, w = a.shape[:2]
    for dy in range(2 * radius + 1):
        for dx in range(2 * radius + 1):
            shifted = padded[dy:dy + h, dx:dx + w]
            best = np.minimum(best, np.abs(a - shifted).max(axis=2))
    return best


def compare(student: Image, reference: Image, geometry: Geometry, settings: CompareSettings) -> Comparison:
    """Compare two images (or two isolated terms) of the same scene.

    A pixel is wrong when a channel differs by more than the tolerance; in the edge band it may match
    within ±edge_radius pixels, both ways round.  NaN is always wrong.
    """
    tol = settings.pixel_tolerance
    nan = np.isnan(student).any(axis=2)
    s = np.nan_to_num(student, nan=0.0)
    error = np.abs(s - reference).max(axis=2)
    if settings.edge_radius and geometry.edges.any():
        near = np.maximum(_neighbourhood_min(s, reference, settings.edge_radius),
                          _neighbourhood_min(reference, s, settings.edge_radius))
        error = np.where(geometry.edges, np.minimum(error, near), error)
    wrong = (error > tol) | nan
    region = geometry.coverage | geometry.edges | (np.abs(s).max(axis=2) > tol) | nan
    count = int(region.sum())
    match = 1.0 - float(wrong.sum()) / count if count else 1.0
    largest = 0
    if wrong.any():
        labels, n = ndimage.label(wrong, structure=_EIGHT)
        largest = int(np.bincount(labels.ravel())[1:].max()) if n else 0
    ref_energy = float(np.abs(reference).max())
    silent = ref_energy > 4 * tol and float(np.abs(s).max()) <= tol
    passed = match >= settings.min_match and largest <= settings.max_cluster
    return Comparison(passed, match, largest, wrong, int(nan.sum()), silent)
