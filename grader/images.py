"""Feedback images: the student's render, the reference, and a signed diff in a colour-blind-safe palette."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import numpy.typing as npt
from PIL import Image as PILImage

Image = npt.NDArray[np.float32]

# Okabe-Ito orange and blue: distinguishable with every common colour-vision deficiency.
TOO_BRIGHT = np.array([230, 159, 0], dtype=np.float32) / 255.0
TOO_DARK = np.array([0, 114, 178], dtype=np.float32) / 255.0

# The feedback images of one check: ``NN-<kind>.png`` with NN its 1-based number in the task.
FIGURE_KINDS = ("student", "reference", "diff")  # the three shown side by side
IMAGE_KINDS = (*FIGURE_KINDS, "composite")  # and the three in one picture


def check_stem(check: int) -> str:
    """The file-name stem of check number ``check`` (1-based) of a task: ``01``."""
    return f"{check:02d}"


def image_name(check: int, kind: str) -> str:
    """The file name of one feedback image of check number ``check`` (1-based): ``01-diff.png``."""
    return _file_name(check_stem(check), kind)


def _file_name(stem: str, kind: str) -> str:
    return f"{stem}-{kind}.png"


def to_png_array(image: Image) -> npt.NDArray[np.uint8]:
    """Float RGB in [0, 1] (NaN shown as magenta) to 8-bit."""
    nan = np.isnan(image).any(axis=2)
    rgb = np.clip(np.nan_to_num(image, nan=0.0), 0.0, 1.0)
    rgb[nan] = (1.0, 0.0, 1.0)
    return (rgb * 255.0 + 0.5).astype(np.uint8)


def signed_diff(student_term: Image, reference_term: Image, reference_image: Image) -> Image:
    """Orange where the student is too bright, blue where too dark, over a dimmed reference."""
    delta = np.nan_to_num(student_term - reference_term, nan=1.0).mean(axis=2)
    strength = np.clip(np.abs(delta) / 0.25, 0.0, 1.0)[..., None]
    base = np.nan_to_num(reference_image, nan=0.0).mean(axis=2, keepdims=True) * 0.35
    colour = np.where(delta[..., None] > 0, TOO_BRIGHT, TOO_DARK)
    out: Image = (base * (1.0 - strength) + colour * strength).astype(np.float32)
    return out


def write_check_images(folder: Path, stem: str, student_image: Image, reference_image: Image,
                       student_term: Image, reference_term: Image, wrong: npt.NDArray[np.bool_]) -> None:
    """Write ``stem-student.png``, ``-reference.png``, ``-diff.png`` and ``-composite.png`` (``IMAGE_KINDS``)."""
    folder.mkdir(parents=True, exist_ok=True)
    diff = signed_diff(student_term, reference_term, reference_image)
    diff[wrong & (np.abs(diff).sum(axis=2) == 0)] = TOO_BRIGHT
    parts = dict(zip(FIGURE_KINDS, (student_image, reference_image, diff), strict=True))
    arrays = {name: to_png_array(img) for name, img in parts.items()}
    # zlib level 1: a batch writes about a hundred images per student, and the files stay small.
    for name, array in arrays.items():
        PILImage.fromarray(array).save(folder / _file_name(stem, name), compress_level=1)
    gap = np.full((array.shape[0], 4, 3), 255, dtype=np.uint8)
    row = np.hstack([arrays["student"], gap, arrays["reference"], gap, arrays["diff"]])
    big = PILImage.fromarray(row).resize((row.shape[1] * 2, row.shape[0] * 2), PILImage.Resampling.NEAREST)
    big.save(folder / _file_name(stem, IMAGE_KINDS[-1]), compress_level=1)
