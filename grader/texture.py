"""Textures as data: an image file of an assignment folder with how it is sampled (colour space, wrap,
filter, mipmaps), declared in the manifest's ``[textures.<id>]`` and bound to ``sampler2D`` quantities."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from PIL import Image

from grader.data import Reader

WRAPS = ("repeat", "clamp")
FILTERS = ("linear", "nearest")


@dataclass(frozen=True)
class Texture:
    """An image file of the assignment folder that a ``sampler2D`` quantity can be bound to."""

    id: str
    path: Path
    srgb: bool        # colour data: decoded from sRGB when sampled (False: the values are linear data)
    wrap: str
    filter: str
    mipmaps: bool

    def to_json(self) -> dict[str, Any]:
        """As published with the assignment (the file's name relative to the folder)."""
        return {"file": self.path.name, "colorspace": "srgb" if self.srgb else "linear", "wrap": self.wrap,
                "filter": self.filter, "mipmaps": self.mipmaps}


def read_textures(top: Reader, root: Path) -> dict[str, Texture]:
    """The manifest's ``[textures]``, validated (each file an image Pillow reads)."""
    section = top.sub("textures", {})
    out = {}
    for tid in section.table:
        t = section.sub(tid)
        t.only("file", "colorspace", "wrap", "filter", "mipmaps")
        path = root / t.text("file")
        if not path.is_file():
            raise t.fail("file", f"texture file {t.text('file')!r} not found in {root}")
        try:
            with Image.open(path) as image:
                image.verify()
        except Exception as exc:  # Pillow raises several kinds on a file it cannot read
            raise t.fail("file", f"{t.text('file')!r} is not an image Pillow can read: {exc}") from exc
        colorspace, wrap, filter_ = t.text("colorspace"), t.text("wrap", "repeat"), t.text("filter", "linear")
        for key, value, allowed in (("colorspace", colorspace, ("srgb", "linear")), ("wrap", wrap, WRAPS),
                                    ("filter", filter_, FILTERS)):
            if value not in allowed:
                raise t.fail(key, f"expected one of {', '.join(allowed)}, got {value!r}")
        out[tid] = Texture(tid, path, colorspace == "srgb", wrap, filter_, t.flag("mipmaps", True))
    return out
